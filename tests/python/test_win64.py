"""The same numbers on linux64 and win64 (issue 11): the paper's case 1 closed loop for
20 s (200,000 steps of h = 1e-4 s, Gauss-Seidel), run by the Rust `fmi` crate master
(examples/fmi_crate_case1) natively against binaries/linux64/*.so and, cross-built for
Windows, under wine against binaries/win64/*.dll, gives the same u bit for bit: the step
path's transcendental functions come from the pure-Rust libm (src/math.rs), not from each
platform's C library. The CSV holds every u in Rust's shortest round-trip form, so equal
text is equal bits. The Windows executable is built by scripts/test-win64.

The same through the crate's FMI 3.0 import (`--fmi 3`, issue 21, docs/fmi3.md): the FMI 3
archives of target/fmu3, binaries/x86_64-windows/*.dll under wine, give the linux64 FMI 3
run's u and the linux64 FMI 2 run's u, bit for bit."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
# scripts/test-win64 builds it with the FMUs' profile (WIN64_TEST_PROFILE)
EXE = (ROOT / "target" / "win64" / "x86_64-win7-windows-gnu"
       / os.environ.get("WIN64_TEST_PROFILE", "fmu-release") / "examples" / "fmi_crate_case1.exe")
STEPS = "200000"
FMU_DIR = {"2": ROOT / "target" / "fmu", "3": ROOT / "target" / "fmu3"}

pytestmark = [pytest.mark.shipped, pytest.mark.serial, pytest.mark.slow]  # wine


def native(version, out):
    """The linux64 run through the crate's FMI `version` import; the CSV's lines."""
    subprocess.run(["cargo", "run", "--quiet", "--release", "--example", "fmi_crate_case1",
                    "--", "--fmi", version, "--steps", STEPS, "--fmu-dir",
                    str(FMU_DIR[version]), str(out)], cwd=ROOT, check=True)
    return out.read_text().splitlines()


def windows(version, out):
    """The same under wine, the win64 executable on the archives' Windows DLLs."""
    assert EXE.is_file(), f"{EXE} is missing: run scripts/test-win64 (scripts/test does)"
    env = dict(os.environ, WINEPREFIX=str(ROOT / "target" / "wine"), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    subprocess.run(["wine", str(EXE), "--fmi", version, "--steps", STEPS, "--fmu-dir",
                    str(FMU_DIR[version]), str(out)], cwd=ROOT, env=env, check=True,
                   timeout=600)
    return out.read_text().splitlines()


def assert_same(a, b, what):
    assert len(a) == len(b) == int(STEPS) + 1, what
    first = next((k for k, (x, y) in enumerate(zip(a, b)) if x != y), None)
    assert first is None, f"{what}: first difference at row {first}: {a[first]} vs {b[first]}"


@pytest.fixture(scope="module")
def linux64_fmi2(tmp_path_factory):
    return native("2", tmp_path_factory.mktemp("win64") / "linux64-fmi2.csv")


def test_case1_u_is_bit_identical_on_linux64_and_win64(tmp_path, linux64_fmi2):
    a = linux64_fmi2
    assert_same(a, windows("2", tmp_path / "win64.csv"), "FMI 2, linux64 vs win64")
    # The run is the converging case 1 (not a trivially constant u).
    u_end = [float(v) for v in a[-1].split(",")[1:]]
    assert len(set(a[1:])) > 1000 and all(abs(v) < 100 for v in u_end)


def test_case1_through_fmi3_is_bit_identical_on_linux64_and_win64(tmp_path, linux64_fmi2):
    linux64 = native("3", tmp_path / "linux64-fmi3.csv")
    assert_same(linux64, linux64_fmi2, "linux64, FMI 3 vs FMI 2 archives")
    assert_same(windows("3", tmp_path / "win64-fmi3.csv"), linux64,
                "FMI 3, win64 (x86_64-windows DLLs) vs linux64")
