"""Shared by tests/python/test_ssp_defaults_libcosim.py and test_ssp_defaults_fmpy.py (two
files so that pytest-xdist's loadfile runs the two engines on different workers): the
archives of the generated pairs and the convergence check."""

import pytest

from ajfmu import ssp as ssp_run
from conftest import REPO


def robot_names():
    lines = (REPO / "robots" / "robots.txt").read_text().splitlines()
    return [line.split()[0] for line in lines if line.strip() and not line.startswith("#")]


def archive(name):
    path = REPO / "target" / "ssp" / f"{name}Tracking.ssp"
    assert path.is_file(), f"{path} is missing: scripts/build-fmus writes it"
    return path


def check_converged(r, name, extra_step=False):
    """The run `r` (ajfmu.ssp.libcosim_default_summary / fmpy_default_summary) of robot
    `name`'s archive covered the SSD's default experiment (0 to 60 s at 1 ms) and ended
    within 1 % of the circle's radius, |u_i| never above u_max_i. `extra_step`: fmpy
    advances t by repeated addition while t < stop, which may take one step more than
    stop / h."""
    system = ssp_run.system(archive(name))
    h = system["osp_step"]
    assert (system["start"], system["stop"], h) == (0.0, 60.0, 1e-3)
    n = round((system["stop"] - system["start"]) / h)
    assert r["steps"] in ((n, n + 1) if extra_step else (n,))
    assert abs(r["t_end"] - system["stop"]) <= (1.5 * h if extra_step else 1e-9)
    assert r["finite"]
    assert r["radius"] > 0.0
    assert r["e_end"] < 0.01 * r["radius"], (name, r["e_end"], r["radius"])
    assert r["u_ratio"] <= 1.0, (name, r["u_ratio"])
