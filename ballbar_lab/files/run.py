"""The Run file format: a CSV table of samples with a JSON sidecar, and its validation.

A run named ``NAME`` is two files, ``NAME.csv`` (one row per sample) and ``NAME.json`` (the
metadata). Every column is a float column.

Columns, in the order they are written::

    time_s         seconds from the start of the record; non-decreasing, and strictly
                   increasing for acquired runs (sidecar "acquired": true)
    reading_mm     relative transducer reading (displacement, not a length)
    length_mm      absolute link length (ball centre to ball centre)
    angle_deg      angle on a synchronised circle
    radius_mm      measured radius on a synchronised circle (the absolute length)
    q_deg.<joint>  commanded joint angles, e.g. ``q_deg.W``, ``q_deg.U`` (in the table's order)
    <other>        any extra float columns (in the table's order)

Sidecar keys::

    procedure          required, one of PROCEDURES
    simulated          bool; simulated data must say so (default False)
    nominal_radius_mm  required for "circle"
    status             "complete" | "recording" | "fault" | "interrupted"
    fault              null or {"kind": str, "message": str, "samples_read": int}
    acquired           bool; time_s must be strictly increasing when true
    data_file          written by save_run/the recorder: {"rows", "columns", "sha256"} of the
                       CSV; load_run checks it against the CSV and removes it from Run.meta
    plan, link, path, sync, ...   typed sub-keys (files/checks.py: SIDECAR_TYPES); any other
                       key is free-form plain JSON

A circle needs either ``angle_deg`` + ``radius_mm`` (synchronised) or ``time_s`` + ``reading_mm``
(raw readings); ``raw`` needs ``time_s`` + ``reading_mm``; every other procedure needs one
measurement column (``reading_mm``, ``length_mm`` or ``radius_mm``).

Writing is atomic per pair and refuses to replace an existing pair unless ``force=True``
(files/format.py: data first, sidecar last, both via temporary names and ``os.replace``).
Byte stability: floats are written with ``%.12g`` (12 significant digits: 1 pm at 1 m, 1 ns at
1000 s), rows end in ``\\n``, the sidecar is ``json.dumps(meta, sort_keys=True, indent=2)`` plus a
newline. A :class:`Run` rounds its values to those 12 digits when it is built, so saving the same
Run twice gives identical bytes and ``load_run(save_run(run))`` equals ``run`` exactly. Loading
streams the CSV, checks every sidecar key's type and the sidecar against the CSV, and drops a
last CSV line without its newline when the sidecar says "recording" (a recording killed
mid-write) or when it is not a complete row; a well-formed unterminated last row of a finished
file (typed by hand) is kept.

Example
-------
>>> import tempfile, os
>>> run = Run.from_columns({"angle_deg": [0.0, 90.0, 180.0, 270.0],
...                         "radius_mm": [200.001, 199.999, 200.002, 199.998]},
...                        procedure="circle", nominal_radius_mm=200.0, simulated=True)
>>> run
Run(circle, 4 samples, simulated, columns=[angle_deg, radius_mm])
>>> folder = tempfile.mkdtemp()
>>> csv_path, json_path = save_run(run, os.path.join(folder, "c1"))
>>> print(open(csv_path).read().splitlines()[1])
0,200.001
>>> load_run(csv_path) == run
True
"""

from __future__ import annotations

import json
from dataclasses import FrozenInstanceError
from pathlib import Path

import numpy as np

from ..errors import RunFileError
from .checks import (PROCEDURES, STANDARD_COLUMNS, STATUSES, check_against_data, check_sidecar,
                     validate_columns)
from .checks import float_columns as _float_columns
from .checks import normalise_in_place
from .checks import normalised as _normalised
from .format import (FLOAT_FORMAT, csv_header, dump_meta, format_rows, plain_json, read_csv,
                     write_pair)

__all__ = ["PROCEDURES", "STATUSES", "Run", "save_run", "load_run", "validate_run",
           "run_paths", "format_rows", "csv_header", "dump_meta", "FLOAT_FORMAT"]

FILE_KEYS = ("data_file",)  # describe the files on disk, not the run


def validate_run(table, meta) -> None:
    """Check a table and sidecar against the Run format; raise :class:`RunFileError` if not.

    Parameters
    ----------
    table : pandas.DataFrame or dict of 1-D arrays
        One row per sample; see the module docstring for the columns.
    meta : dict
        The sidecar content; every documented key is type-checked (files/checks.py).

    Raises
    ------
    RunFileError
        Unknown or missing procedure, missing ``nominal_radius_mm`` for a circle, a sidecar key
        of the wrong type, missing required column, non-numeric column, NaN/inf values,
        decreasing time, bad status or fault record.

    Examples
    --------
    >>> validate_run({"time_s": [0.0, 1.0], "reading_mm": [0.1, 0.2]}, {"procedure": "raw"})
    >>> validate_run({"time_s": [1.0, 0.0], "reading_mm": [0.1, 0.2]}, {"procedure": "raw"})
    Traceback (most recent call last):
    ...
    ballbar_lab.errors.RunFileError: time_s decreases at row 1 (1 -> 0)
    """
    check_sidecar(meta)
    validate_columns(_float_columns(table), meta)


class Run:
    """One recorded or simulated run: a table of samples and its metadata.

    Building a Run validates it (:func:`validate_run`), orders the columns as documented in
    :mod:`ballbar_lab.files.run`, converts every column to float rounded to 12 significant digits
    (once per Run: columns taken from another Run are not rounded again), and turns ``meta`` into
    plain JSON types. The columns are kept as read-only float arrays; the pandas DataFrame
    :attr:`table` is built the first time it is asked for. ``Run`` is frozen; use
    :meth:`with_meta` to change metadata. Two Runs are equal when columns and metadata are equal.

    Parameters
    ----------
    table : pandas.DataFrame or dict of 1-D arrays
        One row per sample; see the module docstring for the columns.
    meta : dict
        The sidecar content.

    Attributes
    ----------
    meta : dict
        The sidecar content.
    """

    __slots__ = ("_columns", "_length", "_table", "meta")

    def __init__(self, table, meta):
        columns = {name: _normalised(values) for name, values in _float_columns(table).items()}
        meta = plain_json(meta)
        for key in FILE_KEYS:
            meta.pop(key, None)
        check_sidecar(meta)
        validate_columns(columns, meta)
        self._set(columns, meta)

    def _set(self, columns: dict, meta: dict) -> None:
        object.__setattr__(self, "_columns", columns)
        object.__setattr__(self, "_length", len(next(iter(columns.values()))) if columns else 0)
        object.__setattr__(self, "_table", None)
        object.__setattr__(self, "meta", meta)

    def __setattr__(self, name, value):
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name):
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __reduce__(self):
        return (Run, (dict(self._columns), self.meta))

    @classmethod
    def from_columns(cls, columns: dict, **meta) -> "Run":
        """Build a Run from ``{name: 1-D array}`` and sidecar keys given as keywords."""
        if not isinstance(columns, dict):
            raise RunFileError(f"columns must be a dict of arrays, got {type(columns).__name__}")
        return cls(dict(columns), meta)

    @property
    def table(self):
        """The samples as a pandas DataFrame, built at first use (treat as read-only)."""
        if self._table is None:
            import pandas as pd
            object.__setattr__(self, "_table", pd.DataFrame(self._columns, copy=False))
        return self._table

    @property
    def arrays(self) -> dict:
        """``{name: read-only float array}`` in column order, without pandas (a new dict)."""
        return dict(self._columns)

    @property
    def procedure(self) -> str:
        return self.meta["procedure"]

    @property
    def simulated(self) -> bool:
        return bool(self.meta.get("simulated", False))

    @property
    def status(self) -> str:
        return self.meta.get("status", "complete")

    @property
    def columns(self) -> list[str]:
        return list(self._columns)

    def column(self, name: str) -> np.ndarray:
        """Return a column as a read-only float array; raise :class:`RunFileError` if it is absent."""
        if name not in self._columns:
            raise RunFileError(f"run has no column {name!r}; columns are {self.columns}")
        return self._columns[name]

    def _maybe(self, name):
        return self._columns.get(name)

    # Standard columns as float arrays, or None when the run does not have them.
    time_s = property(lambda self: self._maybe("time_s"), doc="Sample times (s) or None.")
    reading_mm = property(lambda self: self._maybe("reading_mm"),
                          doc="Relative readings (mm) or None.")
    length_mm = property(lambda self: self._maybe("length_mm"),
                         doc="Absolute link lengths (mm) or None.")
    angle_deg = property(lambda self: self._maybe("angle_deg"), doc="Circle angles or None.")
    radius_mm = property(lambda self: self._maybe("radius_mm"), doc="Circle radii or None.")

    @property
    def joint_names(self) -> list[str]:
        """Joints with a commanded-angle column ``q_deg.<joint>``, in table order."""
        return [c[len("q_deg."):] for c in self._columns if c.startswith("q_deg.")]

    @property
    def q_deg(self):
        """Commanded joint angles as an (N, dof) array (columns as :attr:`joint_names`), or None."""
        names = self.joint_names
        if not names:
            return None
        out = np.empty((self._length, len(names)))
        for j, name in enumerate(names):
            out[:, j] = self._columns[f"q_deg.{name}"]
        return out

    def with_meta(self, **updates) -> "Run":
        """Return a new Run with sidecar keys updated (a value of None is stored as null); the
        columns are shared, not copied or rounded again."""
        meta = plain_json(dict(self.meta, **updates))
        for key in FILE_KEYS:
            meta.pop(key, None)
        check_sidecar(meta)
        validate_columns(self._columns, meta)
        run = object.__new__(Run)
        run._set(self._columns, meta)
        return run

    def __len__(self) -> int:
        return self._length

    def __eq__(self, other):
        if not isinstance(other, Run):
            return NotImplemented
        return (self.meta == other.meta and self.columns == other.columns
                and len(self) == len(other)
                and all(np.array_equal(a, other._columns[name])
                        for name, a in self._columns.items()))

    __hash__ = object.__hash__

    def __repr__(self) -> str:
        flags = ["simulated"] if self.simulated else []
        if self.status != "complete":
            flags.append(self.status)
        cols = self.columns
        shown = ", ".join(cols[:6]) + (f", ... (+{len(cols) - 6})" if len(cols) > 6 else "")
        extra = "".join(f", {f}" for f in flags)
        return f"Run({self.procedure}, {len(self)} samples{extra}, columns=[{shown}])"


def run_paths(path) -> tuple[Path, Path]:
    """Return ``(NAME.csv, NAME.json)`` for ``NAME``, ``NAME.csv`` or ``NAME.json``."""
    try:
        p = Path(path)
    except TypeError:
        raise RunFileError(f"a run path must be a string or a Path, got {path!r}") from None
    if p.suffix.lower() in (".csv", ".json"):
        p = p.with_suffix("")
    if not p.name:
        raise RunFileError(f"a run path needs a NAME, got {str(path)!r}")
    return p.with_name(p.name + ".csv"), p.with_name(p.name + ".json")


def existing_outputs(path) -> list[Path]:
    """The files of the pair ``path`` that already exist."""
    return [p for p in run_paths(path) if p.exists() or p.is_symlink()]


def refuse_existing(path, force: bool) -> None:
    """Raise :class:`RunFileError` if the pair exists and ``force`` is false, or if a pair path
    is a directory."""
    for p in run_paths(path):
        if p.is_dir():
            raise RunFileError(f"{p} is a directory; give a NAME for the run files")
    found = existing_outputs(path)
    if found and not force:
        raise RunFileError(f"{found[0]} exists; pass force=True (--force) to replace it")


def save_run(run: Run, path, *, force: bool = False) -> tuple[Path, Path]:
    """Write ``run`` as ``NAME.csv`` and ``NAME.json``; return both paths.

    ``path`` may be ``NAME``, ``NAME.csv`` or ``NAME.json``. The pair is written atomically
    (data first, sidecar last, both via temporary names): a crash leaves the old pair or the
    complete new one. An existing pair is refused unless ``force=True``.
    """
    if not isinstance(run, Run):
        raise RunFileError(f"save_run needs a Run, got {type(run).__name__}")
    csv_path, json_path = run_paths(path)
    refuse_existing(path, force)
    if not csv_path.parent.is_dir():
        raise RunFileError(f"folder {csv_path.parent} does not exist; create it first")
    try:
        write_pair(csv_path, json_path, run.columns, list(run.arrays.values()), run.meta)
    except OSError as exc:
        raise RunFileError(f"cannot write {csv_path}: {exc.strerror or exc}") from None
    return csv_path, json_path


def load_sidecar(json_path: Path) -> dict:
    """The sidecar ``json_path`` as a dict; :class:`RunFileError` for any unreadable file."""
    try:
        raw = json_path.read_bytes()
    except FileNotFoundError:
        raise RunFileError(f"sidecar {json_path} does not exist") from None
    except IsADirectoryError:
        raise RunFileError(f"sidecar {json_path} is a directory, not a JSON file") from None
    except OSError as exc:
        raise RunFileError(f"cannot read {json_path}: {exc.strerror or exc}") from None
    try:
        meta = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise RunFileError(f"sidecar {json_path} is not UTF-8 text ({exc.reason} at byte "
                           f"{exc.start}); save it as UTF-8") from None
    except RecursionError:
        raise RunFileError(f"sidecar {json_path} is nested too deeply to be a Run "
                           "sidecar") from None
    except json.JSONDecodeError as exc:
        raise RunFileError(f"sidecar {json_path} is not valid JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise RunFileError(f"sidecar {json_path} must hold a JSON object")
    return meta


def load_run(path) -> Run:
    """Read a Run from ``NAME.csv`` + ``NAME.json`` (``path`` may name either, or ``NAME``).

    The CSV is streamed; the sidecar's keys are type-checked and its record of the CSV (rows,
    columns, SHA-256, fault sample count) must match the CSV read.

    Raises
    ------
    RunFileError
        A file is missing or unreadable, the sidecar is not valid JSON, the two files are not
        one pair, or the content fails :func:`validate_run`.
    """
    csv_path, json_path = run_paths(path)
    meta = load_sidecar(json_path)
    try:
        check_sidecar(meta)
    except RunFileError as exc:
        raise RunFileError(f"{json_path}: {exc}") from None
    columns, digest, dropped = read_csv(csv_path, meta.get("status") == "recording")
    n_rows = len(next(iter(columns.values()))) if columns else 0
    try:
        check_against_data(meta, n_rows, list(columns), None if dropped else digest)
        return Run(normalise_in_place(columns), meta)
    except RunFileError as exc:
        raise RunFileError(f"{csv_path}: {exc}") from None
