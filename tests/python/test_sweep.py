"""scripts/sweep on Dask (issue 10): a LocalCluster sweep with resume, and a real
cluster (a `dask scheduler` and two `dask worker` processes on 127.0.0.1) of which one
worker is killed with SIGKILL in the middle of the sweep. In both, every run must be in
the output exactly once and its row bit-identical to the serial runner's (`ajfmu-run`
on the same spec, one process, in id order), `wall_s` excepted.
"""

import csv
import io
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ajfmu import cosim

REPO = Path(__file__).resolve().parents[2]
RUNNER = REPO / "target" / "release" / "ajfmu-run"
SWEEP = REPO / "scripts" / "sweep"
VENV_BIN = REPO / ".venv" / "bin"

pytestmark = pytest.mark.serial  # Dask clusters on every core


def spec_file(tmp_path, t_end, thetas1, thetas2):
    spec = {"controller": str(cosim.CONTROLLER_FMU), "plant": str(cosim.PLANT_FMU),
            "h": 1e-4, "T": t_end, "coupling": "gauss-seidel",
            "base": {"controller.alpha": 3.2, "plant.max_substep": 1e-4},
            "grid": {"plant.theta0[1]": thetas1, "plant.theta0[2]": thetas2},
            "cases": [{"controller.law": 1}, {"controller.law": 3}]}
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def serial_rows(spec):
    p = subprocess.run([str(RUNNER), str(spec)], capture_output=True, text=True, check=True)
    return p.stdout.splitlines()


def without_wall(lines):
    """header, {run id: row without wall_s} (asserting each id once)."""
    rows = list(csv.reader(io.StringIO("\n".join(lines) + "\n")))
    header, body = rows[0], rows[1:]
    wall = header.index("wall_s")
    by_id = {}
    for row in body:
        assert len(row) == len(header), row
        assert row[0] not in by_id, f"run {row[0]} is twice in the output"
        by_id[row[0]] = row[:wall] + row[wall + 1:]
    return header, by_id


def sweep_cmd(spec, out, *extra):
    return [str(SWEEP), str(spec), "--out", str(out), "--no-progress", *extra]


def test_local_cluster_sweep_and_resume(tmp_path):
    spec = spec_file(tmp_path, 0.3, [0.8, 1.2, 1.6], [0.3, 0.6])
    out = tmp_path / "out.csv"
    expected = without_wall(serial_rows(spec))
    assert len(expected[1]) == 12
    p = subprocess.run(sweep_cmd(spec, out, "--workers", "2", "--batch-size", "2"),
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert without_wall(out.read_text().splitlines()) == expected
    # Interrupted sweep: the last 5 rows lost, the 6th from the end cut in the middle.
    lines = out.read_text().splitlines()
    out.write_text("\n".join(lines[:-6]) + "\n" + lines[-6][:12])
    p = subprocess.run(sweep_cmd(spec, out, "--workers", "2"), capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "6 to run" in p.stderr, p.stderr
    text = out.read_text()
    lines = [line for line in text.splitlines() if line.count(",") == len(expected[0]) - 1]
    assert without_wall(lines) == expected
    # A rerun with everything there runs nothing.
    p = subprocess.run(sweep_cmd(spec, out), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and "0 to run" in p.stderr, p.stderr


def test_runner_per_batch_on_worker_processes_gives_the_same_rows(tmp_path):
    """The other ways scripts/sweep can run: worker processes, a runner process per batch
    (`ajfmu-run --runs`) instead of one kept alive per worker, fixed batches."""
    spec = spec_file(tmp_path, 0.3, [0.8, 1.6], [0.3, 0.6])
    out = tmp_path / "out.csv"
    expected = without_wall(serial_rows(spec))
    p = subprocess.run(sweep_cmd(spec, out, "--processes", "--runner-per-batch",
                                 "--batch-size", "3"),
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert without_wall(out.read_text().splitlines()) == expected


def test_guided_batches_cover_every_run_once_and_shrink():
    from ajfmu.sweep import batches

    ids = list(range(1000))
    b = batches(ids, n_workers=2)
    assert [i for batch in b for i in batch] == ids
    sizes = [len(batch) for batch in b]
    assert sizes[0] == 50 and sizes[-1] == 1  # at most 50; single runs at the end
    assert all(x >= y for x, y in zip(sizes, sizes[1:]))
    assert [len(batch) for batch in batches(ids[:7], 3)] == [3, 3, 1]


def test_sweep_refuses_a_bad_spec_before_any_run(tmp_path):
    spec = tmp_path / "bad.json"
    spec.write_text(json.dumps({"controller": str(cosim.CONTROLLER_FMU),
                                "plant": str(cosim.PLANT_FMU), "h": 1e-4, "T": 0.1,
                                "grid": {"plant.theta9[1]": [1.0]}}))
    out = tmp_path / "out.csv"
    p = subprocess.run(sweep_cmd(spec, out), capture_output=True, text=True, timeout=120)
    assert p.returncode != 0
    assert 'has no variable "theta9[1]"' in p.stderr, p.stderr
    assert not out.exists()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Processes:
    """Processes this test starts, each in its own session; all ended at exit."""

    def __init__(self, cwd):
        self.procs = []
        self.cwd = cwd

    def start(self, cmd, log, env=None):
        p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                             start_new_session=True, cwd=self.cwd, env=env)
        self.procs.append(p)
        return p

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + 10
        for p in self.procs:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
            try:  # the process group: what the worker's runner subprocesses left
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()


def runners_under(pid):
    """The ajfmu-run processes whose parent is `pid`."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue  # ended meanwhile
        if int(fields[1]) == pid and Path(cmdline[0].decode()).name == "ajfmu-run":
            found.append(int(stat.parent.name))
    return found


def data_rows(path):
    if not path.exists():
        return 0
    return max(0, path.read_text().count("\n") - 1)


def test_killed_worker_every_run_exactly_once(tmp_path):
    from dask.distributed import Client

    # 60 runs of 4 s (40000 steps each), 2 per task: 30 tasks over 2 workers.
    spec = spec_file(tmp_path, 4.0, [0.6, 0.8, 1.0, 1.2, 1.4, 1.6], [0.2, 0.35, 0.5, 0.65, 0.8])
    expected = without_wall(serial_rows(spec))
    assert len(expected[1]) == 60
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    out = tmp_path / "out.csv"
    logs = {name: open(tmp_path / f"{name}.log", "w") for name in
            ("scheduler", "worker1", "worker2", "sweep")}
    # The scheduler and workers run without the project's Python package on their path:
    # scripts/sweep ships its task function by value.
    bare = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    try:
        with Processes(tmp_path) as procs:
            procs.start([str(VENV_BIN / "dask"), "scheduler", "--host", "127.0.0.1",
                         "--port", str(port), "--no-dashboard"], logs["scheduler"], bare)
            workers = [procs.start([str(VENV_BIN / "dask"), "worker", address,
                                    "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny",
                                    "--no-dashboard", "--name", name], logs[name], bare)
                       for name in ("worker1", "worker2")]
            with Client(address, timeout=60) as client:
                client.wait_for_workers(2, timeout=120)
            sweep = procs.start(sweep_cmd(spec, out, "--scheduler", address,
                                          "--batch-size", "2"), logs["sweep"])
            deadline = time.monotonic() + 300
            while data_rows(out) < 6 and sweep.poll() is None:
                assert time.monotonic() < deadline, "the sweep does not progress"
                time.sleep(0.02)
            assert sweep.poll() is None, "the sweep ended before the kill: make it longer"
            rows_at_kill = data_rows(out)
            # the runs go through runners that stay alive on the workers between batches
            assert runners_under(workers[0].pid) + runners_under(workers[1].pid)
            os.kill(workers[0].pid, signal.SIGKILL)
            workers[0].wait(timeout=30)
            assert sweep.wait(timeout=600) == 0, (tmp_path / "sweep.log").read_text()
            assert workers[1].poll() is None
            # the sweep ended the runners it kept alive on the surviving worker
            assert runners_under(workers[1].pid) == [], runners_under(workers[1].pid)
    finally:
        for f in logs.values():
            f.close()
    assert rows_at_kill < 60
    sweep_log = (tmp_path / "sweep.log").read_text()
    assert "60 to run" in sweep_log, sweep_log
    assert without_wall(out.read_text().splitlines()) == expected


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
