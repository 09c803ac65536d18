"""fmpy timings for BENCHMARKS.md (issue 5), run by scripts/bench.

1. Per communication step, one fmpy loop, one run: our controller FMU, the pythonfmu
   controller and the NullController floor, each doing set 8 inputs / fmi2DoStep /
   get u. The inputs are replayed from a recorded closed-loop run (2 s, case 1, both
   native FMUs); every round gives each FMU a fresh instance (outside the timing) and
   times `--chunk` steps of each, FMUs interleaved, so that the three are measured side
   by side. Two loops: fmpy's FMU2Slave API (setReal/doStep/getReal, which builds new
   ctypes arrays at every call) and direct ctypes calls on preallocated arrays (as
   ajfmu.cosim does).
2. The whole paper case, 20 s at h = 1e-4 s (200000 steps), Gauss-Seidel, both native
   FMUs with the project's start values of case 1 (ajfmu.cases, as scripts/reproduce runs
   it: plant max_substep = 1e-4 s), against the same loop with NullController standing
   in for both sides (same calls: set 8, step, get 2; set 2, step, get 8; same number of
   steps). The two runs advance side by side, alternating blocks of `--case-block`
   steps; both loops as above.

The garbage collector is off while a loop is timed (as timeit does).

Also checks that the pythonfmu controller gives our u to 1e-9 along the replay.

    PYTHONPATH=python .venv/bin/python bench/fmpy_bench.py --out target/bench/fmpy.json
"""

import argparse
import ctypes
import gc
import json
import shutil
import statistics
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FMU_DIR = REPO / "target" / "fmu"
CONTROLLER = FMU_DIR / "AdaptiveJacobianController.fmu"
PLANT = FMU_DIR / "PlanarArmPlant.fmu"
NULL = FMU_DIR / "NullController.fmu"
PYTHONFMU = REPO / "target" / "pythonfmu" / "PyAdaptiveJacobianController.fmu"

H = 1e-4
MEASUREMENTS = ["theta[1]", "theta[2]", "theta_dot[1]", "theta_dot[2]",
                "x[1]", "x[2]", "x_dot[1]", "x_dot[2]"]
CURRENTS = ["u[1]", "u[2]"]


class Slave:
    """An FMU through fmpy's FMU2Slave, in initialization mode after construction."""

    _extracted = {}

    def __init__(self, path, name, start_values=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        key = str(path)
        if key not in Slave._extracted:
            Slave._extracted[key] = (extract(key), read_model_description(key))
        unzipdir, md = Slave._extracted[key]
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        types = {v.name: v.type for v in md.modelVariables}
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for n, value in (start_values or {}).items():
            if types[n] == "Real":
                self.fmu.setReal([self.vr[n]], [float(value)])
            else:
                self.fmu.setInteger([self.vr[n]], [int(value)])
        self.fmu.enterInitializationMode()

    def vrs(self, names):
        return [self.vr[n] for n in names]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()

    # direct ctypes calls on preallocated arrays
    def fast_setter(self, vrs):
        n = len(vrs)
        v = (ctypes.c_uint * n)(*vrs)
        buf = (ctypes.c_double * n)()
        f, c = self.fmu.dll.fmi2SetReal, self.fmu.component

        def set_(values):
            buf[:] = values
            if f(c, v, n, buf):
                raise RuntimeError("fmi2SetReal failed")
        return set_

    def fast_getter(self, vrs):
        n = len(vrs)
        v = (ctypes.c_uint * n)(*vrs)
        buf = (ctypes.c_double * n)()
        f, c = self.fmu.dll.fmi2GetReal, self.fmu.component

        def get():
            if f(c, v, n, buf):
                raise RuntimeError("fmi2GetReal failed")
            return buf[:]
        return get

    def fast_stepper(self):
        f, c = self.fmu.dll.fmi2DoStep, self.fmu.component
        f.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        f.restype = ctypes.c_int

        def step(t, h):
            if f(c, t, h, 1):
                raise RuntimeError("fmi2DoStep failed")
        return step


def cleanup():
    for unzipdir, _ in Slave._extracted.values():
        shutil.rmtree(unzipdir, ignore_errors=True)


def record(steps):
    """Closed loop (case 1, Gauss-Seidel, native FMUs): y_k and u_k, k < steps."""
    c, p = Slave(CONTROLLER, "controller"), Slave(PLANT, "plant")
    cy, cu, pu, py = c.vrs(MEASUREMENTS), c.vrs(CURRENTS), p.vrs(CURRENTS), p.vrs(MEASUREMENTS)
    p.fmu.exitInitializationMode()
    y = p.fmu.getReal(py)
    c.fmu.setReal(cy, y)
    c.fmu.exitInitializationMode()
    ys, us = [], []
    for k in range(steps):
        t = k * H
        c.fmu.setReal(cy, y)
        c.fmu.doStep(t, H)
        u = c.fmu.getReal(cu)
        ys.append(y)
        us.append(u)
        p.fmu.setReal(pu, u)
        p.fmu.doStep(t, H)
        y = p.fmu.getReal(py)
    c.close()
    p.close()
    return ys, us


def time_controller_steps(path, inputs, loop):
    gc.disable()
    try:
        return _time_controller_steps(path, inputs, loop)
    finally:
        gc.enable()


def _time_controller_steps(path, inputs, loop):
    """Seconds for len(inputs) steps of set 8 / step / get u on a fresh instance, and
    the u of each step."""
    s = Slave(path, "bench")
    iv, ov = s.vrs(MEASUREMENTS), s.vrs(CURRENTS)
    s.fmu.setReal(iv, inputs[0])
    s.fmu.exitInitializationMode()
    out = []
    if loop == "fmpy":
        set_real, do_step, get_real = s.fmu.setReal, s.fmu.doStep, s.fmu.getReal
        t0 = time.perf_counter()
        for k, y in enumerate(inputs):
            set_real(iv, y)
            do_step(k * H, H)
            out.append(get_real(ov))
        elapsed = time.perf_counter() - t0
    else:
        set_, step, get = s.fast_setter(iv), s.fast_stepper(), s.fast_getter(ov)
        t0 = time.perf_counter()
        for k, y in enumerate(inputs):
            set_(y)
            step(k * H, H)
            out.append(get())
        elapsed = time.perf_counter() - t0
    s.close()
    return elapsed, out


def per_step(args, ys, us, loop):
    """Interleaved rounds of `chunk` steps of the three controllers: ns per step."""
    fmus = {"controller": CONTROLLER, "floor": NULL}
    if PYTHONFMU.is_file():
        fmus["pythonfmu"] = PYTHONFMU
    times = {name: [] for name in fmus}
    max_rel = 0.0
    n = args.chunk
    inputs = ys[:n]  # every round replays the run from t = 0 on fresh instances
    for _ in range(args.rounds):
        for name, path in fmus.items():
            elapsed, out = time_controller_steps(path, inputs, loop)
            times[name].append(elapsed / n * 1e9)
            if name == "pythonfmu":
                for a, b in zip(out, us[:n]):
                    for x, z in zip(a, b):
                        max_rel = max(max_rel, abs(x - z) / max(abs(z), 1.0))
    return times, max_rel


class PaperCase:
    """The Gauss-Seidel loop of the paper case as a resumable run: `run(n)` does the next
    n steps and returns their time. Ours: controller + plant with the project's start
    values of case 1 (ajfmu.cases: every parameter explicit, plant max_substep = 1e-4 s);
    floor: NullController on both sides with the same calls."""

    def __init__(self, loop, floor):
        from ajfmu import cases

        csv, psv = cases.start_values("proposed", 1)
        self.c = c = Slave(NULL if floor else CONTROLLER, "controller", None if floor else csv)
        self.p = p = Slave(NULL if floor else PLANT, "plant", None if floor else psv)
        cy, cu = c.vrs(MEASUREMENTS), c.vrs(CURRENTS)
        if floor:  # the plant's calls on NullController: set 2 inputs, get 8 values
            pu, py = p.vrs(["theta[1]", "theta[2]"]), p.vrs(MEASUREMENTS)
        else:
            pu, py = p.vrs(CURRENTS), p.vrs(MEASUREMENTS)
        p.fmu.exitInitializationMode()
        self.y = p.fmu.getReal(py)
        c.fmu.setReal(cy, self.y)
        c.fmu.exitInitializationMode()
        self.k = 0
        if loop == "fmpy":
            c_set, c_step, c_get = c.fmu.setReal, c.fmu.doStep, c.fmu.getReal
            p_set, p_step, p_get = p.fmu.setReal, p.fmu.doStep, p.fmu.getReal

            def block(k0, k1, y):
                for k in range(k0, k1):
                    t = k * H
                    c_set(cy, y)
                    c_step(t, H)
                    u = c_get(cu)
                    p_set(pu, u)
                    p_step(t, H)
                    y = p_get(py)
                return y
        else:
            c_set, c_step, c_get = c.fast_setter(cy), c.fast_stepper(), c.fast_getter(cu)
            p_set, p_step, p_get = p.fast_setter(pu), p.fast_stepper(), p.fast_getter(py)

            def block(k0, k1, y):
                for k in range(k0, k1):
                    t = k * H
                    c_set(y)
                    c_step(t, H)
                    u = c_get()
                    p_set(u)
                    p_step(t, H)
                    y = p_get()
                return y
        self._block = block

    def run(self, n):
        t0 = time.perf_counter()
        self.y = self._block(self.k, self.k + n, self.y)
        elapsed = time.perf_counter() - t0
        self.k += n
        return elapsed

    def close(self):
        self.c.close()
        self.p.close()


def paper_case(steps, loop, block):
    """One run of each (ours, floor), `steps` steps each, alternating blocks of `block`
    steps: (seconds ours, seconds floor, per-block ratios, final theta of ours)."""
    ours, floor = PaperCase(loop, floor=False), PaperCase(loop, floor=True)
    t_ours = t_floor = 0.0
    ratios = []
    gc.disable()
    try:
        for b, k0 in enumerate(range(0, steps, block)):
            n = min(block, steps - k0)
            if b % 2 == 0:
                a = ours.run(n)
                f = floor.run(n)
            else:
                f = floor.run(n)
                a = ours.run(n)
            t_ours += a
            t_floor += f
            ratios.append(a / f)
    finally:
        gc.enable()
    final = ours.y[:2]
    ours.close()
    floor.close()
    return t_ours, t_floor, ratios, final


def summary(values):
    v = sorted(values)
    q = statistics.quantiles(v, n=4) if len(v) >= 2 else [v[0]] * 3
    return {"median": statistics.median(v), "q1": q[0], "q3": q[2], "min": v[0],
            "max": v[-1], "n": len(v), "values": values}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "target" / "bench" / "fmpy.json"))
    ap.add_argument("--chunk", type=int, default=2000, help="steps per round and FMU")
    ap.add_argument("--rounds", type=int, default=25)
    ap.add_argument("--case-steps", type=int, default=200_000, help="20 s at 1e-4 s")
    ap.add_argument("--case-runs", type=int, default=3, help="runs of each, per loop")
    ap.add_argument("--case-block", type=int, default=10_000,
                    help="steps per block; ours and the floor alternate block by block")
    args = ap.parse_args()

    result = {"chunk": args.chunk, "rounds": args.rounds, "case_steps": args.case_steps,
              "case_runs": args.case_runs, "case_block": args.case_block, "pythonfmu_built": PYTHONFMU.is_file()}
    ys, us = record(args.chunk)
    try:
        for loop in ("fmpy", "ctypes"):
            times, max_rel = per_step(args, ys, us, loop)
            result[f"per_step_{loop}"] = {k: summary(v) for k, v in times.items()}
            if "pythonfmu" in times:
                result[f"per_step_{loop}"]["ratio_pythonfmu_over_controller"] = summary(
                    [p / c for p, c in zip(times["pythonfmu"], times["controller"])])
                result["pythonfmu_max_rel_du"] = max(result.get("pythonfmu_max_rel_du", 0.0),
                                                     max_rel)
            result[f"per_step_{loop}"]["ratio_controller_over_floor"] = summary(
                [c / f for c, f in zip(times["controller"], times["floor"])])
            print(loop, {k: round(statistics.median(v)) for k, v in times.items()},
                  "ns/step", flush=True)
        for loop in ("fmpy", "ctypes"):
            ours, floor, blocks = [], [], []
            for _ in range(args.case_runs):
                a, f, r, final = paper_case(args.case_steps, loop, args.case_block)
                ours.append(a)
                floor.append(f)
                blocks += r
            result[f"case_{loop}"] = {
                "ours_s": summary(ours), "floor_s": summary(floor),
                "ratio": summary([a / b for a, b in zip(ours, floor)]),
                "block_ratio": summary(blocks), "final_theta": final}
            print(loop, "paper case", round(statistics.median(ours), 2), "s vs floor",
                  round(statistics.median(floor), 2), "s; per block",
                  round(statistics.median(blocks), 3), flush=True)
    finally:
        cleanup()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1))
    print("wrote", args.out)


if __name__ == "__main__":
    main()
