"""scripts/omsimulator-check (python/ajfmu/ssp_omsimulator.py) without OMSimulator, which
scripts/test does not have (docs/compatibility.md): the pieces that do not need it.

- The script skips with a message and exit status 0 when no Python imports OMSimulator,
  and refuses a `--python` that cannot, naming it.
- `problems` keeps OMSimulator's error and warning lines (its logger's prefixes) and
  Python's warnings and tracebacks, and nothing else.
- `rebind` (how case 2 of the paper's archive is run: "edit the bindings", docs/ssp.md)
  writes a copy whose SSD binds each component's case-2 set, every other member unchanged.
- `on_grid` keeps the samples on the 1 ms grid of a run logged after every 0.1 ms step.
"""

import subprocess
import sys
import zipfile

import numpy as np
import pytest

from ajfmu import ssp
from ajfmu import ssp_omsimulator as om

REPO = om.REPO


def _venv_has_omsimulator():
    return subprocess.run([sys.executable, "-c", "import OMSimulator"],
                          capture_output=True).returncode == 0


@pytest.mark.skipif(_venv_has_omsimulator(), reason="this Python imports OMSimulator: the "
                    "script would run the whole check (scripts/omsimulator-check)")
def test_the_script_skips_without_omsimulator():
    env = {"PATH": "/usr/bin:/bin", "HOME": "/tmp", "OMSIMULATOR_PYTHON": sys.executable}
    r = subprocess.run([str(REPO / "scripts" / "omsimulator-check")], cwd=REPO, env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "OMSimulator not found" in r.stdout and "skipped" in r.stdout
    r = subprocess.run([str(REPO / "scripts" / "omsimulator-check"), "--python", sys.executable],
                       cwd=REPO, env=env, capture_output=True, text=True)
    assert r.returncode != 0
    assert f"{sys.executable} cannot import OMSimulator" in r.stderr


def test_problems_are_its_error_and_warning_lines():
    text = "\n".join([
        "info:    Result file: PlanarArmTracking_res.mat (bufferSize=10)",
        "warning: [fmi2logger] controller: step size",
        "error:   [setReal] Unknown signal \"model.root.controller.l1\"",
        "  Warning: could not parse",
        "Traceback (most recent call last):",
        "info:    Alg. loop (size 10/42)",
    ])
    assert om.problems(text) == [
        "warning: [fmi2logger] controller: step size",
        "error:   [setReal] Unknown signal \"model.root.controller.l1\"",
        "  Warning: could not parse",
        "Traceback (most recent call last):",
    ]


def test_rebind_binds_the_case_2_sets(tmp_path):
    path = ssp.SSP
    copy = om.rebind(path, 2, tmp_path)
    assert ssp.system(path)["bindings"] == {"controller": ["resources/case1_controller.ssv"],
                                            "plant": ["resources/case1_plant.ssv"]}
    assert ssp.system(copy)["bindings"] == {"controller": ["resources/case2_controller.ssv"],
                                            "plant": ["resources/case2_plant.ssv"]}
    with zipfile.ZipFile(path) as a, zipfile.ZipFile(copy) as b:
        assert a.namelist() == b.namelist()
        for name in a.namelist():
            if name != "SystemStructure.ssd":
                assert a.read(name) == b.read(name), name
    # what the copy binds is each component's case-2 set, which differs from case 1's
    case1, case2 = ssp.case_sets(path, 1), ssp.case_sets(path, 2)
    for component, (source,) in ssp.system(copy)["bindings"].items():
        assert ssp.read_ssv(copy, source) == case2[component]
    assert case2 != case1


def test_on_grid_keeps_the_1_ms_samples():
    # time by repeated addition of 1e-4, as a master logging every step writes it
    t = np.cumsum(np.r_[0.0, np.full(20_000, 1e-4)])
    run = {"time": t, "plant.x[1]": np.arange(t.size, dtype=float)}
    got = om.on_grid(run)
    assert got["time"].size == 2001
    np.testing.assert_allclose(got["time"], np.arange(2001) * 1e-3, atol=1e-10)
    np.testing.assert_array_equal(got["plant.x[1]"], np.arange(0, 20_001, 10, dtype=float))
