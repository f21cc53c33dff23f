"""The bytes of a Run pair: ``%.12g`` rounding and rows, streamed CSV writes and reads, the
atomic pair commit and the per-NAME lock.

Writing a pair (:func:`write_pair`): the CSV goes to ``NAME.csv.tmp`` in blocks (never the whole
text in memory), the sidecar — with ``data_file`` = rows, columns and the CSV's SHA-256 — to
``NAME.json.tmp``; then ``os.replace`` puts the data in place first and the sidecar last, with
Ctrl-C held back between the two renames. A crash while the temporary files are written leaves
the old pair; a kill between the two renames (a few microseconds) leaves a new CSV under the old
sidecar, which the loader refuses because rows and SHA-256 no longer match.

Reading (:func:`read_csv`, files/csvread.py) streams the file through numpy's C parser, hashing
the bytes on the way, and drops a torn last line (no newline) of a recording killed mid-write.

Example
-------
>>> round12(np.array([0.1 + 0.2, 2.0 / 3.0, 1e-300])).tolist()
[0.3, 0.666666666667, 1e-300]
>>> format_rows(np.array([[0.0, 200.001], [1.5, 1e-5]]))
'0,200.001\\n1.5,1e-05\\n'
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import signal
import threading
from pathlib import Path

import numpy as np

from ..errors import RunFileError
from .csvread import read_csv

__all__ = ["FLOAT_FORMAT", "round12", "round12_reference", "format_rows", "csv_header",
           "dump_meta", "plain_json", "CsvWriter", "write_pair", "commit_pair", "read_csv",
           "run_lock", "held_interrupts"]

FLOAT_FORMAT = "%.12g"
BLOCK_ROWS = 65536
# values per block of round12: its temporaries (64 KiB each) stay below the allocator's mmap
# threshold and in cache; 2-3x faster at 10^6 values than blocks of BLOCK_ROWS
ROUND_BLOCK = 8192
# Exactly representable powers of ten (10**k for |k| <= 22), the scale of the fast path.
_P10 = np.array([float(10 ** k) for k in range(23)])


def round12_reference(values) -> np.ndarray:
    """``float("%.12g" % v)`` for every value: the definition :func:`round12` reproduces."""
    arr = np.asarray(values, dtype=float)
    return np.array([float(FLOAT_FORMAT % v) for v in arr.ravel().tolist()],
                    dtype=float).reshape(arr.shape)


def round12(values, *, out: np.ndarray | None = None) -> np.ndarray:
    """Round to 12 significant digits, bit-identical to ``float("%.12g" % v)``.

    Fast path: with ``m = rint(x * 10**k)`` (12 integer digits, ``|k| <= 22`` so ``10**k`` is
    exact) the result ``m / 10**k`` is one correctly rounded operation on exact operands, which is
    what parsing the 12-digit decimal gives. Zeros (of either sign) are their own rounding.
    Values whose scaled fraction lies within 1e-3 of one half (where the scaling's own rounding
    could flip the digit), non-finite values and magnitudes outside 1e-11..1e33 take the exact
    per-value path. ``out`` (a 1-D float array, which may be ``values`` itself) takes the result
    in place of a new array.
    """
    x = np.asarray(values, dtype=float)
    if out is not None:
        if x.ndim != 1 or out.shape != x.shape:
            raise ValueError("round12(out=...) takes a 1-D array of the values' shape")
        for start in range(0, x.size, ROUND_BLOCK):  # block by block: in place is safe
            out[start:start + ROUND_BLOCK] = _round12_block(x[start:start + ROUND_BLOCK])
        return out
    flat = x if x.ndim == 1 else x.ravel()   # a 1-D strided view is read block by block
    if flat.size > ROUND_BLOCK:  # in blocks: the temporaries stay small for any length
        out = np.empty(flat.shape)
        for start in range(0, flat.size, ROUND_BLOCK):
            out[start:start + ROUND_BLOCK] = _round12_block(flat[start:start + ROUND_BLOCK])
        return out.reshape(x.shape)
    return _round12_block(flat).reshape(x.shape)


def _round12_block(flat: np.ndarray) -> np.ndarray:
    if not flat.any():  # all zeros: their own rounding, signs kept
        return flat.copy()
    if flat.size > 1 and flat[0] == flat[-1] and bool((flat == flat[0]).all()) \
            and np.isfinite(flat[0]) and flat[0] != 0:
        # a constant column (a joint held still): round one value (zeros keep their sign)
        return np.full(flat.shape, float(FLOAT_FORMAT % flat[0]))
    ax = np.abs(flat)
    with np.errstate(all="ignore"):
        e = np.floor(np.log10(np.where(ax > 0, ax, 1.0))).astype(np.int64)
        k = 11 - e
        fast = np.isfinite(flat) & (ax > 0) & (np.abs(k) <= 22)
        kk = np.clip(np.abs(k), 0, 22)
        scale = _P10[kk]
        up = k >= 0
        y = np.where(up, flat * scale, flat / scale)
        m = np.rint(y)
        near_tie = np.abs(np.abs(y - np.floor(y)) - 0.5) < 1e-3
        out = np.where(up, m / scale, m * scale)
    zero = ax == 0  # constant joints are whole columns of zeros: never the slow path
    out[zero] = flat[zero]
    # a log10 off by one at a power of ten gives 13 (or 11) digits: redo those exactly
    digits_ok = (np.abs(m) <= 1e12) & (np.abs(m) >= 1e11)
    slow = ~((fast & ~near_tie & digits_ok) | zero)
    if slow.any():
        idx = np.flatnonzero(slow)
        out[idx] = [float(FLOAT_FORMAT % v) for v in flat[idx].tolist()]
    return out


def plain_json(meta) -> dict:
    """``meta`` as plain JSON types (numpy scalars and arrays converted; NaN refused)."""
    def default(obj):
        if isinstance(obj, np.generic):
            return obj.item()
        if isinstance(obj, np.ndarray):
            return obj.tolist()
        raise TypeError(f"{type(obj).__name__} is not a plain JSON type")
    if not isinstance(meta, dict):
        raise RunFileError(f"meta must be a dict, got {type(meta).__name__}")
    try:
        return json.loads(json.dumps(meta, default=default, allow_nan=False))
    except (TypeError, ValueError, RecursionError) as exc:
        raise RunFileError(f"meta must hold plain JSON values (no NaN): {exc}") from None


def dump_meta(meta: dict) -> str:
    """The sidecar text: sorted keys, indent 2, trailing newline."""
    return json.dumps(plain_json(meta), sort_keys=True, indent=2, allow_nan=False) + "\n"


def csv_header(columns) -> str:
    """The CSV header line (with its newline) for ``columns``."""
    return ",".join(columns) + "\n"


def format_rows(values) -> str:
    """Format an (N, C) float array as CSV rows (``%.12g``, ``\\n`` endings)."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.size == 0:
        return ""
    row = ",".join([FLOAT_FORMAT] * arr.shape[1]) + "\n"
    return "".join([row % r for r in map(tuple, arr.tolist())])


class CsvWriter:
    """Writes a CSV file in blocks, hashing the bytes; ``rows`` and ``sha256`` describe it."""

    def __init__(self, path, columns):
        self.path, self.columns = Path(path), tuple(columns)
        self._fh = open(self.path, "wb")
        self._hash = hashlib.sha256()
        self.rows = 0
        self._write(csv_header(self.columns))

    def _write(self, text: str) -> None:
        data = text.encode("utf-8")
        self._fh.write(data)
        self._hash.update(data)

    def append(self, rows) -> None:
        arr = np.asarray(rows, dtype=float)
        for start in range(0, arr.shape[0], BLOCK_ROWS):
            self._write(format_rows(arr[start:start + BLOCK_ROWS]))
        self.rows += arr.shape[0]

    def append_columns(self, columns) -> None:
        """Append rows given as equal-length 1-D columns, stacked one block at a time."""
        n = len(columns[0]) if len(columns) else 0
        for start in range(0, n, BLOCK_ROWS):
            self.append(np.column_stack([c[start:start + BLOCK_ROWS] for c in columns]))

    def flush(self, fsync: bool = False) -> None:
        self._fh.flush()
        if fsync:
            os.fsync(self._fh.fileno())

    @property
    def sha256(self) -> str:
        return self._hash.hexdigest()

    def record(self) -> dict:
        """The sidecar's ``data_file`` entry."""
        return {"rows": self.rows, "columns": list(self.columns), "sha256": self.sha256}

    def close(self, fsync: bool = False) -> None:
        if not self._fh.closed:
            self.flush(fsync)
            self._fh.close()

    @property
    def closed(self) -> bool:
        return self._fh.closed


_holding = []  # depth of nested held_interrupts blocks (main thread)


@contextlib.contextmanager
def held_interrupts():
    """Hold Ctrl-C (SIGINT) back for the block and deliver it afterwards (main thread only;
    a nested block defers to the outermost one)."""
    if threading.current_thread() is not threading.main_thread() or _holding:
        yield
        return
    caught = []
    try:
        previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    except ValueError:  # signals unavailable (embedded interpreter)
        yield
        return
    _holding.append(True)
    try:
        yield
    finally:
        _holding.pop()
        signal.signal(signal.SIGINT, previous)
        if caught:
            raise KeyboardInterrupt


def _tmp(path: Path) -> Path:
    return path.with_name(path.name + ".tmp")


def _write_text(path: Path, text: str) -> None:
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())


def commit_pair(csv_path: Path, json_path: Path) -> None:
    """Rename ``NAME.csv.tmp`` then ``NAME.json.tmp`` into place, Ctrl-C held back."""
    with held_interrupts():
        os.replace(_tmp(csv_path), csv_path)
        os.replace(_tmp(json_path), json_path)


def write_pair(csv_path: Path, json_path: Path, columns, values, meta: dict) -> None:
    """Write the pair atomically (see the module docstring); ``meta`` gains ``data_file``.

    ``values`` is an (N, C) array or a list of C 1-D columns (never stacked whole)."""
    writer = CsvWriter(_tmp(csv_path), columns)
    try:
        if isinstance(values, list):
            writer.append_columns(values)
        else:
            writer.append(values)
        writer.close(fsync=True)
        _write_text(_tmp(json_path), dump_meta(dict(meta, data_file=writer.record())))
        commit_pair(csv_path, json_path)
    except BaseException:
        writer.close()
        for p in (_tmp(csv_path), _tmp(json_path)):
            with contextlib.suppress(OSError):
                p.unlink()
        raise


def write_meta(json_path: Path, meta: dict) -> None:
    """Rewrite a sidecar atomically (temporary name, fsync, rename)."""
    _write_text(_tmp(json_path), dump_meta(meta))
    os.replace(_tmp(json_path), json_path)


def _try_lock(fd: int) -> bool:
    try:
        if os.name == "nt":
            import msvcrt
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        else:
            import fcntl
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


@contextlib.contextmanager
def run_lock(csv_path: Path):
    """Hold an exclusive lock on ``NAME.lock`` for the block; refuse at once if it is taken.

    ``fcntl.flock`` (``msvcrt.locking`` on Windows): the kernel releases the lock when the
    process ends, even when it is killed, so a crash never leaves a stale lock. The lock file is
    removed on release; a locker that finds its file removed meanwhile takes a fresh one.
    """
    lock_path = csv_path.with_suffix(".lock")
    for _ in range(5):
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise RunFileError(f"cannot create {lock_path}: {exc.strerror or exc}") from None
        if not _try_lock(fd):
            os.close(fd)
            raise RunFileError(f"{csv_path.with_suffix('')} is being written by another "
                               f"recording (lock {lock_path} is held); choose another NAME "
                               "or wait for it to finish")
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(lock_path))
        except OSError:
            same = False
        if same:
            break
        os.close(fd)  # locked a file its holder had just removed: take the new one
    else:
        raise RunFileError(f"cannot take the lock {lock_path}: it keeps being replaced")
    try:
        yield lock_path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock_path)
        os.close(fd)
