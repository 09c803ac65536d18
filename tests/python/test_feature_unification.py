"""One dependency build per target (issue 16, docs/testing.md "The win64 stage").

The win64 FMU build (scripts/build-fmus: the FMU crates, profile fmu-release) and the win64
test build (scripts/test-win64: tests/win64 and the example of the main crate, with its
dev-dependencies, the same target and profile) share their compiled dependencies only if
cargo plans every crate they have in common as the same unit: same features, profile,
platform. A dev-dependency (the `fmi` crate) that enables more features of a shared crate
(serde, log, typenum, fmi-sys; syn, under serde_derive, on the host) makes cargo compile that
crate, everything above it and the library a second time: 168 crates in a cold CI run before
Cargo.toml declared those features itself. This test fails, naming the units, when the two
plans differ again (a new or updated dependency): add the features it names to the main
crate's [dependencies] or [build-dependencies] (Cargo.toml says why they are there).

The plans are cargo's own (`cargo build --unit-graph`, nothing is compiled), for the
standard Windows GNU target (the same cfg as scripts/win64-env's) and for linux.
"""

import json
import os
import re
import subprocess

import pytest

from conftest import REPO


def fmu_packages():
    names = []
    for manifest in sorted((REPO / "fmus").glob("*/Cargo.toml")):
        names += re.findall(r'^name\s*=\s*"([^"]+)"', manifest.read_text(), re.M)
    assert len(names) >= 7, names
    return names


def planned_units(target, *args):
    """{(package, kind, platform, mode): {(features, profile)}} of the libraries, proc-macros
    and build scripts cargo would build (`--unit-graph` is unstable: RUSTC_BOOTSTRAP)."""
    out = subprocess.run(
        ["cargo", "build", "--offline", "--unit-graph", "-Zunstable-options", "--target", target,
         "--profile", "fmu-release", *args],
        cwd=REPO, check=True, capture_output=True, text=True,
        env=dict(os.environ, RUSTC_BOOTSTRAP="1")).stdout
    units = {}
    for unit in json.loads(out)["units"]:
        kind = unit["target"]["kind"][0]
        if kind not in ("lib", "proc-macro", "custom-build"):
            continue  # the cdylibs, tests and examples themselves
        key = (unit["pkg_id"].rpartition("#")[2], kind, unit["platform"], unit["mode"])
        units.setdefault(key, set()).add(
            (tuple(unit["features"]), json.dumps(unit["profile"], sort_keys=True)))
    return units


@pytest.mark.parametrize("target", ["x86_64-pc-windows-gnu", "x86_64-unknown-linux-gnu"])
def test_fmu_build_and_test_build_plan_shared_units_alike(target):
    fmus = planned_units(target, *[arg for p in fmu_packages() for arg in ("-p", p)])
    tests = planned_units(target, "-p", "adaptive-jacobian-fmu", "--no-default-features",
                          "--test", "win64", "--example", "fmi_crate_case1")
    names = {key[0].partition("@")[0] for key in tests}
    assert {"nalgebra", "serde", "fmi"} <= names  # the real graphs
    # Criterion (the benches) is a dev-dependency on the build machine only (Cargo.toml):
    # the win64 test build leaves it and its dependencies out.
    assert ("criterion" in names) == ("windows" not in target)
    shared = fmus.keys() & tests.keys()
    assert len(shared) == len(fmus), sorted(fmus.keys() - tests.keys(), key=str)
    differ = {key: (fmus[key], tests[key]) for key in shared if fmus[key] != tests[key]}
    assert not differ, "\n".join(
        f"{key}: FMU build features {sorted(a[0] for a in fmu)}, test build "
        f"{sorted(b[0] for b in test)}" for key, (fmu, test) in sorted(differ.items(), key=str))
