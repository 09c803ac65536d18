"""fmpy's simulate_ssp on the SSP of every generated pair, every parameter at its default,
for the SSD's full default experiment: converged (issue 22; the libcosim half and what is
checked: test_ssp_defaults_libcosim.py). fmpy reads no step or stop from the SSD, so the
SSD's start, stop and step are passed (`ajfmu.ssp.fmpy_options`), not its parameter sets
(fmpy applies no binding; the FMUs run at their own defaults). Its master starts every
connection at 0: the controller's first step sees θ = 0, x = 0, outputs u = 0 and latches
the circle's centre at its second step, on the plant's first output (docs/ssp.md).
"""

import pytest

from ajfmu import ssp as ssp_run
from ssp_defaults import archive, check_converged, robot_names

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs():
    return {name: ssp_run.fmpy_default_summary(archive(name)) for name in robot_names()}


@pytest.mark.parametrize("name", robot_names())
def test_fmpy_simulate_ssp_runs_the_generated_ssp_at_its_defaults_to_convergence(runs, name):
    r = runs[name]
    check_converged(r, name, extra_step=True)
    # the controller's first step saw fmpy's zero connectors: it held u = 0
    assert r["u_first"] == [0.0] * len(r["u_first"])
