"""Sweeps of closed-loop runs on Dask, each task a batch of runs of the native runner.

    scripts/sweep SPEC.json [--out FILE.csv] [--scheduler tcp://HOST:PORT]
                  [--workers N] [--batch-size B] [--runner PATH] [--no-progress]

The spec is the runner's (runner/src/spec.rs; README, "Sweeps"). The client asks the
runner for the run table (`ajfmu-run SPEC --list`, which also checks every key against
the FMUs before anything runs), drops the runs already in --out (resume: a run is
identified by its id and its key values, both must match), cuts the rest into batches
and submits one task per batch. A task writes the spec to a temporary file on its
worker and runs `ajfmu-run SPEC --runs IDS`; its CSV rows come back to the client,
which appends them to --out as the tasks finish (so the file's rows are in completion
order, each run exactly once), with a progress bar on stderr.

Without --scheduler a `dask.distributed.LocalCluster` runs here with one worker process
per core, one thread each. With it, the workers of an existing cluster run the tasks:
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
import csv
import io
import json
import math
import os
import subprocess
import sys
import tempfile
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


def list_runs(spec, runner=RUNNER):
    """(header, rows) of `ajfmu-run --list`: the run ids and key values, as strings."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(spec, f)
    try:
        p = subprocess.run([str(runner), f.name, "--list"], capture_output=True, text=True)
    finally:
        os.unlink(f.name)
    if p.returncode != 0:
        raise SweepError(p.stderr.strip() or f"{runner} --list failed ({p.returncode})")
    rows = list(csv.reader(io.StringIO(p.stdout)))
    return rows[0], rows[1:]


def runner_header(spec, runner=RUNNER):
    """The CSV header of the runner's output for `spec` (`ajfmu-run --header`): run, the
    key columns, the metrics (which depend on the spec's windows)."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(spec, f)
    try:
        p = subprocess.run([str(runner), f.name, "--header"], capture_output=True, text=True)
    finally:
        os.unlink(f.name)
    if p.returncode != 0:
        raise SweepError(p.stderr.strip() or f"{runner} --header failed ({p.returncode})")
    return next(csv.reader(io.StringIO(p.stdout)))


def run_batch(spec, ids, runner):
    """Runs the runs `ids` of `spec` with the runner on this machine; returns its CSV
    (header and one row per run). Executed on a Dask worker."""
    import os
    import subprocess
    import tempfile

    fd, path = tempfile.mkstemp(suffix=".json", prefix="ajfmu-batch-")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(spec, f)
        p = subprocess.run([str(runner), path, "--runs", ",".join(map(str, ids))],
                           capture_output=True, text=True)
    finally:
        os.unlink(path)
    if p.returncode != 0:
        raise RuntimeError(f"ajfmu-run failed ({p.returncode}) on runs {ids}: {p.stderr}")
    return p.stdout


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


def batches(ids, size):
    return [ids[i:i + size] for i in range(0, len(ids), size)]


def sweep(spec_path, out, scheduler=None, workers=None, batch_size=None, runner=RUNNER,
          retries=3, progress=True, log=print):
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
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        size = batch_size or max(1, min(50, math.ceil(len(todo) / (4 * n_workers))))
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
            submitted = []
            for batch in batches(todo, size):
                fut = client.submit(run_batch, spec, batch, str(runner), pure=False)
                futures[fut.key] = batch
                attempts[fut.key] = 0
                submitted.append(fut)
            pending = as_completed(submitted)
            del submitted  # as_completed holds the futures until they are done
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
                    new = client.submit(run_batch, spec, batch, str(runner), pure=False)
                    futures[new.key] = batch
                    attempts[new.key] = tries + 1
                    pending.add(new)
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
    ap.add_argument("--batch-size", type=int, default=None,
                    help="runs per task (default: about 4 tasks per worker, at most 50)")
    ap.add_argument("--runner", default=str(RUNNER), help="path of ajfmu-run on the workers")
    ap.add_argument("--retries", type=int, default=3)
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    out = a.out or REPO / "out" / "sweeps" / (Path(a.spec).stem + ".csv")
    try:
        n = sweep(a.spec, out, scheduler=a.scheduler, workers=a.workers,
                  batch_size=a.batch_size, runner=a.runner, retries=a.retries,
                  progress=not a.no_progress,
                  log=lambda m: print(f"sweep: {m}", file=sys.stderr))
    except SweepError as exc:
        print(f"sweep: {exc}", file=sys.stderr)
        return 1
    print(f"sweep: {n} runs written to {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
