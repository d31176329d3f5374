from glob import glob

from setuptools import find_packages, setup

package_name = "fowt_control"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # The report template, the example studies, the committed OpenFAST verification (results/);
    # ROSCO's NREL-5MW controller input and the rotor performance file it names (Apache-2.0).
    package_data={package_name: ["templates/*.j2", "studies/*.yaml", "results/*.json", "results/*.png",
                                 "rosco/DISCON.IN", "rosco/Cp_Ct_Cq.NREL5MW.txt"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/rosco", ["fowt_control/rosco/DISCON.IN",
                                              "fowt_control/rosco/Cp_Ct_Cq.NREL5MW.txt"]),
        ("share/" + package_name + "/studies", glob(package_name + "/studies/*.yaml")),
    ],
    install_requires=["setuptools", "numpy", "scipy", "matplotlib", "Jinja2", "PyYAML", "pyarrow",
                      "dask[distributed]", "tqdm", "fatpack"],
    zip_safe=False,
    maintainer="FOWT simulator developers",
    maintainer_email="fowt-sim@example.org",
    description="FOWT control laws, controller node, identification, analysis, fowt CLI, launch.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "container = fowt_control.nodes.container:main",
            "controller = fowt_control.nodes.controller_node:main",
            "fowt = fowt_control.cli:main",
        ],
    },
)
