"""Argument checks shared by the public functions (raise :class:`InputError` naming the argument)."""

from __future__ import annotations

import numpy as np

from .errors import InputError


def finite_array(value, name: str, *, ndim: int | None = None, shape: tuple | None = None,
                 min_len: int | None = None) -> np.ndarray:
    """Return ``value`` as a float array, raising :class:`InputError` naming ``name`` if it is
    not numeric, has the wrong number of dimensions or shape, is too short, or holds NaN/inf.

    ``shape`` may contain ``None`` for a free axis, e.g. ``(None, 2)``.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numeric: {exc}") from None
    if shape is not None:
        ndim = len(shape)
    if ndim is not None and arr.ndim != ndim:
        raise InputError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if shape is not None:
        for axis, (want, got) in enumerate(zip(shape, arr.shape)):
            if want is not None and want != got:
                raise InputError(f"{name} must have shape {shape}, got {arr.shape}")
    if min_len is not None and (arr.ndim == 0 or arr.shape[0] < min_len):
        got = 0 if arr.ndim == 0 else arr.shape[0]
        raise InputError(f"{name} needs at least {min_len} entries, got {got}")
    if not all_finite(arr):
        raise InputError(f"{name} contains NaN or infinite values")
    return arr


def all_finite(arr: np.ndarray) -> bool:
    """True when a float array holds no NaN or inf, without an array-sized temporary: min and
    max propagate NaN and are ±inf if any value is."""
    return arr.size == 0 or bool(np.isfinite(arr.min()) and np.isfinite(arr.max()))


def positive(value, name: str) -> float:
    """Return ``value`` as a float, raising :class:`InputError` unless it is finite and > 0."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(x) or x <= 0:
        raise InputError(f"{name} must be a positive finite number, got {value!r}")
    return x


def same_length(name_a: str, a: np.ndarray, name_b: str, b: np.ndarray) -> None:
    """Raise :class:`InputError` unless ``a`` and ``b`` have the same first dimension."""
    if a.shape[0] != b.shape[0]:
        raise InputError(f"{name_a} and {name_b} must have the same length, "
                         f"got {a.shape[0]} and {b.shape[0]}")


def is_whole(value, minimum: int | None = None) -> bool:
    """True when ``value`` is a whole number (int, or a float with no fraction), finite and at
    least ``minimum``; False (never an exception) for NaN, inf, text, bools and None."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer,
                                                                     np.floating)):
        return False
    if isinstance(value, (float, np.floating)) and (not np.isfinite(value)
                                                    or value != np.floor(value)):
        return False
    return minimum is None or value >= minimum


def whole_number(value, name: str, minimum: int | None = None) -> int:
    """Return ``value`` as an int, raising :class:`InputError` naming ``name`` unless it is a
    whole number >= ``minimum`` (NaN, inf and text give the error, not a crash)."""
    if not is_whole(value, minimum):
        least = "" if minimum is None else f" >= {minimum}"
        raise InputError(f"{name} must be a whole number{least}, got {value!r}")
    return int(value)
