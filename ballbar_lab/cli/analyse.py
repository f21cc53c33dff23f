"""``ballbar-lab analyse``: the circle analysis of a run — raw, synchronised or imported.

Imported records are synchronised by :mod:`ballbar_lab.analysis.records` (measured angles or time
stamps); raw acquired runs by the sidecar's link setting. The default output is an aligned text
table; ``--json`` prints the same numbers for machines; ``--iso`` the ISO 230-4 report.
"""

from __future__ import annotations

import json

import numpy as np

from ..errors import BallbarError, InputError
from . import _args


def _circle_run_for_analysis(run, slope_threshold_mm: float | None):
    """A synchronised circle Run: as it is, or found in the raw readings with the sidecar's link.

    With a sampling plan in the sidecar the contour is checked against the planned sample count
    and 1 deg is trimmed at each end, as the procedures do.
    """
    from ..model.link import LinkSetting
    from ..analysis.sync import PLANNED_SLOPE_FRACTION, slope_threshold_for, synchronise

    if run.angle_deg is not None and run.radius_mm is not None:
        return run
    if "link" not in run.meta:
        raise BallbarError("a raw circle run needs the link setting (sidecar key 'link') to turn "
                           "readings into lengths; a file from another instrument: ballbar-lab import")
    link = LinkSetting.from_dict(run.meta["link"])
    path = run.meta.get("path", {})
    sweep = abs(path.get("sweep_deg", 360.0))
    per_turn = run.meta.get("plan", {}).get("n_samples")
    planned = {} if per_turn is None else {"expected_samples": per_turn * sweep / 360.0, "trim_deg": 1.0}
    if slope_threshold_mm is None:
        slope_threshold_mm = (slope_threshold_for(run.meta["nominal_radius_mm"], len(run)) if per_turn is None
                              else slope_threshold_for(run.meta["nominal_radius_mm"], per_turn,
                                                       PLANNED_SLOPE_FRACTION))
    return synchronise(run, slope_threshold_mm, length_offset_mm=link.length_offset_mm,
                       start_deg=path.get("start_deg", 0.0), sweep_deg=sweep,
                       direction=path.get("direction", "ccw"), **planned)


def analyse_run(run, slope_threshold_mm: float | None = None):
    """Circle analysis of a Run (raw, synchronised or imported) -> (synchronised run, analysis)."""
    circle, analysis, _ = analyse_with_notes(run, slope_threshold_mm)
    return circle, analysis


def analyse_with_notes(run, slope_threshold_mm: float | None = None, *, nominal_mm: float | None = None,
                       contour_s=None):
    """Circle analysis of a Run -> (synchronised run, analysis, notes).

    The nominal radius is ``nominal_mm``, else the sidecar's; an imported record whose sidecar
    radius was fitted (``nominal_source: fitted``) is read against its own LSC radius, and the
    notes say so.
    """
    from ..analysis.contour import analyse_circle
    from ..analysis.records import synchronise_record

    if run.procedure != "circle":
        raise BallbarError(f"analyse expects a circle run, this one is {run.procedure!r}")
    notes = []
    # a record from elsewhere: imported, or time + absolute length with no link setting to read it by
    foreign = "imported" in run.meta or (run.angle_deg is None and "link" not in run.meta
                                         and run.time_s is not None and run.length_mm is not None)
    if foreign:
        circle, contour = synchronise_record(run, **({} if contour_s is None else {"contour_s": contour_s}))
        notes.append(f"synchronised by {contour.method}: {contour.message}")
    else:
        circle = _circle_run_for_analysis(run, slope_threshold_mm)
    nominal = run.meta["nominal_radius_mm"] if nominal_mm is None else nominal_mm
    analysis = analyse_circle(circle.angle_deg, circle.radius_mm, nominal)
    if nominal_mm is None and run.meta.get("nominal_source") == "fitted":
        analysis = analyse_circle(circle.angle_deg, circle.radius_mm, analysis.lsc_radius_mm)
        notes.append("no nominal radius known: deviations are read against the fitted LSC radius "
                     "(pass --nominal R)")
    return circle, analysis, notes


def _round(v, digits=6):
    return None if v is None else round(float(v), digits) + 0.0  # + 0.0: no "-0.0"



def analysis_summary(analysis, run, notes=()) -> dict:
    """The rounded JSON summary of a circle analysis."""
    from ..analysis.fit import minimum_zone_circle

    th = np.radians(analysis.angle_deg)
    zone = minimum_zone_circle(np.c_[analysis.radius_mm * np.cos(th), analysis.radius_mm * np.sin(th)])
    summary = {
        "simulated": run.simulated,
        "nominal_radius_mm": _round(analysis.nominal_radius_mm),
        "nominal_source": "fitted" if any(n.startswith("no nominal radius") for n in notes) else "given",
        "lsc_radius_mm": _round(analysis.lsc_radius_mm),
        "lsc_centre_mm": [_round(v) for v in analysis.lsc_centre_mm],
        "band_mm": _round(analysis.band_mm),
        "minimum_zone_mm": _round(zone.band_mm),
        "minimum_zone_centre_mm": [_round(v) for v in zone.centre_mm],
        "arc_deg": _round(analysis.arc_span_deg, 3),
        "shape_order": analysis.shape_order,
        "second_harmonic_mm": _round(analysis.second_harmonic_mm),
        "long_axis_deg": _round(analysis.long_axis_deg, 2),
        "n_samples": int(len(analysis.deviation_mm)),
        "notes": list(notes) + [analysis.message],
    }
    if "out_of_plane_mm" in run.columns:
        h = run.column("out_of_plane_mm")
        summary["out_of_plane_rms_mm"] = _round(np.sqrt(np.mean(h ** 2)))
    if "method" in run.meta.get("sync", {}):
        summary["sync_method"] = run.meta["sync"]["method"]
    return summary


_LABELS = (("lsc_radius_mm", "LSC radius", "mm"), ("nominal_radius_mm", "nominal radius", "mm"),
           ("lsc_centre_mm", "LSC centre", "mm"), ("band_mm", "band (radial range about LSC centre)", "mm"),
           ("minimum_zone_mm", "circular deviation, minimum zone", "mm"), ("arc_deg", "arc", "deg"),
           ("second_harmonic_mm", "ellipse (2nd harmonic)", "mm"), ("long_axis_deg", "long axis", "deg"),
           ("out_of_plane_rms_mm", "out of plane, rms", "mm"), ("n_samples", "samples", ""))


def summary_table(summary: dict) -> str:
    """The summary as an aligned text table (at most 100 columns)."""
    rows = []
    for key, label, unit in _LABELS:
        if key not in summary:
            continue
        v = summary[key]
        if v is None:
            text = "not determined (arc too short)"
        elif isinstance(v, list):
            text = "(" + ", ".join(f"{x:.4f}" for x in v) + ")"
        elif isinstance(v, int):
            text = str(v)
        else:
            text = f"{v:.4f}" if unit != "deg" else f"{v:.2f}"
        rows.append((label, text, unit if v is not None else ""))
    w1, w2 = max(len(r[0]) for r in rows), max(len(r[1]) for r in rows)
    lines = [f"{a:<{w1}}  {b:>{w2}}  {c}".rstrip() for a, b, c in rows]
    for note in summary["notes"]:
        words, line = note.split(), "note:"
        for word in words:
            if len(line) + 1 + len(word) > 100:
                lines.append(line)
                line = "     "
            line += " " + word
        lines.append(line)
    return "\n".join(lines)


def _iso_report(circle, analysis, pair_path, slope_threshold_mm, nominal_mm) -> str:
    from ..analysis.iso230 import circular_hysteresis, iso230_4_run
    from ..files.run import load_run

    nominal = analysis.nominal_radius_mm
    text = iso230_4_run(circle.with_meta(nominal_radius_mm=nominal)).report()
    if pair_path is None:
        return text + "\n  circular hysteresis H: not computed (pass --pair OTHER.csv, the opposite direction)"
    other, _, _ = analyse_with_notes(load_run(pair_path), slope_threshold_mm, nominal_mm=nominal)
    first = (circle.angle_deg, circle.radius_mm)
    second = (other.angle_deg, other.radius_mm)
    ccw_first = circle.angle_deg[-1] > circle.angle_deg[0]
    if ccw_first == (other.angle_deg[-1] > other.angle_deg[0]):
        raise InputError(f"--pair {pair_path}: both runs go the same way; H needs a CW and a CCW run")
    cw, ccw = (second, first) if ccw_first else (first, second)
    h = circular_hysteresis(*cw, *ccw, nominal)
    return (text + f"\n  circular hysteresis H: {h.circular_hysteresis_mm * 1000:.2f} um at "
            f"{h.angle_of_max_deg:.1f} deg\n  bidirectional circular deviation G(b): "
            f"{h.bidirectional_deviation_lsc_mm * 1000:.2f} um (LSC), "
            f"{h.bidirectional_deviation_mz_mm * 1000:.2f} um (minimum zone)")


def _contour_window(text):
    if text is None:
        return None
    try:
        a, b = (float(v) for v in text.replace(",", ":").split(":"))
    except ValueError:
        raise InputError(f"--contour-s takes START:END in seconds, e.g. 5:35; got {text!r}") from None
    if not a < b:
        raise InputError(f"--contour-s START must be before END, got {text!r}")
    return a, b


def _cmd_analyse(args) -> int:
    from ..files.run import load_run

    run = load_run(args.run)
    circle, analysis, notes = analyse_with_notes(run, args.slope_threshold_mm, nominal_mm=args.nominal,
                                                 contour_s=_contour_window(args.contour_s))
    summary = analysis_summary(analysis, circle, notes)
    if args.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    elif args.iso:
        print(_iso_report(circle, analysis, args.pair, args.slope_threshold_mm, args.nominal))
    else:
        print(summary_table(summary))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("analyse", help="analyse a circle run (raw, synchronised or imported)",
                              description="LSC radius and centre, band and shape of a circle run; a raw "
                                          "run is synchronised from its readings first.",
                              formatter_class=_args.HelpFormatter)
    p.add_argument("run", metavar="RUN", help="NAME.csv (with NAME.json beside it)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--iso", action="store_true", help="print the ISO 230-4 report (G, F; H with --pair)")
    p.add_argument("--pair", default=None, help="with --iso: the run in the opposite direction, for H")
    p.add_argument("--nominal", type=float, default=None,
                   help="nominal radius, mm (default: the sidecar's; the fitted radius if none is known)")
    p.add_argument("--contour-s", default=None, help="imported length records: the contour window START:END, s")
    p.add_argument("--slope-threshold-mm", type=float, default=None,
                   help="synchronisation slope threshold, mm per sample (None: from the plan)")
    p.set_defaults(func=_cmd_analyse)
