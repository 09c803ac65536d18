"""Sweeps of closed-loop runs on Dask, each task a batch of runs of the native runner.

    scripts/sweep SPEC.json [--out FILE.csv] [--scheduler tcp://HOST:PORT]
                  [--workers N] [--processes] [--batch-size B] [--runner-per-batch]
                  [--runner PATH] [--no-progress]

The spec is the runner's (runner/src/spec.rs; README, "Sweeps"). The client asks the
runner for the run table (`ajfmu-run SPEC --list`, which also checks every key against
the FMUs before anything runs), drops the runs already in --out (resume: a run is
identified by its id and its key values, both must match), cuts the rest into batches
and submits one task per batch. A task hands its run ids to a runner that stays alive on
its worker (`ajfmu-run SPEC --serve`, started by the worker's first task of the sweep and
kept by a worker plugin, so that a batch costs neither a process start nor the unzip of
the FMUs; --runner-per-batch starts `ajfmu-run SPEC --runs IDS` per batch instead); its
CSV rows come back to the client, which appends them to --out as the tasks finish (so
the file's rows are in completion order, each run exactly once), with a progress bar on
stderr. Unless --batch-size fixes it, a batch is about 1/(4 x workers) of the runs not
yet handed out, at most 50 runs and at least 1: large batches first, single runs at the
end, so that no worker idles while another finishes a long last batch.

Without --scheduler a `dask.distributed.LocalCluster` runs here with one worker per
core, one thread each, all in this process (the work is done by the runner processes,
so worker processes would only add their start-up; --processes starts them anyway).
With --scheduler, the workers of an existing cluster run the tasks:
each needs Python with dask (the task function is shipped by value, ajfmu need not be
installed there), the runner binary and the two FMUs at the paths the client sends
(absolute paths from the client's view: a shared file system or the same checkout at
the same place; --runner and the spec's paths can point elsewhere).

If a worker dies, the scheduler reruns its tasks elsewhere; a batch whose task fails
for any other reason is resubmitted (up to --retries times) and the sweep goes on. The
runner's output does not depend on the batching: a run's row is the same whichever
worker ran it in whichever batch (except `wall_s`).
"""

import argparse
import contextlib
import csv
import io
import json
import math
import os
import subprocess
import sys
import tempfile
import uuid
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
RUNNER = REPO / "target" / "release" / "ajfmu-run"


class SweepError(RuntimeError):
    pass


def resolve_spec(spec_path):
    """The spec as a dict, its FMU paths made absolute (relative to the current directory,
    as for the runner)."""
    spec = json.loads(Path(spec_path).read_text())
    for key in ("controller", "plant"):
        if isinstance(spec.get(key), str):
            spec[key] = str(Path(spec[key]).resolve())
    return spec


@contextlib.contextmanager
def spec_file(spec):
    """A temporary JSON file of `spec` (deleted on exit), for the runner's command line."""
    fd, path = tempfile.mkstemp(suffix=".json", prefix="ajfmu-spec-")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(spec, f)
        yield path
    finally:
        os.unlink(path)


def runner_stdout(spec, flag, runner=RUNNER):
    """stdout of `ajfmu-run SPEC flag` here; SweepError with the runner's message."""
    with spec_file(spec) as path:
        p = subprocess.run([str(runner), path, flag], capture_output=True, text=True)
    if p.returncode != 0:
        raise SweepError(p.stderr.strip() or f"{runner} {flag} failed ({p.returncode})")
    return p.stdout


def list_runs(spec, runner=RUNNER):
    """(header, rows) of `ajfmu-run --list`: the run ids and key values, as strings."""
    rows = list(csv.reader(io.StringIO(runner_stdout(spec, "--list", runner))))
    return rows[0], rows[1:]


def runner_header(spec, runner=RUNNER):
    """The CSV header of the runner's output for `spec` (`ajfmu-run --header`): run, the
    key columns, the metrics (which depend on the spec's windows)."""
    return next(csv.reader(io.StringIO(runner_stdout(spec, "--header", runner))))


class ServingRunner:
    """`ajfmu-run SPEC --serve` on this machine: one process for many batches."""

    def __init__(self, spec, runner):
        import collections
        import threading

        with spec_file(spec) as path:
            self.proc = subprocess.Popen([str(runner), path, "--serve"], text=True,
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         stderr=subprocess.PIPE)
            # Its stderr drained (a run that stops early says so there), the end kept for
            # an error message.
            self.stderr = collections.deque(maxlen=20)
            threading.Thread(target=self.stderr.extend, args=(self.proc.stderr,),
                             daemon=True).start()
            self.header = self.proc.stdout.readline()  # written once the spec is read
        if not self.header:
            raise RuntimeError(f"ajfmu-run --serve did not start ({self.proc.wait()}): "
                               + "".join(self.stderr))

    def run(self, ids):
        """The CSV of the runs `ids` (header and one row per run), as `--runs IDS`."""
        self.proc.stdin.write(",".join(map(str, ids)) + "\n")
        self.proc.stdin.flush()
        lines = [self.header]
        for line in self.proc.stdout:
            if line == "\n":
                return "".join(lines)
            lines.append(line)
        raise RuntimeError(f"ajfmu-run --serve ended ({self.proc.wait()}) on runs {ids}: "
                           + "".join(self.stderr))

    def close(self):
        try:
            self.proc.stdin.close()  # the runner ends at the end of its stdin
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()


def runner_pool_plugin():
    """A Dask worker plugin that keeps each worker's idle ServingRunners (per runner and
    spec) for the sweep's tasks, and ends them at teardown: when the sweep unregisters
    it, or when the worker closes. (Made here: dask is imported only by a sweep.)"""
    import threading

    from dask.distributed import WorkerPlugin

    class RunnerPool(WorkerPlugin):
        def __init__(self):
            self.idle = {}
            self.lock = threading.Lock()
            self.closed = False

        def __reduce__(self):  # sent to the workers empty
            return (type(self), ())

        def take(self, key):
            with self.lock:
                runners = self.idle.get(key)
                return runners.pop() if runners else None

        def give_back(self, key, runner):
            with self.lock:
                if not self.closed:
                    self.idle.setdefault(key, []).append(runner)
                    return
            runner.close()

        def teardown(self, worker):
            with self.lock:
                self.closed = True
                runners = [r for rs in self.idle.values() for r in rs]
                self.idle.clear()
            for r in runners:
                r.close()

    return RunnerPool()


def run_batch(spec, ids, runner, pool_name=None):
    """Runs the runs `ids` of `spec` with the runner on this machine; returns its CSV
    (header and one row per run). Executed on a Dask worker: through a ServingRunner kept
    by the worker's plugin `pool_name`, else by `ajfmu-run SPEC --runs IDS`."""
    pool = None
    if pool_name is not None:
        from dask.distributed import get_worker

        pool = get_worker().plugins.get(pool_name)
    if pool is None:
        with spec_file(spec) as path:
            p = subprocess.run([str(runner), path, "--runs", ",".join(map(str, ids))],
                               capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"ajfmu-run failed ({p.returncode}) on runs {ids}: {p.stderr}")
        return p.stdout
    key = (str(runner), json.dumps(spec, sort_keys=True))
    serving = pool.take(key) or ServingRunner(spec, runner)
    try:
        text = serving.run(ids)
    except BaseException:
        serving.close()
        raise
    pool.give_back(key, serving)
    return text


def drop_cut_row(out):
    """Truncates `out` after its last newline: a row cut by an interruption is run again."""
    if not out.exists():
        return
    data = out.read_bytes()
    if data and not data.endswith(b"\n"):
        with out.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def read_done(out, header, key_of_id):
    """Run ids already in `out` (resume). Refuses a file of another sweep."""
    drop_cut_row(out)
    if not out.exists() or out.stat().st_size == 0:
        return set()
    with out.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0] != header:
        raise SweepError(f"{out} has another header than this sweep's: "
                         f"{rows[0] if rows else []} != {header}")
    done = set()
    n_keys = len(key_of_id[0]) if key_of_id else 0
    for row in rows[1:]:
        if len(row) != len(header):
            continue  # not a complete row: run again
        run = int(row[0])
        if key_of_id.get(run) != tuple(row[1:1 + n_keys]):
            raise SweepError(f"{out}: run {run} has keys {row[1:1 + n_keys]}, this "
                             f"sweep's run {run} has {key_of_id.get(run)}")
        done.add(run)
    return done


def batches(ids, size=None, n_workers=1, max_size=50, per_worker=4):
    """`ids` cut into batches: of `size` runs if given; else each about 1/(per_worker x
    n_workers) of the runs left, at most max_size, at least 1 (guided self-scheduling:
    the last batches are single runs, so the workers finish together)."""
    out, i = [], 0
    while i < len(ids):
        n = size or max(1, min(max_size, math.ceil((len(ids) - i) / (per_worker * n_workers))))
        out.append(ids[i:i + n])
        i += n
    return out


def sweep(spec_path, out, scheduler=None, workers=None, batch_size=None, runner=RUNNER,
          retries=3, progress=True, log=print, processes=False, runner_per_batch=False):
    """Runs the sweep; returns the number of runs executed now."""
    import cloudpickle
    from dask.distributed import Client, LocalCluster, as_completed

    runner = Path(runner).resolve()
    if not runner.is_file():
        raise SweepError(f"{runner} does not exist (build it with scripts/build-fmus)")
    spec = resolve_spec(spec_path)
    keys_header, listed = list_runs(spec, runner)
    header = runner_header(spec, runner)
    if header[:len(keys_header)] != keys_header:
        raise SweepError(f"{runner}: --header {header} does not start with {keys_header}")
    key_of_id = {int(r[0]): tuple(r[1:]) for r in listed}
    out = Path(out)
    done = read_done(out, header, key_of_id)
    todo = [i for i in sorted(key_of_id) if i not in done]
    log(f"{len(key_of_id)} runs in the spec, {len(done)} already in {out}, {len(todo)} to run")
    if not todo:
        return 0

    # Ship run_batch by value: the workers need dask, not this package.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                               dashboard_address=None)
        client = Client(cluster)
    pool_name = None
    try:
        if not runner_per_batch:
            pool_name = f"ajfmu-runners-{uuid.uuid4().hex}"
            client.register_plugin(runner_pool_plugin(), name=pool_name)
        n_workers = max(1, sum(client.nthreads().values()))  # threads, in fact
        new_file = not out.exists() or out.stat().st_size == 0
        out.parent.mkdir(parents=True, exist_ok=True)
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=len(todo), unit="run", file=sys.stderr, smoothing=0.1)
        written = set()
        with out.open("a", newline="") as f:
            if new_file:
                f.write(",".join(header) + "\n")
                f.flush()
            attempts = {}
            futures = {}
            pending = as_completed()

            def submit(batch, tries):
                fut = client.submit(run_batch, spec, batch, str(runner), pool_name, pure=False)
                futures[fut.key] = batch
                attempts[fut.key] = tries
                pending.add(fut)  # as_completed holds the futures until they are done

            for batch in batches(todo, batch_size, n_workers):
                submit(batch, 0)
            for fut in pending:
                batch = futures.pop(fut.key)
                tries = attempts.pop(fut.key)
                try:
                    text = fut.result()
                except Exception as exc:  # noqa: BLE001 - a failed batch is retried
                    if tries >= retries:
                        raise SweepError(f"runs {batch} failed {tries + 1} times: {exc}") \
                            from exc
                    log(f"runs {batch[0]}..{batch[-1]} failed ({exc}); resubmitted")
                    submit(batch, tries + 1)
                    continue
                rows = list(csv.reader(io.StringIO(text)))
                if rows[0] != header:
                    raise SweepError(f"the runner's header {rows[0]} != {header}")
                for row in rows[1:]:
                    run = int(row[0])
                    if run in written:
                        continue
                    written.add(run)
                    f.write(",".join(row) + "\n")
                f.flush()
                if bar is not None:
                    bar.update(len(rows) - 1)
        if bar is not None:
            bar.close()
        missing = set(todo) - written
        if missing:
            raise SweepError(f"runs missing from the results: {sorted(missing)}")
        return len(written)
    finally:
        if pool_name is not None and cluster is None:
            try:  # ends the runners this sweep left on the cluster's workers
                client.unregister_worker_plugin(pool_name)
            except Exception as exc:  # noqa: BLE001 - the results are written already
                log(f"could not end the runners on the workers: {exc}")
        client.close()
        if cluster is not None:
            cluster.close()


def main(argv=None):
    ap = argparse.ArgumentParser(prog="scripts/sweep", description=__doc__.split("\n\n")[0])
    ap.add_argument("spec", help="sweep spec (JSON), as for ajfmu-run")
    ap.add_argument("--out", default=None,
                    help="CSV file of the results (default: out/sweeps/<spec name>.csv); "
                         "runs already in it are skipped")
    ap.add_argument("--scheduler", default=None,
                    help="address of an existing Dask scheduler, e.g. tcp://HOST:8786 "
                         "(default: a LocalCluster here, one worker per core)")
    ap.add_argument("--workers", type=int, default=None,
                    help="LocalCluster workers (default: the number of cores)")
    ap.add_argument("--processes", action="store_true",
                    help="LocalCluster workers as processes (default: threads here)")
    ap.add_argument("--batch-size", type=int, default=None,
                    help="runs per task (default: about 1/(4 x workers) of the runs left, "
                         "at most 50)")
    ap.add_argument("--runner-per-batch", action="store_true",
                    help="start ajfmu-run per batch instead of keeping one per worker")
    ap.add_argument("--runner", default=str(RUNNER), help="path of ajfmu-run on the workers")
    ap.add_argument("--retries", type=int, default=3)
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    out = a.out or REPO / "out" / "sweeps" / (Path(a.spec).stem + ".csv")
    try:
        n = sweep(a.spec, out, scheduler=a.scheduler, workers=a.workers,
                  batch_size=a.batch_size, runner=a.runner, retries=a.retries,
                  progress=not a.no_progress, processes=a.processes,
                  runner_per_batch=a.runner_per_batch,
                  log=lambda m: print(f"sweep: {m}", file=sys.stderr))
    except SweepError as exc:
        print(f"sweep: {exc}", file=sys.stderr)
        return 1
    print(f"sweep: {n} runs written to {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
