"""Helpers shared by the tests (imported as `support`; tests/conftest.py puts this folder on
sys.path). No rclpy here, so collection never needs ROS."""

from __future__ import annotations

import contextlib
import fcntl
import os
import platform
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# The OpenFAST reference run lives in shared/ beside the repository (CI lays a copy there);
# FOWT_REFERENCE points elsewhere. A user's own clone has none: those tests skip.
REFERENCE_DIR = Path(os.environ.get("FOWT_REFERENCE",
                                    ROOT.parent / "shared" / "reference" / "openfast_itibarge"))
REFERENCE_OUT = REFERENCE_DIR / "ITIBarge_chirp.out"
HAVE_REFERENCE = REFERENCE_OUT.exists()
needs_reference = pytest.mark.skipif(
    not HAVE_REFERENCE, reason=f"OpenFAST reference run not found at {REFERENCE_OUT} "
    "(../shared/reference beside the repository, or set FOWT_REFERENCE)")


@contextlib.contextmanager
def claim_domain_id(ids):
    """A ROS_DOMAIN_ID of `ids` that no other test process holds (an flock per id), or skip."""
    for did in ids:
        fh = open(f"/tmp/fowt_ros_domain_{did}.lock", "w")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            continue
        try:
            yield did
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
            fh.close()
        return
    pytest.skip(f"no free ROS_DOMAIN_ID in {ids.start}-{ids.stop - 1}")


# The rosco wheel (law rosco) exists for Linux x86_64 and Python >= 3.11, where the Makefile
# installs it; there a missing wheel fails the tests instead of skipping them.
ROSCO_WHEEL_HERE = (sys.platform == "linux" and platform.machine() == "x86_64"
                    and sys.version_info >= (3, 11))
needs_rosco_wheel = pytest.mark.skipif(not ROSCO_WHEEL_HERE,
                                       reason="the rosco wheel is for Linux x86_64, Python >= 3.11")
