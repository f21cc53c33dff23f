"""Run files at 10^5..10^7 samples: save, load, load + circle analysis; time and peak memory.

Each measurement runs in a fresh Python process so that its peak RSS (``ru_maxrss``) belongs to
that one operation; the table gives the peak above the process's RSS after its imports, and its
ratio to the CSV's size. The baseline is the run format as it was before the split into
files/run.py + format.py + checks.py (commit 01b066c, read with ``git show``): per-value Python
rounding and formatting, the whole CSV text in memory, two normalisations per Run. ``pandas
8c9f17a`` is the package at the last commit whose Run held a pandas DataFrame and whose loader
used the pandas C parser (unpacked with ``git archive``).

    PYTHONPATH=. python benchmarks/bench_files.py            # 1e5 and 1e6, new and baselines
    PYTHONPATH=. python benchmarks/bench_files.py --big      # adds 1e7 (new code path only)
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE_COMMIT = "01b066c"
ANALYSIS_BASELINE_COMMIT = "c2e4a33"  # analysis before it streamed over row chunks
READER_BASELINE_COMMIT = "8c9f17a"  # the last run format on pandas (DataFrame Run, pandas reader)
MEMORY_CAP_GIB = 8  # address-space limit of the 1e7 children


def _baseline_module():
    """The run format at BASELINE_COMMIT, imported as ballbar_lab.files._baseline_run."""
    source = subprocess.run(["git", "-C", str(ROOT), "show",
                             f"{BASELINE_COMMIT}:ballbar_lab/files/run.py"],
                            check=True, capture_output=True, text=True).stdout
    spec = importlib.util.spec_from_loader("ballbar_lab.files._baseline_run", loader=None)
    module = importlib.util.module_from_spec(spec)
    module.__package__ = "ballbar_lab.files"
    sys.modules[spec.name] = module
    exec(compile(source, "baseline_run.py", "exec"), module.__dict__)
    return module


def _columns(n: int):
    import numpy as np
    rng = np.random.default_rng(17)
    angle = np.linspace(0.0, 360.0, n, endpoint=False)
    radius = 200.0 + 0.002 * np.cos(np.radians(2 * angle - 30.0)) + rng.normal(0, 2e-4, n)
    return {"angle_deg": angle, "radius_mm": radius}


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def child(impl: str, op: str, n: int, path: str) -> dict:
    """One operation in this process; returns seconds and peak RSS above the import level."""
    import numpy as np  # noqa: F401
    import pandas  # noqa: F401
    from ballbar_lab.analysis.contour import analyse_circle
    fmt = _baseline_module() if impl == "baseline" else __import__(
        "ballbar_lab.files.run", fromlist=["Run"])
    if n >= 10 ** 7:  # protect a shared machine: a run-away analysis fails instead of swapping
        cap = MEMORY_CAP_GIB * 2 ** 30
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    meta = dict(procedure="circle", nominal_radius_mm=200.0, simulated=True)
    columns = _columns(n) if op == "save" else None
    base = _rss_mib()
    t0 = time.perf_counter()
    if op == "save":
        run = fmt.Run.from_columns(columns, **meta)
        kwargs = {"force": True} if impl == "new" else {}
        fmt.save_run(run, path, **kwargs)
    else:
        run = fmt.load_run(path)
        if op == "analyse":
            analyse_circle(run.angle_deg, run.radius_mm, 200.0)
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "peak_mib": _rss_mib() - base, "import_mib": base}


def _export_package(folder: str, commit: str) -> str:
    """The package at ``commit``, unpacked into ``folder``; returns its root."""
    root = os.path.join(folder, f"package_{commit}")
    os.makedirs(root)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "ballbar_lab"],
                             check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", root], input=archive, check=True)
    return root


def measure(impl: str, op: str, n: int, path: str, root=ROOT) -> dict:
    out = subprocess.run([sys.executable, __file__, "--child", impl, op, str(n), path],
                         capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(root)))
    if out.returncode != 0:
        last = out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "failed"
        return {"error": f"{last} (address space capped at {MEMORY_CAP_GIB} GiB)"
                if n >= 10 ** 7 else last}
    return json.loads(out.stdout)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", action="store_true", help="add 1e7 samples (new code path)")
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        impl, op, n, path = args.child
        print(json.dumps(child(impl, op, int(n), path)))
        return 0
    sizes = [10 ** 5, 10 ** 6] + ([10 ** 7] if args.big else [])
    print("| samples | code | CSV MiB | save s | save peak MiB | load s | load peak MiB "
          "(x CSV) | load+analyse s | load+analyse peak MiB (x CSV) |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        old_analysis = _export_package(folder, ANALYSIS_BASELINE_COMMIT)
        pandas_format = _export_package(folder, READER_BASELINE_COMMIT)
        for n in sizes:
            for impl in ("baseline", f"pandas {READER_BASELINE_COMMIT}", "new"):
                if impl != "new" and n > 10 ** 6:
                    continue
                code, root = ("new", pandas_format) if impl.startswith("pandas") else (impl, ROOT)
                path = os.path.join(folder, f"{impl.replace(' ', '_')}_{n}")
                save = measure(code, "save", n, path, root)
                if "error" in save:
                    print(f"| {n:.0e} | {impl} | save failed: {save['error']} |")
                    continue
                size = os.path.getsize(path + ".csv") / 2 ** 20
                load = measure(code, "load", n, path, root)
                full = measure(code, "analyse", n, path, root)
                cells = [f"{n:.0e}", impl, f"{size:.1f}", f"{save['seconds']:.2f}",
                         f"{save['peak_mib']:.0f}"]
                for m in (load, full):
                    if "error" in m:
                        cells += ["failed", m["error"][:60]]
                    else:
                        cells += [f"{m['seconds']:.2f}",
                                  f"{m['peak_mib']:.0f} ({m['peak_mib'] / size:.1f}x)"]
                print("| " + " | ".join(cells) + " |", flush=True)
                if impl == "new" and n <= 10 ** 6:  # same file, analysis as at its baseline commit
                    m = measure(impl, "analyse", n, path, root=old_analysis)
                    cell = (f"{m['seconds']:.2f} | {m['peak_mib']:.0f} ({m['peak_mib'] / size:.1f}x)"
                            if "error" not in m else f"failed | {m['error'][:60]}")
                    print(f"| {n:.0e} | analysis {ANALYSIS_BASELINE_COMMIT} | {size:.1f} | | | | | "
                          f"{cell} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
