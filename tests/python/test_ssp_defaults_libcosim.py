"""Issue 22, item 5's SSP clause: the SSP of every generated pair (target/ssp/<Name>Tracking.ssp,
`package-fmus --robot ... --ssp`, for every robot of robots/robots.txt) run at the engines'
defaults, every FMU parameter at its default, for the full default experiment of the SSD
(the controller's: 0 to 60 s at 1 ms), converges: |x - xd| at the end below 1 % of the
circle's radius, |u_i| never above u_max_i.

- libcosim (libcosimpy, `CosimExecution.from_ssp_file` with nothing else): the SSD's step,
  experiment and bound sets (which hold the start values);
- fmpy's `simulate_ssp` with the SSD's start, stop and step only (`ajfmu.ssp.fmpy_options`:
  fmpy reads none of them from the SSD), not its parameter sets. Its master starts every
  connection at 0, so the controller's first step sees θ = 0, x = 0; the generated
  controller holds u = 0 and waits for a measurement consistent with its kinematics
  before it latches the circle's centre (docs/ssp.md, docs/robot-controller.md).

xd is computed here from the controller's circle parameters about the x the controller
latched (the first sample it saw), not read from the FMU. Each run is one engine on one
archive; the five runs of each engine share one module fixture, one file per engine
(this one and test_ssp_defaults_fmpy.py, so that pytest-xdist runs them side by side).
"""

import pytest

from ajfmu import ssp as ssp_run
from ssp_defaults import archive, check_converged, robot_names

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs():
    return {name: ssp_run.libcosim_default_summary(archive(name)) for name in robot_names()}


@pytest.mark.parametrize("name", robot_names())
def test_libcosim_runs_the_generated_ssp_at_its_defaults_to_convergence(runs, name):
    r = runs[name]
    check_converged(r, name)
    # xd computed here agrees with the controller's own e = x - xd at the end (to the
    # one step by which the controller's sample of x lags libcosim's record of it)
    assert abs(r["e_end_fmu"] - r["e_end"]) < 0.001 * r["radius"]
