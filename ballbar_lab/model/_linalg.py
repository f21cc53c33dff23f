"""Small dense least squares on tall matrices: one BLAS thread, and a blocked QR that scales as N.

The package's least-squares problems are tall and thin (10**3–10**7 rows, 3–40 columns). Two
things go wrong with the library defaults:

* OpenBLAS starts its threads for every call. On a small or shared machine the hand-over costs far
  more than the arithmetic (a 1 000 × 17 SVD: 0.5 ms on one thread, up to 125 ms threaded on a
  busy two-core machine). :func:`single_threaded` pins BLAS to one thread around a call, through
  ``threadpoolctl`` (which knows every BLAS that numpy and scipy load).
* LAPACK's SVD or QR of an N × k matrix with N ≫ k runs out of cache: 1 s at N = 10**6, k = 17,
  25× the time at 10**5. :func:`r_factor` computes the same triangular factor block by block
  (a stacked QR of row blocks, then a QR of the stacked small factors: a "tall-skinny QR"), so
  its time is linear in N and its rounding error that of Householder QR.
"""

from __future__ import annotations

import sys

import numpy as np

#: Rows per Householder block: 256 x 18 doubles (37 KiB) stay in the core's cache, where 1024
#: rows ran 2-3x slower per row for the 18-column harmonic design.
_BLOCK_ROWS = 256
#: Rows built and factorised per chunk (bounded temporaries of any N).
_CHUNK_ROWS = 1 << 16
#: Up to this many rows LAPACK's SVD is used directly (it fits in cache).
_DIRECT_ROWS = 4096
_controller = None
_controller_knows_scipy = False


def _thread_controller():
    """One ``ThreadpoolController``, rebuilt once if scipy (with its own OpenBLAS) loads later."""
    global _controller, _controller_knows_scipy
    has_scipy = "scipy.linalg" in sys.modules
    if _controller is None or (has_scipy and not _controller_knows_scipy):
        from threadpoolctl import ThreadpoolController

        _controller, _controller_knows_scipy = ThreadpoolController(), has_scipy
    return _controller


class single_threaded:
    """Context manager: BLAS/LAPACK calls inside it run on one thread.

    Sets each loaded BLAS (found once by threadpoolctl) to one thread and restores it on exit:
    about 15 µs, where threadpoolctl's own ``limit`` re-reads every library (~70 µs).

    Examples
    --------
    >>> a = np.vander(np.linspace(0.0, 1.0, 1000), 5)
    >>> with single_threaded():
    ...     s = np.linalg.svd(a, compute_uv=False)
    >>> s.shape
    (5,)
    """

    def __enter__(self):
        self._libs = [lib for lib in _thread_controller().lib_controllers
                      if lib.user_api == "blas"]
        self._saved = [lib.get_num_threads() for lib in self._libs]
        for lib, n in zip(self._libs, self._saved):
            if n != 1:
                lib.set_num_threads(1)
        return self

    def __exit__(self, *exc):
        for lib, n in zip(self._libs, self._saved):
            if n != 1:
                lib.set_num_threads(n)
        return False


def _stacked_r(a: np.ndarray) -> np.ndarray:
    """The R factors of a's row blocks of ``_BLOCK_ROWS``, stacked, with the remainder rows."""
    k = a.shape[1]
    n_blocks = a.shape[0] // _BLOCK_ROWS
    if n_blocks < 2 or _BLOCK_ROWS <= 2 * k:
        return a
    head = a[:n_blocks * _BLOCK_ROWS].reshape(n_blocks, _BLOCK_ROWS, k)
    return np.concatenate([np.linalg.qr(head, mode="r").reshape(n_blocks * k, k),
                           a[n_blocks * _BLOCK_ROWS:]])


def r_factor(a, y=None, scale=None) -> np.ndarray:
    """Upper-triangular ``R`` of ``a = Q R`` for a tall ``a`` (N × k), in O(N k**2) time.

    With ``y`` (N,) the factor is that of ``[a / scale | y]`` (k + 1 columns; ``scale`` (k,)
    divides the columns, default 1), built a chunk of rows at a time, so no scaled or stacked
    copy of ``a`` is made. Each chunk's row blocks of ``_BLOCK_ROWS`` are factorised in one
    stacked call; the stacked small factors are factorised again until one block is left.
    ``R`` equals LAPACK's up to the sign of each row.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> a = rng.normal(size=(5000, 4))
    >>> r = r_factor(a)
    >>> bool(np.allclose(r.T @ r, a.T @ a))
    True
    """
    a = np.asarray(a, dtype=float)

    def rows(lo, hi):
        block = a[lo:hi] if scale is None else a[lo:hi] / scale
        return block if y is None else np.column_stack([block, y[lo:hi]])

    return r_factor_rows(rows, a.shape[0], a.shape[1] + (y is not None))


def r_factor_rows(rows, n: int, k: int) -> np.ndarray:
    """:func:`r_factor` of an N × k matrix given as row blocks: ``rows(lo, hi)`` builds rows lo..hi.

    Only one chunk of ``_CHUNK_ROWS`` rows exists at a time, reduced to its k x k factor before
    the next is built, so a design matrix of 10**7 rows is factorised without ever being formed.
    A chunk given in Fortran order (columns contiguous, e.g. the transpose of a C array built
    column by column) is factorised without a copy.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 200000)
    >>> r = r_factor_rows(lambda lo, hi: np.vander(t[lo:hi], 3), t.size, 3)
    >>> a = np.vander(t, 3)
    >>> bool(np.allclose(r.T @ r, a.T @ a))
    True
    """
    def reduced(a):
        while a.shape[0] > 2 * _BLOCK_ROWS and _BLOCK_ROWS > 2 * k:
            a = _stacked_r(a)
        return a

    with single_threaded():
        parts = [reduced(_stacked_r(np.asarray(rows(lo, min(lo + _CHUNK_ROWS, n)), dtype=float)))
                 for lo in range(0, n, _CHUNK_ROWS)]
        if len(parts) > 1:   # each chunk's own factor, then the factor of those stacked
            parts = [np.linalg.qr(a, mode="r") if a.shape[0] > k else a for a in parts]
        a = reduced(np.concatenate(parts) if len(parts) > 1 else parts[0])
        return np.linalg.qr(a, mode="r")[:k]


def tall_svd(a, y, scale=None):
    """``(U.T @ y, s, Vt)`` of the thin SVD ``a / scale = U diag(s) Vt``, without forming ``U``.

    The SVD of the k × k factor of :func:`r_factor` of ``[a / scale | y]``: ``s`` and ``Vt``
    are those of ``a / scale`` (``scale`` (k,) divides the columns, default 1), and ``U.T @ y``
    is read from the factor's last column. This is what a least-squares solve with a rank check
    needs: ``x = Vt.T @ (U.T @ y / s)`` (then divided by ``scale``).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> a = rng.normal(size=(3000, 3))
    >>> y = a @ [1.0, -2.0, 0.5]
    >>> uty, s, vt = tall_svd(a, y)
    >>> print(np.round(vt.T @ (uty / s), 12) + 0.0)
    [ 1.  -2.   0.5]
    """
    a = np.asarray(a, dtype=float)
    k = a.shape[1]
    if a.shape[0] <= _DIRECT_ROWS:   # fits in cache: LAPACK's SVD directly
        with single_threaded():
            u, s, vt = np.linalg.svd(a if scale is None else a / scale, full_matrices=False)
            return u.T @ y, s, vt
    r = r_factor(a, np.asarray(y, dtype=float), scale)
    with single_threaded():
        ur, s, vt = np.linalg.svd(r[:k, :k])
    return ur.T @ r[:k, k], s, vt
