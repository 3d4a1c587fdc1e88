"""Shared fixtures: the repository's folders, and Pinocchio with its robots where installed.

Pinocchio's tests skip without it, unless UNICYCLE_REQUIRE_PINOCCHIO=1 (CI) makes its absence
a failure."""
import os
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "cli" / "tests" / "data"


def pinocchio_or_skip():
    try:
        import pinocchio
    except ImportError:
        if os.environ.get("UNICYCLE_REQUIRE_PINOCCHIO") == "1":
            pytest.fail("UNICYCLE_REQUIRE_PINOCCHIO=1 but pinocchio is not importable")
        pytest.skip("pinocchio is not installed (pip install pin example-robot-data)")
    return pinocchio


def robots_or_skip():
    d = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
    if not d.is_dir():
        if os.environ.get("UNICYCLE_REQUIRE_PINOCCHIO") == "1":
            pytest.fail(f"UNICYCLE_REQUIRE_PINOCCHIO=1 but {d} is missing (pip install example-robot-data)")
        pytest.skip("example-robot-data is not installed")
    return d


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def data():
    return DATA
