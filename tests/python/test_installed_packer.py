"""The installed packer (issue 19): `package-fmus --stage` strips the FMU binaries of the
source tree's build into a folder, `AJFMU_EMBED=folder cargo install --path .` compiles them
into the packer (build.rs), and that packer, run from another directory with an empty PATH
(no cargo, no objcopy), writes FMUs to its working directory whose binaries, model
description, resources and documentation are those of the source tree's packer (the
binaries are the staged ones).

Slow: it builds the packer in target/install, a copy of target/release on the first run, so
that only the library and the packer compile, not their dependencies.
"""

import os
import shutil
import subprocess
import zipfile

import pytest

from conftest import REPO

PACKER = REPO / "target" / "release" / "package-fmus"
ARGS = ["--robot", "puma560_3dof.urdf", "--tip", "wrist", "--task", "xyz", "--name", "Arm"]


@pytest.mark.slow
def test_installed_packer_runs_outside_the_tree_without_tools(tmp_path):
    assert PACKER.is_file(), f"{PACKER} is missing: cargo build --release --bins"
    stage = tmp_path / "stage"
    subprocess.run([PACKER, "--stage", stage, "--platforms", "linux64"], check=True,
                   capture_output=True)
    cargo = shutil.which("cargo")
    assert cargo, "cargo is needed to install the packer"
    # Its own target folder (the embedding build must not replace target/release's packer,
    # which the other tests run), seeded from target/release on the first run: the
    # dependencies are the same compilations, so only the library and the packer build
    # (17 s against minutes for the dependencies on 2 cores; docs/testing.md).
    install_dir = REPO / "target" / "install"
    if not (install_dir / "release").exists():
        install_dir.mkdir(parents=True, exist_ok=True)
        subprocess.run(["cp", "-a", REPO / "target" / "release", install_dir / "release"],
                       check=True)
    subprocess.run([cargo, "install", "--offline", "--quiet", "--locked", "--path", REPO,
                    "--bin", "package-fmus", "--root", tmp_path / "inst", "--target-dir",
                    install_dir],
                   check=True, env={**os.environ, "AJFMU_EMBED": str(stage)})
    installed = tmp_path / "inst" / "bin" / "package-fmus"
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(REPO / "robots" / "puma560_3dof.urdf", work)
    r = subprocess.run([installed, *ARGS], cwd=work, env={"PATH": ""}, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in work.glob("*.fmu")) == ["ArmController.fmu", "ArmPlant.fmu"]
    # The same FMUs from the source tree's packer (which strips target/'s build now).
    ref = tmp_path / "ref"
    subprocess.run([PACKER, *ARGS, "--out", ref, "--platforms", "linux64"], cwd=REPO / "robots",
                   check=True, capture_output=True)
    for name in ["ArmController.fmu", "ArmPlant.fmu"]:
        with zipfile.ZipFile(work / name) as a, zipfile.ZipFile(ref / name) as b:
            assert sorted(a.namelist()) == sorted(b.namelist())
            for f in a.namelist():
                if f == "modelDescription.xml":
                    strip = lambda x: b"\n".join(  # noqa: E731
                        line for line in x.splitlines() if b"generationDateAndTime" not in line)
                    assert strip(a.read(f)) == strip(b.read(f)), f
                elif f.startswith("binaries/") and not f.endswith("/"):
                    # The staged binary, stripped at --stage time; its .gnu_debuglink names
                    # the crate's debug file (robot3_controller.so.debug), not the FMU's.
                    crate = ("robot3_controller" if "Controller" in name else "robot3_plant")
                    assert a.read(f) == (stage / "linux64" / f"{crate}.so").read_bytes(), f
                else:
                    assert a.read(f) == b.read(f), f"{name}: {f} differs"
    # A platform it does not carry is refused with the reason.
    r = subprocess.run([installed, *ARGS, "--platforms", "win64", "--out", tmp_path / "w"],
                       cwd=work, env={"PATH": ""}, capture_output=True, text=True)
    assert r.returncode == 1 and "carries no win64 binary" in r.stderr, r.stderr
