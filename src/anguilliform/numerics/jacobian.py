"""Jacobians of the compiled right-hand side: forward differences (for the implicit scipy methods)
and a power iteration for the spectral radius (for the Runge–Kutta–Chebyshev stage count)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.rhs import rhs_kernel


@njit(cache=True, error_model="numpy")
def fd_jacobian(t, y, f0, p):
    """Forward-difference Jacobian of rhs_kernel at (t, y), f0 = rhs(t, y); shape (n, n)."""
    n = y.shape[0]
    jac = np.empty((n, n))
    yy = y.copy()
    eps = np.sqrt(np.finfo(np.float64).eps)
    for k in range(n):
        step = eps * max(1.0, abs(y[k]))
        yy[k] = y[k] + step
        fk = rhs_kernel(t, yy, p)
        for i in range(n):
            jac[i, k] = (fk[i] - f0[i]) / step
        yy[k] = y[k]
    return jac


@njit(cache=True, error_model="numpy")
def spectral_radius(t, y, f0, p, v0, iters):
    """Nonlinear power iteration for the spectral radius of the Jacobian at (t, y) (1/s).

    As in Sommeijer, Shampine & Verwer's RKC: iterate v <- (F(y + d v) - F(y)) / d on a small
    perturbation; returns the estimate and the final direction (reused at the next call).
    """
    n = y.shape[0]
    ynrm = np.sqrt(np.sum(y * y))
    v = v0.copy()
    vnrm = np.sqrt(np.sum(v * v))
    dynrm = (ynrm + 1.0) * np.sqrt(np.finfo(np.float64).eps)
    sigma = 0.0
    for _ in range(iters):
        v *= dynrm / vnrm
        fv = rhs_kernel(t, y + v, p)
        dfnrm = 0.0
        for i in range(n):
            v[i] = fv[i] - f0[i]
            dfnrm += v[i] * v[i]
        dfnrm = np.sqrt(dfnrm)
        sigma_new = dfnrm / dynrm
        vnrm = dfnrm
        if vnrm == 0.0:
            break
        if abs(sigma_new - sigma) <= 0.01 * max(sigma, sigma_new):
            sigma = sigma_new
            break
        sigma = sigma_new
    return 1.2 * sigma, v
