"""The `ajfmu` command (python/ajfmu/cli.py, issue 16): every tool of the package is a
subcommand with --help, the console script is installed, the package has no import
cycle (robustness, step_modes and gamma_k_probe imported each other), and a long run shows
its progress."""
import ast
import os
import subprocess
import sys

import pytest

from conftest import REPO
from ajfmu import cli

PACKAGE = REPO / "python" / "ajfmu"
AJFMU = REPO / ".venv" / "bin" / "ajfmu"


def imports_of(path, modules):
    """The modules of the package that `path` imports, at top level or in a function."""
    deps = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            parts = (node.module or "").split(".")
            if node.level == 1 and node.module:
                deps.add(parts[0])
            elif node.level == 1 or node.module == "ajfmu":
                deps.update(a.name for a in node.names)
            elif parts[0] == "ajfmu":
                deps.add(parts[1])
        elif isinstance(node, ast.Import):
            deps.update(a.name.split(".")[1] for a in node.names if a.name.startswith("ajfmu."))
    return deps & modules


def test_the_package_has_no_import_cycle():
    modules = {p.stem for p in PACKAGE.glob("*.py")}
    graph = {m: imports_of(PACKAGE / f"{m}.py", modules) for m in modules}
    assert graph["gamma_k_probe"] >= {"robustness"}  # the check sees lazy imports too

    def visit(m, path):
        for d in graph[m]:
            assert d not in path, f"import cycle: {' -> '.join(path + [d])}"
            visit(d, path + [d])

    for m in sorted(graph):
        visit(m, [m])


def test_every_tool_module_is_a_subcommand():
    tools = {p.stem for p in PACKAGE.glob("*.py")
             if p.stem not in ("__main__", "cli") and "def main(" in p.read_text()}
    assert tools == {module for module, _ in cli.COMMANDS.values()}


@pytest.mark.parametrize("command", sorted(cli.COMMANDS))
def test_help_of_each_subcommand(command, capsys):
    try:
        cli.main([command, "--help"])
    except SystemExit as e:
        assert e.code in (0, None), (command, e.code)
    out = capsys.readouterr().out
    # "usage: ajfmu COMMAND", or the script's name (scripts/sweep, scripts/pose-map)
    assert out.startswith("usage: ") and command in out.splitlines()[0], out


def test_the_console_script_lists_every_command():
    assert AJFMU.is_file(), f"{AJFMU} is missing: scripts/setup installs it"
    out = subprocess.run([str(AJFMU), "--help"], capture_output=True, text=True, check=True)
    for command in cli.COMMANDS:
        assert f"\n  {command} " in out.stdout, command
    bad = subprocess.run([str(AJFMU), "no-such-tool"], capture_output=True, text=True)
    assert bad.returncode == 2 and "invalid choice: 'no-such-tool'" in bad.stderr


def test_ajfmu_run_prints_the_rmse_of_a_short_loop(capsys):
    """`ajfmu run` with the Python models for 0.05 s: the RMSE it prints is cosim.rmse of
    the same run."""
    from ajfmu import cosim

    assert cli.main(["run", "proposed", "1", "--controller", "python", "--plant", "python",
                     "--t-end", "0.05"]) == 0
    printed = capsys.readouterr().out
    r = cosim.run_case("proposed", 1, controller="python", plant="python", t_end=0.05)
    e1, e2 = cosim.rmse(r)
    assert f"RMSE x1 {e1:.6f} m, x2 {e2:.6f} m" in printed, printed


def test_a_long_run_shows_a_progress_bar_on_stderr():
    """`ajfmu run` (here for 0.05 s with the Python models: 500 communication steps and the
    sample at the end, 501 controller steps) draws a tqdm bar on stderr, to its end; stdout
    holds only the result."""
    env = {**os.environ, "PYTHONPATH": str(REPO / "python")}
    r = subprocess.run([sys.executable, "-m", "ajfmu", "run", "proposed", "1", "--controller",
                        "python", "--plant", "python", "--t-end", "0.05"],
                       capture_output=True, text=True, env=env, cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr
    last = r.stderr.replace("\r", "\n").strip().splitlines()[-1]
    assert last.startswith("law proposed case 1: 100%") and "501/501" in last, r.stderr
    assert r.stdout.startswith("law proposed, case 1,") and "RMSE x1" in r.stdout, r.stdout
    assert "%|" not in r.stdout, r.stdout
