"""Reading the CSV of a Run pair with numpy alone: the C parser on the way in, a line-by-line
reader for whatever it cannot take.

:func:`read_csv` hashes a finished file (SHA-256) and hands it to ``numpy.loadtxt`` by path, so
that numpy's C parser reads it in large chunks; a recording (which may still grow) or a file whose
torn last line is dropped is parsed from the very bytes that are hashed, line by line through
the same parser. Whatever that fast path does not take as it stands — a parse error, a row with
a count of fields other than the header's, a NaN, a byte that is not ASCII — is read again by
:func:`read_rows`, the definition of what a Run CSV may hold, which either returns the same
columns or names the file, line and column of the first offending field.

What a data line may hold (the rules of the pandas reader this replaces, but for the three
cases noted):

- lines end in ``\\n``, ``\\r\\n`` or ``\\r``; empty lines and lines of only spaces or tabs are
  skipped;
- one field per column, comma-separated; any row may end in one more, empty field (a trailing
  comma; pandas took it only when the first data row had one); more fields than columns are
  refused (pandas dropped the extra fields when the first data row had them);
- a field is a decimal number (optional sign, digits with an optional point, optional exponent;
  ``inf``/``infinity`` of any case) with optional blanks around it, optionally in double quotes;
  a whole number beyond the 64-bit integers is a number too (pandas refused it);
- an empty field, ``nan`` and the usual spellings of a missing value (``NA``, ``null``, ...) are
  refused as "no number"; anything else (``0x10``, ``1_0``, ``1d3``, ``True``, ``#``) as "not
  numeric".

Example
-------
>>> import tempfile
>>> path = Path(tempfile.mkdtemp()) / "r.csv"
>>> _ = path.write_bytes(b"time_s,reading_mm\\n0,1.5\\n0.001,1.25\\n")
>>> columns, sha256, dropped = read_csv(path, recording=False)
>>> columns["reading_mm"].tolist(), len(sha256), dropped
([1.5, 1.25], 64, False)
"""

from __future__ import annotations

import csv
import hashlib
import io
import os
import re
import warnings
from pathlib import Path

import numpy as np

from ..errors import RunFileError

__all__ = ["read_csv", "read_rows"]

_BLOCK = 1 << 20
_NUMBER = re.compile(r"[ \t\v\f]*[+-]?(?:\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?"
                     r"|(?i:inf(?:inity)?))[ \t\v\f]*", re.ASCII)
# the spellings pandas reads as a missing value (pandas.read_csv, na_values)
_MISSING = frozenset(["", "#N/A", "#N/A N/A", "#NA", "-1.#IND", "-1.#QNAN", "-NaN", "-nan",
                      "1.#IND", "1.#QNAN", "<NA>", "N/A", "NA", "NULL", "NaN", "None", "n/a",
                      "nan", "null"])


class _Hashed(io.RawIOBase):
    """The first ``limit`` bytes of a binary file, hashed as they are read; ``ascii`` says
    whether every byte from offset ``ascii_from`` on was ASCII."""

    def __init__(self, fh, limit: int, ascii_from: int = 0):
        self._fh, self._left, self.hash = fh, limit, hashlib.sha256()
        self._pos, self._ascii_from, self.ascii = 0, ascii_from, True

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        n = min(len(buffer), self._left)
        if n <= 0:
            return 0
        data = self._fh.read(n)
        buffer[:len(data)] = data
        self._left -= len(data)
        self.hash.update(data)
        if self.ascii:
            self.ascii = data[max(0, self._ascii_from - self._pos):].isascii()
        self._pos += len(data)
        return len(data)


def _open(csv_path: Path):
    try:
        return open(csv_path, "rb")
    except FileNotFoundError:
        raise RunFileError(f"run file {csv_path} does not exist") from None
    except IsADirectoryError:
        raise RunFileError(f"run file {csv_path} is a directory, not a CSV file") from None
    except OSError as exc:
        raise RunFileError(f"cannot read {csv_path}: {exc.strerror or exc}") from None


def _last_line(fh, size: int) -> tuple[bytes, int]:
    """The bytes after the last newline and the offset where they start."""
    pos, tail = size, b""
    while pos > 0:
        step = min(65536, pos)
        pos -= step
        fh.seek(pos)
        tail = fh.read(step) + tail
        cut = tail.rfind(b"\n")
        if cut >= 0:
            return tail[cut + 1:], pos + cut + 1
    return tail, 0


def _complete_row(line: bytes, n_fields: int) -> bool:
    parts = line.split(b",")
    try:
        return len(parts) == n_fields and all(np.isfinite(float(p)) for p in parts)
    except ValueError:
        return False


def _header(csv_path: Path, header_line: bytes) -> list[str]:
    if not header_line.strip():
        raise RunFileError(f"{csv_path} is empty (no header line)")
    if not header_line.endswith(b"\n"):
        raise RunFileError(f"{csv_path} has no complete header line")
    try:
        header = header_line.decode("utf-8").rstrip("\r\n").split(",")
    except UnicodeDecodeError as exc:
        raise RunFileError(f"{csv_path} is not UTF-8 text: {exc}") from None
    if len(set(header)) != len(header):
        raise RunFileError(f"{csv_path}: duplicate column names in header {header}")
    if any(not name or '"' in name or "\r" in name or "\ufeff" in name for name in header):
        raise RunFileError(f"{csv_path}: the header {header} does not parse as column names "
                           "(an empty name, a quote, a stray carriage return or a byte-order "
                           "mark)")
    return header


def read_csv(csv_path: Path, recording: bool) -> tuple[dict, str, bool]:
    """Read ``csv_path`` as ``({column: float array}, sha256 of the bytes used, dropped)``.

    A last line without its newline is dropped (``dropped`` True) when the run is a recording
    or the line is not a complete row; a complete one of a finished file is kept.
    """
    with _open(csv_path) as fh:
        size = os.fstat(fh.fileno()).st_size
        header_line = fh.readline(1 << 16)
        header = _header(csv_path, header_line)
        tail, start = _last_line(fh, size)
        limit, dropped = size, False
        if tail.strip() and (recording or not _complete_row(tail, len(header))):
            limit, dropped = start, True
        # numpy reads non-ASCII blanks (U+00A0...) as spaces: such files take the exact reader
        if recording or dropped:  # parse exactly the bytes hashed: the file may be growing
            values, digest = _parse_hashed(fh, limit, header_line, header)
        else:  # a finished file: hash it, then numpy reads it by path in large chunks
            digest, ascii_body = _hash(fh, limit, len(header_line))
            values = _parse(csv_path, header, 1) if ascii_body else None
            if not _same_file(fh, csv_path):  # replaced meanwhile: read the bytes hashed
                values, digest = _parse_hashed(fh, limit, header_line, header)
        if values is None:  # the exact reader: the same columns or the offending line
            fh.seek(0)
            return read_rows(csv_path, fh, limit, header), _hash(fh, limit, 0)[0], dropped
    if values.shape[0] == 0:
        return {name: np.zeros(0) for name in header}, digest, dropped
    return {name: values[:, j] for j, name in enumerate(header)}, digest, dropped


def _hash(fh, limit: int, ascii_from: int) -> tuple[str, bool]:
    """SHA-256 of the first ``limit`` bytes of ``fh``, and whether those from ``ascii_from`` on
    are ASCII."""
    fh.seek(0)
    digest = hashlib.sha256(fh.read(ascii_from))
    left, ascii_rest = limit - ascii_from, True
    while left > 0:
        data = fh.read(min(_BLOCK, left))
        if not data:
            break
        digest.update(data)
        ascii_rest = ascii_rest and data.isascii()
        left -= len(data)
    return digest.hexdigest(), ascii_rest


def _same_file(fh, csv_path: Path) -> bool:
    """Whether ``csv_path`` still names the open file ``fh``, unchanged."""
    try:
        a, b = os.fstat(fh.fileno()), os.stat(csv_path)
    except OSError:
        return False
    return (a.st_dev, a.st_ino, a.st_size, a.st_mtime_ns) == (b.st_dev, b.st_ino, b.st_size,
                                                              b.st_mtime_ns)


def _parse_hashed(fh, limit: int, header_line: bytes, header: list[str]):
    """``(values, sha256)``: numpy.loadtxt over the lines of the first ``limit`` bytes of
    ``fh`` as they are read and hashed (values None: see _parse)."""
    fh.seek(0)
    body = _Hashed(fh, limit, ascii_from=len(header_line))
    text = io.TextIOWrapper(io.BufferedReader(body, _BLOCK), encoding="utf-8", newline=None)
    text._CHUNK_SIZE = _BLOCK  # decode in large chunks, as the file is read
    try:
        text.readline()  # the header, checked by the caller
        values = _parse(text, header, 0)
        text.read()  # hash any bytes the parser did not need
    except UnicodeDecodeError:
        values = None
    return (values if body.ascii else None), body.hash.hexdigest()


def _parse(source, header: list[str], skiprows: int):
    """numpy.loadtxt's (N, C) array, or None where the exact reader must decide."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data": a header-only file
            values = np.loadtxt(source, delimiter=",", comments=None, quotechar='"',
                                dtype=float, ndmin=2, skiprows=skiprows, encoding="utf-8")
    except (ValueError, UnicodeDecodeError):
        return None
    if values.shape[0] and (values.shape[1] != len(header) or np.isnan(values).any()):
        return None
    return values


def _lines(csv_path: Path, fh, limit: int):
    """``(line number, text)`` of every line after the header, split at ``\\n``, ``\\r\\n`` and
    ``\\r`` as the parser splits them; a line that is not UTF-8 is refused with its number."""
    body = io.BufferedReader(_Hashed(fh, limit), _BLOCK)
    body.readline()
    number = 1
    for raw in body:
        number += 1
        try:
            line = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RunFileError(f"{csv_path} is not UTF-8 text: line {number} has the byte "
                               f"0x{raw[exc.start]:02x} at position {exc.start + 1} "
                               f"({exc.reason}); save the file as UTF-8") from None
        pieces = line.rstrip("\n").split("\r")
        if len(pieces) > 1 and pieces[-1] == "":
            pieces.pop()  # "\r\n"
        for piece in pieces:
            yield number, piece


def _fields(csv_path: Path, number: int, line: str) -> list[str]:
    if '"' not in line:
        return line.split(",")
    try:
        return next(csv.reader([line], strict=True))
    except csv.Error as exc:
        raise RunFileError(f"{csv_path} is not a valid CSV table: line {number} has a "
                           f"misplaced or unclosed quote ({exc})") from None


def read_rows(csv_path: Path, fh, limit: int, header: list[str]) -> dict:
    """The columns of the first ``limit`` bytes of ``fh`` (a binary file at offset 0), read line
    by line in Python; :class:`RunFileError` naming the file, line and column of the first field
    that is not a number (see the module docstring)."""
    n = len(header)
    out = [[] for _ in header]
    row = 0
    for number, line in _lines(csv_path, fh, limit):
        if not line.strip(" \t"):
            continue
        row += 1
        where = f"{csv_path}, line {number}: data line {row}"
        fields = _fields(csv_path, number, line)
        if len(fields) == n + 1 and not fields[-1].strip(" \t"):
            fields.pop()  # a trailing comma
        if len(fields) > n:
            raise RunFileError(f"{csv_path} is not a valid CSV table: line {number} (data line "
                               f"{row}) has {len(fields)} fields, the header {n}")
        for j, name in enumerate(header):
            field = fields[j].strip(" \t\v\f") if j < len(fields) else ""
            if field in _MISSING:
                raise RunFileError(f"{where} has no number in column {name!r} (a short row, "
                                   "an empty field or NaN)")
            if not _NUMBER.fullmatch(field):
                raise RunFileError(f"{csv_path}: column {name!r} is not numeric (line {number},"
                                   f" data line {row}: {field[:40]!r})")
            out[j].append(float(field))
    return {name: np.array(values, dtype=float) for name, values in zip(header, out)}
