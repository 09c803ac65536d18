"""The same numbers on linux64 and win64 (issue 11): the paper's case 1 closed loop for
20 s (200,000 steps of h = 1e-4 s, Gauss-Seidel), run by the Rust `fmi` crate master
(examples/fmi_crate_case1) natively against binaries/linux64/*.so and, cross-built for
Windows, under wine against binaries/win64/*.dll, gives the same u bit for bit: the step
path's transcendental functions come from the pure-Rust libm (src/math.rs), not from each
platform's C library. The CSV holds every u in Rust's shortest round-trip form, so equal
text is equal bits. The Windows executable is built by scripts/test-win64."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
# scripts/test-win64 builds it with the FMUs' profile (WIN64_TEST_PROFILE)
EXE = (ROOT / "target" / "win64" / "x86_64-win7-windows-gnu"
       / os.environ.get("WIN64_TEST_PROFILE", "fmu-release") / "examples" / "fmi_crate_case1.exe")
STEPS = "200000"

pytestmark = [pytest.mark.shipped, pytest.mark.serial, pytest.mark.slow]  # wine


def test_case1_u_is_bit_identical_on_linux64_and_win64(tmp_path):
    assert EXE.is_file(), f"{EXE} is missing: run scripts/test-win64 (scripts/test does)"
    native = tmp_path / "linux64.csv"
    windows = tmp_path / "win64.csv"
    subprocess.run(["cargo", "run", "--quiet", "--release", "--example", "fmi_crate_case1",
                    "--", "--steps", STEPS, str(native)], cwd=ROOT, check=True)
    env = dict(os.environ, WINEPREFIX=str(ROOT / "target" / "wine"), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    subprocess.run(["wine", str(EXE), "--steps", STEPS, "--fmu-dir",
                    str(ROOT / "target" / "fmu"), str(windows)], cwd=ROOT, env=env,
                   check=True, timeout=600)
    a = native.read_text().splitlines()
    b = windows.read_text().splitlines()
    assert len(a) == len(b) == int(STEPS) + 1
    first = next((k for k, (x, y) in enumerate(zip(a, b)) if x != y), None)
    assert first is None, f"first difference at row {first}: {a[first]} vs {b[first]}"
    # The run is the converging case 1 (not a trivially constant u).
    u_end = [float(v) for v in a[-1].split(",")[1:]]
    assert len(set(a[1:])) > 1000 and all(abs(v) < 100 for v in u_end)
