"""README.md's "Your own arm" example, run verbatim: package-fmus --robot builds the two
FMUs of the PUMA 560's first three joints (nominal and true arm), and the closed loop in
fmpy, every parameter at its default (issue 22: the circle centred on the measured start,
entered by the smooth start), tracks the default circle to a few mm in 10 s."""

import re
import subprocess

from conftest import REPO


def test_readme_own_arm_example():
    text = (REPO / "docs" / "own-arm.md").read_text()
    match = re.search(r"<!-- own-arm-example -->\s*```bash\n(.*?)```", text, re.S)
    assert match, "docs/own-arm.md lost its marked 'Your own arm' example"
    for fmu in ("MyArmController.fmu", "MyArmPlant.fmu"):
        (REPO / "target" / "my-arm" / fmu).unlink(missing_ok=True)
    out = subprocess.run(["bash", "-euo", "pipefail", "-c", match.group(1)], cwd=REPO,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "wrote target/my-arm/MyArmController.fmu" in out.stdout, out.stdout
    assert "wrote target/my-arm/MyArmPlant.fmu" in out.stdout, out.stdout
    found = re.search(r"tracking error at t = 10 s: ([0-9.]+) mm \(circle radius: ([0-9.]+) mm\)",
                      out.stdout)
    assert found, out.stdout
    end, radius = float(found.group(1)), float(found.group(2))
    assert radius > 45.0  # the default circle: 0.1 x the reach (0.89 m), 89 mm
    assert end < 0.05 * radius, (end, radius)


def test_readme_own_arm_command_is_the_tested_one():
    """README.md's five-line "Your own arm" shows the packer command of the example above
    (docs/own-arm.md), which that test runs."""
    readme = (REPO / "README.md").read_text().split("## Your own arm", 1)[1]
    command = re.search(r"```sh\n(.*?)```", readme, re.S).group(1)
    example = re.search(r"<!-- own-arm-example -->\s*```bash\n(.*?)```",
                        (REPO / "docs" / "own-arm.md").read_text(), re.S).group(1)
    assert command.strip() and example.startswith(command), (command, example)
