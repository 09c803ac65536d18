"""Shared fixtures: the package on sys.path, the FMU paths, and the long closed-loop runs.

The FMUs are required: a missing FMU fails the tests that need it (no skips). Build them
with scripts/build-fmus. Long simulations are session-scoped and run once, also on several
pytest-xdist workers (`shared`: the first worker runs it, the others read its result).

Markers (scripts/test): `slow` (more than about 10 s: left out by `scripts/test --fast`),
`shipped` (needs the shipped FMUs of scripts/build-fmus, win64 DLLs and glibc 2.17: left
out with the development FMUs of `scripts/build-fmus --dev`), `serial` (must not share the
machine with other tests: wine, the Dask clusters; run after the parallel stage).
"""

import fcntl
import os
import pickle
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python"))

from ajfmu import cosim  # noqa: E402


def pytest_configure(config):
    for marker in ("slow: takes more than about 10 s (left out by scripts/test --fast)",
                   "shipped: needs the shipped FMUs of scripts/build-fmus (win64, glibc 2.17)",
                   "serial: must not run beside other tests (wine, Dask clusters)"):
        config.addinivalue_line("markers", marker)


def shared(tmp_path_factory, name, compute):
    """compute() once per test session: under pytest-xdist the first worker computes it
    and pickles the result into the session's common temporary directory, the others
    wait for it (a file lock) and read it; without xdist it is just compute()."""
    if "PYTEST_XDIST_WORKER" not in os.environ:
        return compute()
    root = tmp_path_factory.getbasetemp().parent
    path = root / f"{name}.pickle"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.is_file():
            return pickle.loads(path.read_bytes())
        value = compute()
        path.write_bytes(pickle.dumps(value))
        return value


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
def case1_fmu_controller_python_arm(controller_fmu, tmp_path_factory):
    """Proposed law, case 1, h = 1e-4 s, 20 s: controller FMU + Python arm model."""
    return shared(tmp_path_factory, "case1_fmu_controller_python_arm", lambda: cosim.run_case(
        "proposed", 1, controller="fmu", plant="python", controller_path=controller_fmu))


@pytest.fixture(scope="session")
def case1_fmu_controller_fmu_plant(controller_fmu, plant_fmu, tmp_path_factory):
    """Proposed law, case 1, h = 1e-4 s, 20 s: both FMUs."""
    return shared(tmp_path_factory, "case1_fmu_controller_fmu_plant", lambda: cosim.run_case(
        "proposed", 1, controller="fmu", plant="fmu", controller_path=controller_fmu,
        plant_path=plant_fmu))


@pytest.fixture(scope="session")
def case1_python_models(tmp_path_factory):
    """Proposed law, case 1, h = 1e-4 s, 20 s: Python controller + Python arm model."""
    return shared(tmp_path_factory, "case1_python_models", lambda: cosim.run_case(
        "proposed", 1, controller="python", plant="python"))
