"""Shared fixtures: the package on sys.path, the FMU paths, and the long closed-loop runs.

The FMUs are required: a missing FMU fails the tests that need it (no skips). Build them
with scripts/build-fmus. Long simulations are session-scoped and run once.
"""

import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python"))

from ajfmu import cosim  # noqa: E402


def pytest_configure(config):
    # The fast tier (scripts/test --fast) runs `pytest -m "not slow"`.
    config.addinivalue_line(
        "markers", "slow: takes more than about 10 s (left out by scripts/test --fast)")


def _require(path):
    assert path.is_file(), f"{path} is missing: build the FMUs with scripts/build-fmus"
    return path


@pytest.fixture(scope="session")
def controller_fmu():
    return _require(cosim.CONTROLLER_FMU)


@pytest.fixture(scope="session")
def plant_fmu():
    return _require(cosim.PLANT_FMU)


@pytest.fixture(scope="session")
def case1_fmu_controller_python_arm(controller_fmu):
    """Proposed law, case 1, h = 1e-4 s, 20 s: controller FMU + Python arm model."""
    return cosim.run_case("proposed", 1, controller="fmu", plant="python",
                          controller_path=controller_fmu)


@pytest.fixture(scope="session")
def case1_fmu_controller_fmu_plant(controller_fmu, plant_fmu):
    """Proposed law, case 1, h = 1e-4 s, 20 s: both FMUs."""
    return cosim.run_case("proposed", 1, controller="fmu", plant="fmu",
                          controller_path=controller_fmu, plant_path=plant_fmu)


@pytest.fixture(scope="session")
def case1_python_models():
    """Proposed law, case 1, h = 1e-4 s, 20 s: Python controller + Python arm model."""
    return cosim.run_case("proposed", 1, controller="python", plant="python")
