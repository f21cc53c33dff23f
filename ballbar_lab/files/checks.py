"""Validation of a Run: the table, every documented sidecar key's type, and the sidecar against
the data file it describes.

A sidecar key of the wrong type is an error naming the key and what it should be (``"plan":
"fast"`` -> ``'plan' must be an object``; ``"extensions_mm": "55"`` -> ``'link.extensions_mm'
must be a list of positive numbers``), never a silent conversion. Keys not listed in
:data:`SIDECAR_TYPES` are free-form plain JSON.

Example
-------
>>> check_sidecar({"procedure": "raw", "plan": "fast"})
Traceback (most recent call last):
...
ballbar_lab.errors.RunFileError: sidecar key 'plan' must be an object, got 'fast'
"""

from __future__ import annotations

import math
import sys
import weakref

import numpy as np

from .._checks import all_finite
from ..errors import RunFileError
from .format import round12

__all__ = ["PROCEDURES", "STATUSES", "SIDECAR_TYPES", "check_sidecar", "validate_columns",
           "check_against_data", "float_columns", "normalised", "normalise_in_place"]

PROCEDURES = ("circle", "gamma_turn", "beta_trammel", "offset_trammel", "gamma_trammel",
              "joint_sweep", "link_setting", "plane_circle", "raw")
STATUSES = ("complete", "recording", "fault", "interrupted")
MEASUREMENT_COLUMNS = ("reading_mm", "length_mm", "radius_mm")
STANDARD_COLUMNS = ("time_s", "reading_mm", "length_mm", "angle_deg", "radius_mm")

# Documented sidecar keys and their types; a dict describes an object's sub-keys.
SIDECAR_TYPES = {
    "procedure": "str", "simulated": "bool", "acquired": "bool",
    "nominal_radius_mm": "positive", "chord_error_mm": "number", "duration_s": "number",
    "plan": {"interval_s": "positive", "n_samples": "count", "contour_time_s": "number",
             "link_length_mm": "number", "feedrate_mm_min": "number"},
    "link": {"fixture_reading_mm": "number", "fixture_length_mm": "positive",
             "extensions_mm": "list[positive]", "extension_names": "list[str]",
             "transducer": "str"},
    "path": {"centre_mm": "list[number]", "start_deg": "number", "sweep_deg": "number",
             "direction": "str", "joints": "list[str]", "fixed_deg": "object"},
    "sync": {"start": "count", "end": "count", "start_deg": "number", "direction": "str"},
    "timing": "object|null", "truth": "object|null", "calibration": "object|null",
    "device": "object|null",
    "fault": "object|null",
    "data_file": {"rows": "count", "columns": "list[str]", "sha256": "str"},
}

_WHAT = {"str": "a string", "bool": "true or false", "number": "a finite number",
         "positive": "a positive finite number", "count": "a whole number >= 0",
         "object": "an object", "object|null": "an object or null",
         "list[number]": "a list of finite numbers", "list[positive]":
         "a list of positive numbers", "list[str]": "a list of strings"}


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _ok(kind: str, v) -> bool:
    if kind == "str":
        return isinstance(v, str)
    if kind == "bool":
        return isinstance(v, bool)
    if kind == "number":
        return _is_number(v)
    if kind == "positive":
        return _is_number(v) and v > 0
    if kind == "count":
        return isinstance(v, int) and not isinstance(v, bool) and v >= 0
    if kind == "object":
        return isinstance(v, dict)
    if kind == "object|null":
        return v is None or isinstance(v, dict)
    if kind.startswith("list["):
        inner = kind[5:-1]
        return isinstance(v, list) and all(_ok(inner, x) for x in v)
    raise AssertionError(kind)


def _short(v) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def check_sidecar(meta) -> None:
    """Raise :class:`RunFileError` unless every documented key of ``meta`` has its type."""
    if not isinstance(meta, dict):
        raise RunFileError(f"the sidecar must be a JSON object, got {type(meta).__name__}")
    for key, kind in SIDECAR_TYPES.items():
        if key not in meta:
            continue
        value = meta[key]
        if isinstance(kind, dict):
            if not isinstance(value, dict):
                raise RunFileError(f"sidecar key {key!r} must be an object, got {_short(value)}")
            for sub, sub_kind in kind.items():
                if sub in value and value[sub] is not None and not _ok(sub_kind, value[sub]):
                    raise RunFileError(f"sidecar key '{key}.{sub}' must be {_WHAT[sub_kind]}, "
                                       f"got {_short(value[sub])}")
        elif not _ok(kind, value):
            raise RunFileError(f"sidecar key {key!r} must be {_WHAT[kind]}, got {_short(value)}")
    procedure = meta.get("procedure")
    if procedure is None:
        raise RunFileError(f"sidecar has no 'procedure'; expected one of {PROCEDURES}")
    if procedure not in PROCEDURES:
        raise RunFileError(f"unknown procedure {procedure!r}; expected one of {PROCEDURES}")
    status = meta.get("status", "complete")
    if status not in STATUSES:
        raise RunFileError(f"unknown status {status!r}; expected one of {STATUSES}")
    fault = meta.get("fault")
    if fault is not None:
        if (not {"kind", "message", "samples_read"} <= set(fault)
                or not isinstance(fault["kind"], str) or not isinstance(fault["message"], str)
                or not _ok("count", fault["samples_read"])):
            raise RunFileError("'fault' must be null or an object with kind (string), message "
                               f"(string), samples_read (whole number); got {_short(fault)}")
    if procedure == "circle" and "nominal_radius_mm" not in meta:
        raise RunFileError("a circle run needs 'nominal_radius_mm' in its sidecar")
    link = meta.get("link")
    if isinstance(link, dict) and "fixture_reading_mm" not in link:
        raise RunFileError("sidecar key 'link' needs 'fixture_reading_mm'")


def validate_columns(columns: dict, meta: dict) -> None:
    """Check ``{name: 1-D float array}`` against the procedure's required columns, NaN/inf and
    the time order; raise :class:`RunFileError` if not."""
    procedure = meta["procedure"]
    cols = set(columns)
    if procedure == "circle":
        if not ({"angle_deg", "radius_mm"} <= cols or {"time_s", "reading_mm"} <= cols):
            raise RunFileError("a circle run needs columns angle_deg + radius_mm or time_s + "
                               f"reading_mm; got {sorted(cols)}")
    elif procedure == "raw":
        missing = {"time_s", "reading_mm"} - cols
        if missing:
            raise RunFileError(f"a raw run needs columns time_s + reading_mm; "
                               f"missing {sorted(missing)}")
    elif not cols & set(MEASUREMENT_COLUMNS):
        raise RunFileError(f"a {procedure} run needs one of the columns {MEASUREMENT_COLUMNS}; "
                           f"got {sorted(cols)}")
    for name, values in columns.items():
        if not all_finite(values):
            raise RunFileError(f"column {name!r} holds NaN or inf at row "
                               f"{int(np.argmin(np.isfinite(values)))}")
    t = columns.get("time_s")
    if t is not None and len(t) > 1:
        step = np.diff(t)
        strict = bool(meta.get("acquired", False))
        bad = step <= 0 if strict else step < 0
        if bad.any():
            i = int(np.argmax(bad)) + 1
            kind = "does not increase" if strict and step[i - 1] == 0 else "decreases"
            raise RunFileError(f"time_s {kind} at row {i} ({t[i - 1]:.12g} -> {t[i]:.12g})")


def check_against_data(meta: dict, n_rows: int, columns, digest: str | None) -> None:
    """Check the sidecar's record of its data file (``data_file``: rows, columns, SHA-256) and
    fault count against the CSV that was read; a mismatch means the pair is not one write."""
    status = meta.get("status", "complete")
    if status == "recording":
        return  # a recording grows: its sidecar cannot know the rows yet
    record = meta.get("data_file")
    if record is not None:
        if record.get("columns") is not None and list(record["columns"]) != list(columns):
            raise RunFileError(f"the sidecar describes columns {record['columns']}, the CSV has "
                               f"{list(columns)}: the two files are not one pair")
        if record.get("rows") is not None and record["rows"] != n_rows:
            raise RunFileError(f"the sidecar describes {record['rows']} samples, the CSV holds "
                               f"{n_rows}: the two files are not one pair (an interrupted "
                               "write?)")
        if digest is not None and record.get("sha256") not in (None, digest):
            raise RunFileError("the CSV's SHA-256 differs from the one in its sidecar: the two "
                               "files are not one pair (an interrupted write?); after editing "
                               "a CSV on purpose, delete 'data_file' from its sidecar")
    fault = meta.get("fault")
    if fault is not None and status in ("fault", "interrupted") \
            and fault["samples_read"] != n_rows:
        raise RunFileError(f"the sidecar's fault record says {fault['samples_read']} samples "
                           f"were read, the CSV holds {n_rows}")


def _ordered(columns) -> list[str]:
    cols = list(columns)
    std = [c for c in STANDARD_COLUMNS if c in cols]
    joints = [c for c in cols if c.startswith("q_deg.")]
    rest = [c for c in cols if c not in std and c not in joints]
    return std + joints + rest


# Column arrays of built Runs (read-only, already rounded), by id: a Run built from another
# Run's columns takes them as they are instead of rounding them again.
_NORMALISED = weakref.WeakValueDictionary()


def _pandas_types():
    """``(DataFrame, Series)`` if pandas is loaded (a pandas object cannot exist otherwise)."""
    pd = sys.modules.get("pandas")
    return (pd.DataFrame, pd.Series) if pd is not None else (None, None)


def _is_normalised(arr) -> bool:
    return _NORMALISED.get(id(arr)) is arr


def float_columns(table) -> dict:
    """``{name: 1-D float array}`` in canonical order from a dict or a DataFrame (a built Run's
    columns are taken as they are)."""
    frame_type, series_type = _pandas_types()
    if isinstance(table, dict):
        items = list(table.items())
    elif frame_type is not None and isinstance(table, frame_type):
        items = list(table.items())
    else:
        raise RunFileError(f"table must be a pandas DataFrame or a dict of arrays, got "
                           f"{type(table).__name__}")
    names = [str(c) for c, _ in items]
    if len(set(names)) != len(names):
        raise RunFileError(f"duplicate column names in {names}")
    out, length = {}, None
    for (_, col), name in zip(items, names):
        if not name or any(ch in name for ch in ',"\n\r') or name != name.strip():
            raise RunFileError(f"column name {name!r} is empty or holds a comma, quote, "
                               "newline or outer spaces")
        if _is_normalised(col):
            arr = col
        else:
            arr = (col.to_numpy() if series_type is not None and isinstance(col, series_type)
                   else np.asarray(col))
            if arr.dtype.kind not in "biuf":
                raise RunFileError(f"column {name!r} is not numeric (dtype {arr.dtype})")
            arr = arr.astype(float, copy=False)
            arr = arr if arr.ndim == 1 else arr.ravel()   # a strided column is rounded as it is
        if length is not None and arr.shape[0] != length:
            raise RunFileError(f"table columns must have equal lengths: {name!r} has "
                               f"{arr.shape[0]} values, the first column {length}")
        length = arr.shape[0]
        out[name] = arr
    return {n: out[n] for n in _ordered(names)}


def normalised(values: np.ndarray) -> np.ndarray:
    """``values`` rounded by :func:`round12` (once: a built Run's column is taken as it is),
    read-only and registered as normalised."""
    if _is_normalised(values):
        return values
    return _register(round12(values))


def _register(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    _NORMALISED[id(arr)] = arr
    return arr


def normalise_in_place(columns: dict) -> dict:
    """Round freshly read float arrays in place and register them as normalised, so that the
    Run built from them takes them without a copy (the loader's arrays, owned by no one else)."""
    return {name: _register(round12(values, out=values)) for name, values in columns.items()}
