"""Element-wise copies for the compiled integrators.

An array-to-array slice assignment (``y[:] = y_new``, ``Y[:, i] = out``) makes numba compile its
shape check's error message (string formatting and joining) into every caller: ≈ 7 s of CPU time
on an empty cache, for nothing a loop does not do. These loops copy the same values.
"""

from __future__ import annotations

from numba import njit


@njit(inline="always", error_model="numpy")
def copy_into(dst, src):
    """dst[i] = src[i] for every i of src (1-D; dst at least as long)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit(inline="always", error_model="numpy")
def copy_block(dst, j0, src, n_cols):
    """dst[:, j0 + j] = src[:, j] for j < n_cols (2-D, the same number of rows)."""
    for i in range(src.shape[0]):
        for j in range(n_cols):
            dst[i, j0 + j] = src[i, j]
