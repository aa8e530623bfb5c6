"""Compiled integrators around the compiled right-hand side (no Python in the time-stepping loop).

``dopri5``: the Dormand–Prince 5(4) pair with the same tableau, error norm, step-size control and
4th-order dense output as ``scipy.integrate.RK45`` (Hairer, Nørsett & Wanner, Solving ODEs I, §II.5),
compiled with numba. ``fd_jacobian``: a forward-difference Jacobian for the implicit methods.
Both call ``_kernels.rhs_kernel(t, y, *args)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernels import rhs_kernel

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array(
    [
        [0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)

OK, NON_FINITE, STEP_TOO_SMALL = 0, -1, -2


@njit(cache=True)
def _rms(err, y, y_new, rtol, atol):
    acc = 0.0
    for i in range(err.shape[0]):
        sc = atol[i] + rtol * max(abs(y[i]), abs(y_new[i]))
        acc += (err[i] / sc) ** 2
    return np.sqrt(acc / err.shape[0])


@njit(cache=True)
def _initial_step(t0, y0, f0, rtol, atol, args):
    """Hairer's starting step (as scipy's select_initial_step, order 4)."""
    n = y0.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol[i] + abs(y0[i]) * rtol
        d0 += (y0[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    y1 = y0 + h0 * f0
    f1 = rhs_kernel(t0 + h0, y1, *args)
    d2 = 0.0
    for i in range(n):
        sc = atol[i] + abs(y0[i]) * rtol
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / 5)
    return min(100 * h0, h1)


@njit(cache=True, error_model="numpy")
def dopri5(t0, t1, y0, t_eval, rtol, atol, h0, max_step, args):
    """Integrate dy/dt = rhs_kernel(t, y, *args) from t0 to t1.

    Returns (Y (n, len(t_eval)) at t_eval ⊂ (t0, t1], y(t1), the last accepted step, nfev, status,
    t_fail). status: 0 ok, -1 non-finite error estimate at the smallest step, -2 step too small.
    """
    n = y0.shape[0]
    K = np.empty((7, n))
    Y = np.empty((n, t_eval.shape[0]))
    y = y0.copy()
    t = t0
    f = rhs_kernel(t, y, *args)
    nfev = 1
    h = h0
    if h <= 0.0:
        h = _initial_step(t0, y0, f, rtol, atol, args)
        nfev += 1
    h_last = h
    i_eval = 0
    y_new = np.empty(n)
    ys = np.empty(n)
    err = np.empty(n)
    while t < t1:
        h = min(h, max_step)
        if t + h >= t1 or t1 - (t + h) < 1e-12 * max(1.0, abs(t1)):
            h = t1 - t
        rejected = False
        while True:
            K[0] = f
            for s in range(1, 6):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += _A[s, j] * K[j, i]
                    ys[i] = y[i] + h * acc
                K[s] = rhs_kernel(t + _C[s] * h, ys, *args)
            for i in range(n):
                acc = 0.0
                for j in range(6):
                    acc += _B[j] * K[j, i]
                y_new[i] = y[i] + h * acc
            f_new = rhs_kernel(t + h, y_new, *args)
            nfev += 6
            K[6] = f_new
            for i in range(n):
                acc = 0.0
                for j in range(7):
                    acc += _E[j] * K[j, i]
                err[i] = h * acc
            en = _rms(err, y, y_new, rtol, atol)
            if not np.isfinite(en):
                if h < 1e-12 * max(1.0, abs(t)):
                    return Y, y, h_last, nfev, NON_FINITE, t
                h *= 0.2
                rejected = True
                continue
            if en < 1.0:
                break
            h *= max(0.2, 0.9 * en ** (-0.2))
            rejected = True
            if h < 1e-14 * max(1.0, abs(t)):
                return Y, y, h_last, nfev, STEP_TOO_SMALL, t
        # dense output for the requested times in (t, t + h]
        t_new = t + h if t + h < t1 else t1
        while i_eval < t_eval.shape[0] and t_eval[i_eval] <= t_new + 1e-14:
            th = (t_eval[i_eval] - t) / h
            out = y.copy()
            for j in range(7):
                cj = th * (_P[j, 0] + th * (_P[j, 1] + th * (_P[j, 2] + th * _P[j, 3])))
                if cj != 0.0:
                    out += h * cj * K[j]
            Y[:, i_eval] = out
            i_eval += 1
        h_last = h
        t = t_new
        y[:] = y_new
        f = f_new
        factor = 10.0 if en == 0.0 else min(10.0, 0.9 * en ** (-0.2))
        if rejected:
            factor = min(1.0, factor)
        h *= factor
    return Y, y, h_last, nfev, OK, t


@njit(cache=True)
def fd_jacobian(t, y, f0, args):
    """Forward-difference Jacobian of rhs_kernel at (t, y), f0 = rhs(t, y); shape (n, n)."""
    n = y.shape[0]
    jac = np.empty((n, n))
    yy = y.copy()
    eps = np.sqrt(np.finfo(np.float64).eps)
    for k in range(n):
        step = eps * max(1.0, abs(y[k]))
        yy[k] = y[k] + step
        fk = rhs_kernel(t, yy, *args)
        for i in range(n):
            jac[i, k] = (fk[i] - f0[i]) / step
        yy[k] = y[k]
    return jac
