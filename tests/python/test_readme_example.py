"""README.md's fmpy example, run verbatim: it must work as a new user pastes it."""
import contextlib
import io
import os
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- readme-example -->\s*```python\n(.*?)```", text, re.S)
    assert match, "README.md lost its marked fmpy example"
    return match.group(1)


def test_readme_example_runs_and_tracks():
    code = readme_example()
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, "README.md example", "exec"), {"__name__": "__readme__"})
    finally:
        os.chdir(cwd)
    printed = out.getvalue()
    match = re.search(r"tracking error at t = 2\.0 s: ([-+0-9.]+) m, ([-+0-9.]+) m", printed)
    assert match, printed
    # The arm starts 0.67 m away from the circle; after 2 s of case 1 the error must be
    # well below that (the math core's own closed loop reaches 3.4 cm at 2 s).
    e1, e2 = float(match.group(1)), float(match.group(2))
    assert (e1 * e1 + e2 * e2) ** 0.5 < 0.1


def test_readme_results_are_the_committed_output_of_scripts_reproduce():
    text = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- results -->\n(.*?)\n<!-- /results -->", text, re.S)
    assert match, "README.md lost its results section"
    produced = (ROOT / "docs" / "results" / "table1.md").read_text().strip()
    assert match.group(1).strip() == produced, (
        "README.md's results differ from docs/results/table1.md: rerun scripts/reproduce "
        "and paste the table")
    for figure in re.findall(r"\]\((docs/results/[^)]+\.png)\)", text):
        assert (ROOT / figure).is_file(), figure
