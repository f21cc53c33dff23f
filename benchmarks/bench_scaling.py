"""Scaling from 10³ to 10⁷ samples, start-up times, BLAS threads and the interactive path.

Run: ``python benchmarks/bench_scaling.py [--max-exp 7] [--quick] [--baseline REV_OR_FOLDER]``
from the repository root. Prints Markdown tables; every ratio compares two things measured in
this same run.

The baseline is the code as it was before the scaling work (commit ``BASELINE``; ``--baseline``
takes another commit, or a folder holding a ``ballbar_lab`` package, e.g. another checkout),
extracted with ``git archive`` into a temporary folder and run by the same interpreter: each
(code, size) pair runs in a fresh child process, which times every function (CPU and wall time,
best of 3; a single run per child for the run format, the simulator and identification from
10**6 samples on; from 10**6 on the best of two such children) and then measures its peak
memory with ``tracemalloc`` (numpy reports its buffers to it).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from common import machine

ROOT = Path(__file__).resolve().parents[1]
#: The commit before the scaling work: "The command line becomes a package".
BASELINE = "01b066c"

CHILD = textwrap.dedent(r'''
import json, sys, time, tracemalloc, tempfile, os
import numpy as np

n = int(sys.argv[1])
funcs = {f.split(":")[0]: int(f.split(":")[1]) for f in sys.argv[2].split(",")}   # name:repeats
R = 200.0

def gauge_run(rng, n_circle, lead_mm=35.0):
    """Lengths of a tangent approach, a circle and an exit at n_circle samples per turn (0.2 um
    noise, 0.5 um step; the base ball at the centre, so only the lines need geometry)."""
    delta = 2 * np.pi * R / n_circle
    u0 = rng.uniform(0, delta)
    u_out = lead_mm + 2 * np.pi * R
    m = int((u_out + lead_mm) / delta)
    first = int(np.ceil((lead_mm - u0) / delta)); last = int(np.floor((u_out - u0) / delta))
    L = np.full(m, R)
    L[:first] = np.hypot(R, u0 + delta * np.arange(first) - lead_mm)
    L[last + 1:] = np.hypot(R, u0 + delta * np.arange(last + 1, m) - u_out)
    L += rng.normal(0.0, 2e-4, m)
    return np.round(L / 5e-4) * 5e-4, first, last

def circle_data(n):
    rng = np.random.default_rng(1)
    th = np.sort(rng.uniform(0.0, 360.0, n))
    t = np.radians(th)
    r = R + 0.002 * np.cos(2 * (t - 0.5)) + 0.001 * np.cos(t) + rng.normal(0, 2e-4, n)
    return th, r

def setup(name):
    if name in ("analyse", "iso230_4", "minimum_zone"):
        th, r = circle_data(n)
        if name == "analyse":
            from ballbar_lab.analysis.contour import analyse_circle
            return lambda: analyse_circle(th, r, R)
        if name == "iso230_4":
            from ballbar_lab.analysis.iso230 import iso230_4
            return lambda: iso230_4(th, r, R)
        from ballbar_lab.analysis.fit import minimum_zone_circle
        p = np.c_[r * np.cos(np.radians(th)), r * np.sin(np.radians(th))]
        return lambda: minimum_zone_circle(p)
    if name == "sync":
        from ballbar_lab.analysis.sync import find_contour, slope_threshold_for
        L, first, last = gauge_run(np.random.default_rng(2), n)
        def run():
            try:
                c = find_contour(L, R, slope_threshold_for(R, n))
            except Exception:   # the baseline raises where it finds no contour
                return -1
            return max(abs(c.start - first), abs(c.end - last))
        return run
    if name == "save_load":
        from ballbar_lab.files.run import Run, load_run, save_run
        th, r = circle_data(n)
        run_ = Run.from_columns({"angle_deg": th, "radius_mm": r}, procedure="circle",
                                nominal_radius_mm=R)
        folder, calls = tempfile.mkdtemp(), [0]
        def run():   # a new name per call: save_run refuses to replace a pair
            calls[0] += 1
            name = os.path.join(folder, f"c{calls[0]}")
            save_run(run_, name)
            n_rows = len(load_run(name + ".csv"))
            for ext in (".csv", ".json"):
                os.remove(name + ext)
            return n_rows
        return run
    if name == "simulate":
        from ballbar_lab.virtual.simulate import VirtualRobot, default_base_ball_mm, simulate_circle
        robot = VirtualRobot()
        ball = default_base_ball_mm()
        # the gauge reads at most every 1 ms: slow the feed so that n samples fit in one turn
        feed = min(1000.0, 0.5 * 60.0 * 2 * np.pi * R / (n * 1e-3))
        return lambda: simulate_circle(robot, ball, rng=np.random.default_rng(3), n_samples=n,
                                       feedrate_mm_min=feed)
    if name == "identify":
        from ballbar_lab.identification.design import recommended_tests, stack_tests
        from ballbar_lab.identification.identify import identify_runs
        from ballbar_lab.model.errormodel import ErrorModel
        from ballbar_lab.model.link import link_for, set_link
        from ballbar_lab.model.robot import fanuc_like
        from ballbar_lab.virtual.simulate import VirtualRobot, simulate_motion
        arm = fanuc_like()
        datums = [f"datum_deg.{j}" for j in arm.joint_names]
        tests, q, balls, index = stack_tests(arm, recommended_tests(n_samples=n // 6).tests)
        robot = VirtualRobot(errors=ErrorModel(datum_deg={"U": 0.2, "W": -0.12, "beta": 0.5}))
        rng = np.random.default_rng(4); runs = []
        for k in range(len(tests)):
            qk = q[index == k]
            kit = link_for(np.linalg.norm(arm.tool_position_mm(qk) - balls[k], axis=1).mean())
            true_mean = np.linalg.norm(robot.ball_position_mm(qk) - balls[k], axis=1).mean()
            link = set_link(6.0 - (true_mean - kit.base_length_mm), kit.extensions_mm)
            runs.append(simulate_motion(robot, 0.02 * np.arange(len(qk)), qk, balls[k], link, rng,
                                        procedure="joint_sweep"))
        return lambda: identify_runs(arm, runs, None, balls, datums)
    if name == "threads":
        return None
    raise SystemExit(f"unknown function {name}")

out = {}
for name, repeats in funcs.items():
    try:
        fn = setup(name)
        if repeats > 1 or n < 10 ** 7:   # warm-up; a single run of 10**7 samples needs none
            fn()
    except Exception as exc:
        out[name] = {"error": f"{type(exc).__name__}: {exc}"[:200]}
        continue
    wall, cpu = [], []
    try:
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            value = fn()
            wall.append(time.perf_counter() - t0); cpu.append(time.process_time() - c0)
        tracemalloc.start()
        fn()
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    except Exception as exc:   # one failing function leaves the others' rows
        tracemalloc.stop()
        out[name] = {"error": f"{type(exc).__name__}: {exc}"[:200]}
        continue
    out[name] = {"wall_s": min(wall), "cpu_s": min(cpu), "peak_mib": peak / 2 ** 20,
                 "value": value if isinstance(value, (int, float)) else None}
    del fn
print(json.dumps(out))
''')

THREADS = textwrap.dedent(r'''
import json, time
import numpy as np
from threadpoolctl import threadpool_limits
from ballbar_lab.analysis.contour import analyse_circle
from ballbar_lab.analysis.polar import harmonics
rng = np.random.default_rng(0)
th = np.sort(rng.uniform(0, 360, 1000)); r = 200 + 0.002 * np.cos(np.radians(2 * th))
cases = {"harmonics": lambda: harmonics(th, r - 200.0), "analyse_circle": lambda: analyse_circle(th, r, 200.0)}
def once(fn):
    t0 = time.perf_counter(); fn(); return time.perf_counter() - t0
out = {}
for name, fn in cases.items():   # interleaved, so that both see the same machine
    fn(); default = one = 1e9
    for _ in range(60):
        default = min(default, once(fn))
        with threadpool_limits(1):
            one = min(one, once(fn))
    out[name] = [default, one]
print(json.dumps(out))
''')

INTERACTIVE = textwrap.dedent(r'''
import json, time
import numpy as np
from ballbar_lab.analysis.fit import fit_circle
from ballbar_lab.analysis.sync import assign_angles, find_contour
from ballbar_lab.identification.identify import run_lengths_mm
from ballbar_lab.model.errormodel import ErrorModel
from ballbar_lab.virtual.simulate import VirtualRobot, default_base_ball_mm, simulate_circle, taught_base_ball_mm
robot = VirtualRobot(errors=ErrorModel(datum_deg={"U": 0.25}))
ball = taught_base_ball_mm(robot)
def path(seed):
    run = simulate_circle(robot, ball, rng=np.random.default_rng(seed), n_samples=3600,
                          programmed_centre_mm=default_base_ball_mm())
    length = run_lengths_mm(run)
    c = find_contour(length, 200.0, 0.01)
    th = np.radians(assign_angles(c))
    r = length[c.start:c.end + 1]
    return fit_circle(np.c_[r * np.cos(th), r * np.sin(th)])
def analysis(length):
    c = find_contour(length, 200.0, 0.01)
    th = np.radians(assign_angles(c))
    r = length[c.start:c.end + 1]
    return fit_circle(np.c_[r * np.cos(th), r * np.sin(th)])
lengths = run_lengths_mm(simulate_circle(robot, ball, rng=np.random.default_rng(0), n_samples=3600,
                                         programmed_centre_mm=default_base_ball_mm()))
parts = {"simulate": lambda seed: simulate_circle(robot, ball, rng=np.random.default_rng(seed),
                                                  n_samples=3600,
                                                  programmed_centre_mm=default_base_ball_mm()),
         "analysis": lambda seed: analysis(lengths), "all": path}
times = {}
for part, fn in parts.items():
    best = 1e9
    for seed in range(20):
        t0 = time.perf_counter()
        fit = fn(seed)
        best = min(best, time.perf_counter() - t0)
    times[part] = best
times["radius_mm"] = path(0).radius_mm
print(json.dumps(times))
''')


def baseline_tree(folder: Path, rev: str = BASELINE) -> Path:
    if (Path(rev) / "ballbar_lab").is_dir():   # another checkout: its package as it is
        return Path(rev).resolve()
    tar = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "ballbar_lab"],
                         capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=tar, check=True)
    return folder


def child(tree: Path, code: str, *args, env_extra=None) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), **(env_extra or {}))
    out = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True,
                         text=True, env=env, cwd=tempfile.gettempdir())
    if out.returncode:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr else "failed"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def startup(tree: Path, argv: list, repeats: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(tree))
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *argv], env=env, capture_output=True, check=True,
                       cwd=tempfile.gettempdir())
        best = min(best, time.perf_counter() - t0)
    return best


FUNCS = ["analyse", "iso230_4", "minimum_zone", "sync", "save_load", "simulate", "identify"]
#: Largest size per function and code: the baseline's identification at 10⁷ samples would take
#: about 5 minutes and 10 GiB on a 2-core machine.
MAX_EXP = {"new": {}, "baseline": {"identify": 6}}
#: Timed once per child (after a warm-up below 10**7) from 10**6 samples on: seconds to minutes
#: per call.
SLOW = {"save_load", "simulate", "identify"}
#: From 10**6 samples on every function gets a second pair of children (new, baseline, new,
#: baseline) and keeps the best CPU time of both: the same call on this shared 2-core VM varies
#: by up to 1.6x between runs (slopes by ±0.2).
ROUNDS = 2


def scaling(trees, max_exp, only=None):
    exps = range(3, max_exp + 1)
    funcs_all = [f for f in FUNCS if only is None or f in only]
    results = {}
    load_start = os.getloadavg()[0]
    for e in exps:   # both codes at one size, back to back: they see the same machine load
        for round_ in range(ROUNDS if e >= 6 else 1):
            for label, tree in trees.items():
                funcs = [f for f in funcs_all if e <= MAX_EXP[label].get(f, 7)]
                if not funcs:
                    continue
                spec = ",".join(f"{f}:{1 if e >= 6 and f in SLOW else 3}" for f in funcs)
                res = child(tree, CHILD, 10 ** e, spec)
                for f in funcs:
                    r, old = res.get(f, {"error": res.get("error", "?")}), results.get((label, f, e))
                    if old is None or "cpu_s" not in old or r.get("cpu_s", float("inf")) < old["cpu_s"]:
                        results[(label, f, e)] = r
                print(f"  measured {label} 10^{e} (load average {os.getloadavg()[0]:.1f})",
                      file=sys.stderr, flush=True)
    import math
    print("\n### Scaling: time, CPU time, peak memory and local log-log slope\n")
    print(f"Load average (1 min) {load_start:.1f} at the start, {os.getloadavg()[0]:.1f} at the end.\n")
    print("Slope: log10 of the CPU-time ratio to the previous size (1.0 = linear). `sync` also "
          "gives the largest error of the contour's ends in samples.\n")
    print("| function | N | time s | CPU s | peak MiB | slope | baseline time s | baseline CPU s "
          "| baseline peak MiB | baseline slope | CPU ratio baseline / new |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for f in funcs_all:
        for e in exps:
            if e > max(MAX_EXP[label].get(f, 7) for label in MAX_EXP):
                continue
            cells = []
            for label in ("new", "baseline"):
                r = results.get((label, f, e), {})
                prev = results.get((label, f, e - 1), {})
                if "cpu_s" not in r:
                    cells += [r.get("error", "not run")[:60], "—", "—", "—"]
                    continue
                slope = (f"{math.log10(r['cpu_s'] / prev['cpu_s']):.2f}" if "cpu_s" in prev
                         and prev["cpu_s"] > 0 else "")
                extra = f" (ends ±{r['value']})" if f == "sync" and r.get("value") is not None else ""
                cells += [f"{r['wall_s']:.4g}{extra}", f"{r['cpu_s']:.4g}", f"{r['peak_mib']:.1f}", slope]
            new, base = results.get(("new", f, e), {}), results.get(("baseline", f, e), {})
            ratio = (f"{base['cpu_s'] / new['cpu_s']:.2f}" if "cpu_s" in new and "cpu_s" in base
                     else "")
            print(f"| {f} | 10^{e} | " + " | ".join(cells) + f" | {ratio} |")


def start_up(trees, repeats):
    import numpy as np
    from ballbar_lab.files.run import save_run
    from ballbar_lab.virtual.simulate import VirtualRobot, default_base_ball_mm, simulate_circle
    folder = Path(tempfile.mkdtemp())
    save_run(simulate_circle(VirtualRobot(), default_base_ball_mm(), rng=np.random.default_rng(0),
                             n_samples=3600), folder / "c3600")
    cases = [("python -c 'import numpy'", ["-c", "import numpy"]),
             ("ballbar-lab --help", ["-m", "ballbar_lab.cli", "--help"]),
             ("ballbar-lab analyse (3 600 samples)", ["-m", "ballbar_lab.cli", "analyse",
                                                      str(folder / "c3600.csv")]),
             ("import ballbar_lab.widgets", ["-c", "import ballbar_lab.widgets"])]
    rows = {label: [startup(tree, argv, repeats) for tree in trees.values()] for label, argv in cases}
    numpy_new, numpy_base = rows["python -c 'import numpy'"]
    print(f"\n### Start-up (best of {repeats}, wall time of a fresh interpreter)\n")
    print("| command | new s | new / numpy | baseline s | baseline / numpy |")
    print("|---|---:|---:|---:|---:|")
    for label, (new, base) in rows.items():
        print(f"| {label} | {new:.3f} | {new / numpy_new:.2f} | {base:.3f} | {base / numpy_base:.2f} |")


def threads(trees):
    print("\n### One BLAS thread against the default (1 000 points, best of 60, interleaved)\n")
    print("| function | code | default threads ms | one thread ms | default / one |")
    print("|---|---|---:|---:|---:|")
    for label, tree in trees.items():
        res = child(tree, THREADS)
        for name, (default, one) in res.items():
            print(f"| {name} | {label} | {default * 1e3:.3f} | {one * 1e3:.3f} | {default / one:.2f} |")


def interactive(trees):
    res = {label: child(tree, INTERACTIVE) for label, tree in trees.items()}
    print("\n### Interactive path: simulate + sync + fit one 3 600-sample 6-DOF circle (best of 20)\n")
    print("| code | simulate_circle ms | sync + fit ms | whole path ms | LSC radius mm |")
    print("|---|---:|---:|---:|---:|")
    for label, r in res.items():
        print(f"| {label} | {r['simulate'] * 1e3:.2f} | {r['analysis'] * 1e3:.2f} | "
              f"{r['all'] * 1e3:.2f} | {r['radius_mm']:.6f} |")
    b, n = res["baseline"], res["new"]
    print(f"\nBaseline / new: simulate {b['simulate'] / n['simulate']:.2f}, sync + fit "
          f"{b['analysis'] / n['analysis']:.2f}, whole path {b['all'] / n['all']:.2f}.")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-exp", type=int, default=7, help="largest size 10**k (default 7)")
    ap.add_argument("--quick", action="store_true", help="sizes up to 10**5, fewer repeats")
    ap.add_argument("--only", help="comma-separated functions of the scaling table (no other "
                    f"tables), of: {','.join(FUNCS)}; or 'threads' for that table alone")
    ap.add_argument("--baseline", default=BASELINE, help="commit, or a folder holding a "
                    f"ballbar_lab package, to compare with (default {BASELINE})")
    args = ap.parse_args()
    max_exp = 5 if args.quick else args.max_exp
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"new": ROOT, "baseline": baseline_tree(Path(tmp), args.baseline)}
        what = "folder" if (Path(args.baseline) / "ballbar_lab").is_dir() else "commit"
        print(f"Machine: {machine()}. Baseline: {what} {args.baseline}.")
        if args.only == "threads":
            return threads(trees)
        if args.only:
            return scaling(trees, max_exp, args.only.split(","))
        threads(trees)
        interactive(trees)
        start_up(trees, 3 if args.quick else 5)
        scaling(trees, max_exp)


if __name__ == "__main__":
    main()
