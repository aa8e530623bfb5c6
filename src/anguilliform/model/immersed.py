"""The chain's outline in the flow's grid (``fluid.model = "navier_stokes"``): each link i a
rectangle of length h (along its tangent t_i) and half-width b_i (the spec's taper at the link's
midpoint, (S 1)), moving rigidly with its midpoint velocity v_i and angular velocity omega_i.

A cell's solid fraction is eps = clip(1/2 - d/dx, 0, 1), d the signed distance of its centre to
the outline (a linear ramp one cell wide); where links overlap (at bent joints) the larger eps
wins and that link owns the cell. Its velocity is the owner's rigid motion v_i + omega_i x
(r - r_i), the flow's boundary condition. Grids are the flow's (nx + 2, ny + 2) with ghosts, cell
centres at x0 + (i - 1/2) dx, (j - 1/2) dx (m).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Outline", "link_loads", "outline", "tube_outline"]


class Outline(NamedTuple):
    eps: np.ndarray  # (nx + 2, ny + 2) solid fraction (-)
    owner: np.ndarray  # (nx + 2, ny + 2) owning link, -1 outside the body
    u: np.ndarray  # (nx + 2, ny + 2, 2) body velocity (m/s), zero outside
    rx: np.ndarray  # (nx + 2, ny + 2) x - x_owner (m)
    ry: np.ndarray  # (nx + 2, ny + 2) y - y_owner (m)


def outline(
    shape: tuple[int, int], x0: float, dx: float, xm: np.ndarray, ym: np.ndarray,
    phi: np.ndarray, vx: np.ndarray, vy: np.ndarray, om: np.ndarray, h: float, b: np.ndarray,
) -> Outline:  # fmt: skip
    """The outline of links with midpoints (xm, ym) (N,) m, angles phi (N,) rad, velocities
    (vx, vy) m/s and om rad/s, length h (m), half-widths b (N,) m, on the grid ``shape`` with the
    first cell's centre at (x0 - dx/2, -dx/2) (ghost cell), cell size dx (m)."""
    nx2, ny2 = shape
    eps = np.zeros(shape)
    owner = np.full(shape, -1, dtype=np.int64)
    u = np.zeros((*shape, 2))
    rx = np.zeros(shape)
    ry = np.zeros(shape)
    for i in range(xm.shape[0]):
        c, s = np.cos(phi[i]), np.sin(phi[i])
        ex = 0.5 * h * abs(c) + b[i] * abs(s) + 2 * dx  # bounding box half-extents
        ey = 0.5 * h * abs(s) + b[i] * abs(c) + 2 * dx
        i0 = max(int(np.floor((xm[i] - ex - x0) / dx + 0.5)), 0)
        i1 = min(int(np.ceil((xm[i] + ex - x0) / dx + 0.5)) + 1, nx2)
        j0 = max(int(np.floor((ym[i] - ey) / dx + 0.5)), 0)
        j1 = min(int(np.ceil((ym[i] + ey) / dx + 0.5)) + 1, ny2)
        if i1 <= i0 or j1 <= j0:
            continue
        X = (x0 + (np.arange(i0, i1) - 0.5) * dx)[:, None] - xm[i]
        Y = ((np.arange(j0, j1) - 0.5) * dx)[None, :] - ym[i]
        xi = c * X + s * Y
        eta = -s * X + c * Y
        qx, qy = np.abs(xi) - 0.5 * h, np.abs(eta) - b[i]
        d = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0)
        e = np.clip(0.5 - d / dx, 0.0, 1.0)
        box = (slice(i0, i1), slice(j0, j1))
        take = e > eps[box]
        eps[box] = np.where(take, e, eps[box])
        owner[box] = np.where(take, i, owner[box])
        u[(*box, 0)] = np.where(take, vx[i] - om[i] * Y, u[(*box, 0)])
        u[(*box, 1)] = np.where(take, vy[i] + om[i] * X, u[(*box, 1)])
        rx[box] = np.where(take, X, rx[box])
        ry[box] = np.where(take, Y, ry[box])
    return Outline(eps, owner, u, rx, ry)


def link_loads(o: Outline, force: np.ndarray, n: int) -> tuple[np.ndarray, ...]:
    """Per link the sums over its cells of ``force`` (nx + 2, ny + 2, 2) and of its moment about
    the link's midpoint: (fx, fy, torque), each (n,), in the units of ``force`` (times m)."""
    k = o.owner.ravel()
    inside = k >= 0
    k = k[inside]
    fx = force[..., 0].ravel()[inside]
    fy = force[..., 1].ravel()[inside]
    tq = o.rx.ravel()[inside] * fy - o.ry.ravel()[inside] * fx
    return (np.bincount(k, fx, n), np.bincount(k, fy, n), np.bincount(k, tq, n))


def tube_outline(
    shape: tuple[int, int], x0: float, dx: float, px: np.ndarray, py: np.ndarray,
    ux: np.ndarray, uy: np.ndarray, om: np.ndarray, b: np.ndarray,
) -> Outline:  # fmt: skip
    """The outline of a body given by a dense midline: points (px, py) (M,) m, ordered head to
    tail and spaced well below dx, each with velocity (ux, uy) (M,) m/s, cross-section angular
    velocity om (M,) rad/s and half-width b (M,) m. A cell is owned by its nearest midline point
    p (KD-tree), d = |r - p| - b(p) its signed distance, eps and the cell velocity
    u(p) + om(p) x (r - p) as in :func:`outline`. Same grid convention as :func:`outline`."""
    from scipy.spatial import cKDTree

    eps = np.zeros(shape)
    owner = np.full(shape, -1, dtype=np.int64)
    u = np.zeros((*shape, 2))
    rx = np.zeros(shape)
    ry = np.zeros(shape)
    pad = float(b.max()) + 2 * dx
    i0 = max(int(np.floor((px.min() - pad - x0) / dx + 0.5)), 0)
    i1 = min(int(np.ceil((px.max() + pad - x0) / dx + 0.5)) + 1, shape[0])
    j0 = max(int(np.floor((py.min() - pad) / dx + 0.5)), 0)
    j1 = min(int(np.ceil((py.max() + pad) / dx + 0.5)) + 1, shape[1])
    if i1 <= i0 or j1 <= j0:
        return Outline(eps, owner, u, rx, ry)
    X, Y = np.meshgrid(
        x0 + (np.arange(i0, i1) - 0.5) * dx, (np.arange(j0, j1) - 0.5) * dx, indexing="ij"
    )
    dist, k = cKDTree(np.column_stack([px, py])).query(np.column_stack([X.ravel(), Y.ravel()]))
    k = k.reshape(X.shape)
    e = np.clip(0.5 - (dist.reshape(X.shape) - b[k]) / dx, 0.0, 1.0)
    inside = e > 0
    box = (slice(i0, i1), slice(j0, j1))
    dxp, dyp = X - px[k], Y - py[k]
    eps[box] = e
    owner[box] = np.where(inside, k, -1)
    u[(*box, 0)] = np.where(inside, ux[k] - om[k] * dyp, 0.0)
    u[(*box, 1)] = np.where(inside, uy[k] + om[k] * dxp, 0.0)
    rx[box] = np.where(inside, dxp, 0.0)
    ry[box] = np.where(inside, dyp, 0.0)
    return Outline(eps, owner, u, rx, ry)
