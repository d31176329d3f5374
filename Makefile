# Two commands a new user types: `make run` (the paper's identification experiment end to
# end through the ROS 2 graph) and `make test`. Both build the virtual environment they need.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out/experiment

# Discovery stays on this host unless a user opens it on purpose (docs/guides/hil.md).
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_DOMAIN_ID ?= 42
export AMENT_PREFIX_PATH := $(abspath $(VENV))
export MPLBACKEND := Agg
# A shell with a ROS 2 install sourced (/opt/ros/<distro>/setup.bash) would put that install's
# Python packages and libraries before the venv's in every recipe: the venv's own are the ones
# the project declares. The ROS wheels' bootstrap then sets LD_LIBRARY_PATH afresh (its guard
# variable goes too). tests/test_any_shell.py checks what a recipe sees.
unexport PYTHONPATH LD_LIBRARY_PATH _ROS_WHEELS_BOOTSTRAP_COMPLETE PYTHONHOME COLCON_PREFIX_PATH \
	CMAKE_PREFIX_PATH ROS_LOCALHOST_ONLY

.PHONY: run test test-all test-under-load test-min-deps lint bench clean venv docs openfast

venv: $(STAMP)

# rosco: only the wheel's compiled controller (law rosco); its dependencies (WISDEM, 1.4 GB)
# serve its Python toolbox, which nothing here imports. The wheel is Linux x86_64, Python >= 3.11.
$(STAMP): requirements.txt requirements-dev.txt src/fowt_msgs_py/setup.py src/fowt_sim/setup.py src/fowt_control/setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements-dev.txt
	$(PY) -m pip install -q --no-deps 'rosco==2.10.6; python_version >= "3.11" and platform_machine == "x86_64" and sys_platform == "linux"'
	$(PY) -m pip install -q --no-deps -e src/fowt_msgs_py -e src/fowt_sim -e src/fowt_control
	touch $@

# OpenFAST v5.0.0's libopenfastlib.so for `--plant openfast`: built once per machine (tens of
# minutes on 2 cores) into ${XDG_CACHE_HOME:-~/.cache}/fowt/openfast/, every clone reuses it.
openfast:
	tools/build_openfast.sh

run: $(STAMP)
	$(VENV)/bin/fowt experiment --out $(OUT)

# Two workers (pytest-xdist), one test file each at a time: module fixtures are built once, and
# every ROS test claims its own free domain (tests/support.claim_domain_id), so files run side by side.
PYTEST_ARGS ?= -n 2 --dist loadfile
TESTS ?= tests

# Two tiers (pytest.ini's one marker, `long`): `make test` before every commit (the units, the
# ROS graph, one OpenFAST and one two-host case, the README's commands), `make test-all` adds
# the minutes-long runs (the OpenFAST experiment and verification, the 0/5 % two-host runs,
# every documentation command, the any-shell matrix); CI runs test-all.
test: $(STAMP)
	$(PY) -m pytest -q $(PYTEST_ARGS) -m "not long" $(TESTS)

test-all: $(STAMP)
	$(PY) -m pytest -q $(PYTEST_ARGS) $(TESTS)

# The oldest versions requirements.txt allows (each `>=` as `==`), in a venv of their own, on
# the tests of the core (no ROS graph): what the code needs is what it declares.
MIN_VENV ?= .venv-min
MIN_TESTS ?= tests/test_model.py tests/test_simulate.py tests/test_analysis.py tests/test_control.py \
	tests/test_identification.py tests/test_disturbances.py tests/test_sweep.py tests/test_params.py \
	tests/test_paper_equations.py tests/test_mcap_core.py tests/test_mcap_bulk.py tests/test_convert.py \
	tests/test_study.py tests/test_realtime.py tests/test_serialized.py
test-min-deps:
	$(PYTHON) -m venv $(MIN_VENV)
	$(MIN_VENV)/bin/python -m pip install -q --upgrade pip
	sed -E 's/>=/==/; s/,<[^ ;#]*//' requirements.txt > $(MIN_VENV)/min-pins.txt
	$(MIN_VENV)/bin/python -m pip install -q -r $(MIN_VENV)/min-pins.txt 'pytest>=8' 'pytest-xdist>=3.5' 'rosbags>=0.10'
	$(MIN_VENV)/bin/python -m pip install -q --no-deps -e src/fowt_msgs_py -e src/fowt_sim -e src/fowt_control
	$(MIN_VENV)/bin/python -m pip list --format=freeze | grep -iE '^(numpy|scipy|control|matplotlib|pyarrow|dask|mcap)'
	AMENT_PREFIX_PATH=$(abspath $(MIN_VENV)) $(MIN_VENV)/bin/python -m pytest -q $(PYTEST_ARGS) $(MIN_TESTS)

# The same suite beside two busy CPU loops and a second `fowt launch --mode lockstep --record`
# graph on domain 42 (tests/under_load.py), all ended when the suite ends.
test-under-load: $(STAMP)
	$(PY) tests/under_load.py -q $(PYTEST_ARGS) tests

# The documentation site (docs/, Sphinx + MyST) into docs/_build/html, warnings as errors; then
# linkcheck on the same doctrees (internal links only: docs/conf.py). tests/test_docs.py builds it too.
docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -q -b html -d docs/_build/doctrees docs docs/_build/html
	$(PY) -m sphinx -W --keep-going -q -b linkcheck -d docs/_build/doctrees docs docs/_build/linkcheck

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests bench docs/conf.py docs/_ext

bench: $(STAMP)
	for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) $(MIN_VENV) out ros2_ws/build ros2_ws/install ros2_ws/log docs/_build
