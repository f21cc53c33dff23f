"""``ballbar-lab design``: the recommended ball-bar tests for a robot and what they would find.

Before anything is measured: the tests :func:`~ballbar_lab.identification.design.recommended_tests`
derives from the robot's geometry and roles (kind, joints moved, circle radius or joint range,
samples, base ball, mean length and length span), then the predicted standard error of every datum
for gauge noise alone, and the parameters the plan leaves unidentifiable. ``--free`` adds
parameters (a link-length error, a base-ball coordinate, ...) to the prediction of the same tests.
Text is an aligned table; ``--json`` prints the same numbers for machines (standard errors to six
significant digits, millimetres to 1e-6 mm).
"""

from __future__ import annotations

import json
import math

from . import _args


def _significant(value: float, digits: int = 6):
    """``value`` to ``digits`` significant digits; None for a value JSON has no number for."""
    return float(f"{value:.{digits}g}") if math.isfinite(value) else None


def _moved(test) -> list:
    """The joints a test moves."""
    return list(test.joints) if test.kind == "circle" else [test.joint]


def _extent(test) -> dict:
    """A circle's radius and arc, or a sweep's range."""
    if test.kind == "circle":
        return {"radius_mm": float(test.radius_mm), "sweep_deg": float(test.sweep_deg)}
    return {"range_deg": [float(v) for v in test.range_deg]}


def design_summary(robot, *, n_samples: int = 360, noise_um: float = 0.2, free=()) -> dict:
    """The recommended tests of ``robot`` and their prediction, as plain numbers (the JSON output).

    ``free`` adds parameter names to the datums the plan was designed for; the prediction is then
    :func:`~ballbar_lab.identification.design.predict_std` of the same tests with them free.

    >>> from ballbar_lab.model import catalogue
    >>> s = design_summary(catalogue.robot("irb140"), n_samples=72)
    >>> [t["kind"] for t in s["tests"]][:3], s["unidentifiable"]
    (['circle', 'circle', 'joint_sweep'], [])
    """
    from ..identification.design import predict_std, recommended_tests

    plan = recommended_tests(robot, n_samples=n_samples, noise_um=noise_um)
    free = tuple(plan.free) + tuple(f for f in free if f not in plan.free)
    prediction = plan.prediction if free == plan.free else predict_std(robot, plan.tests, noise_um, list(free))
    rows = prediction.tests
    tests = []
    for k, test in enumerate(plan.tests):
        tests.append({"label": str(rows.label[k]), "kind": test.kind, "joints": _moved(test), **_extent(test),
                      "n_samples": int(rows.n[k]),
                      "base_ball_mm": [round(float(v), 6) for v in test.base_ball_mm],
                      "length_mm": round(float(rows.length_mm[k]), 6),
                      "span_mm": round(float(rows.span_mm[k]), 6)})
    return {"robot": robot.name, "noise_um": noise_um, "sigma_um": _significant(prediction.noise_um),
            "n_samples": int(prediction.n_samples), "condition_number": _significant(prediction.condition_number),
            "free": list(free), "tests": tests,
            "std": {name: _significant(s) for name, s in prediction.std.items()},
            "unidentifiable": list(prediction.unidentifiable), "message": prediction.message}


def _range_text(test: dict) -> str:
    if "radius_mm" in test:
        arc = "" if test["sweep_deg"] == 360.0 else f", {test['sweep_deg']:g} deg arc"
        return f"R {test['radius_mm']:g} mm{arc}"
    lo, hi = test["range_deg"]
    return f"{lo:+g} .. {hi:+g} deg"


def _aligned(rows: list, right: set) -> list:
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    return ["  ".join(cell.rjust(w) if c in right else cell.ljust(w)
                      for c, (cell, w) in enumerate(zip(row, widths))).rstrip() for row in rows]


def text_summary(summary: dict) -> str:
    """The summary as aligned text: the tests, then one predicted standard error per parameter."""
    cond = summary["condition_number"]
    head = (f"recommended tests for {summary['robot']}: {len(summary['tests'])} tests, "
            f"{summary['n_samples']} samples\ngauge noise {summary['noise_um']:g} um rms "
            f"({summary['sigma_um']:.3f} um with the resolution), condition number "
            + (f"{cond:.3g}" if cond is not None else "inf"))
    rows = [["#", "test", "kind", "moves", "radius / range", "samples", "base ball (mm)", "length_mm", "span_mm"]]
    for k, t in enumerate(summary["tests"]):
        ball = "(" + ", ".join(f"{v:.1f}" for v in t["base_ball_mm"]) + ")"
        rows.append([str(k), t["label"], t["kind"], ", ".join(t["joints"]), _range_text(t), str(t["n_samples"]),
                     ball, f"{t['length_mm']:.1f}", f"{t['span_mm']:.3f}"])
    params = [["parameter", "predicted std", "unit"]]
    for name, s in summary["std"].items():
        params.append([name, f"{s:.3g}", "deg" if "_deg" in name.split("@")[0] else "mm"])
    params += [[name, "not identifiable", ""] for name in summary["unidentifiable"]]
    left = ", ".join(summary["unidentifiable"]) or "none"
    return "\n".join([head, *_aligned(rows, {0, 5, 7, 8}), "",
                      "predicted standard error (gauge noise only; gear, backlash and set-up errors add bias)",
                      *_aligned(params, {1}), f"unidentifiable: {left}"])


def _cmd_design(args) -> int:
    from ..model import catalogue

    robot = catalogue.robot(args.robot)
    summary = design_summary(robot, n_samples=args.samples, noise_um=args.noise_um, free=args.free)
    print(json.dumps(summary, indent=2) if args.json else text_summary(summary))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "design", help="the recommended tests for a robot and the predicted standard error of each datum",
        description="Derive the ball-bar tests for a robot from its geometry and roles (two shoulder-elbow "
                    "circles, a base sweep, wrist-roll turns at the trammel's bend angles, a flange turn), "
                    "and predict the standard error of every datum they identify for gauge noise alone, "
                    "before anything is measured. Nothing is written.",
        formatter_class=_args.HelpFormatter)
    p.add_argument("--robot", default="fanuc_like", metavar="ROBOT",
                   help="catalogue name (fanuc_like, irb140, kr_class, ur5) or a robot file (.toml, .json)")
    p.add_argument("--samples", type=_args.sample_count, default=360, help="samples per test (at least 8)")
    p.add_argument("--noise-um", type=_args.finite_float, default=0.2,
                   help="gauge noise, rms (um); the 0.5 um resolution is added as its quantisation")
    p.add_argument("--free", action="append", default=[], metavar="NAME",
                   help="a parameter to free besides the six datums, e.g. link_length_mm, base_ball_mm.z, "
                        "d_mm.<joint> (repeat for more)")
    p.add_argument("--json", action="store_true", help="print the tests and the prediction as JSON")
    p.set_defaults(func=_cmd_design)
