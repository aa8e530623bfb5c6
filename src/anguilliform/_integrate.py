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

# Status of a call of dopri5/rkc. BUDGET: max_steps attempts made before t1; the caller may resume
# from (t, y) with h_next (and the same ``work`` array), which continues the same step sequence.
OK, BUDGET, NON_FINITE, STEP_TOO_SMALL = 0, 1, -1, -2
_RKC_HRHO_MAX = 1e8  # 1.54 h rho bound: s = 1 + sqrt(1 + 1.54 h rho) <= 10^4 stages


@njit(cache=True)
def _rms(err, y, y_new, rtol, atol):
    acc = 0.0
    for i in range(err.shape[0]):
        sc = atol[i] + rtol * max(abs(y[i]), abs(y_new[i]))
        acc += (err[i] / sc) ** 2
    return np.sqrt(acc / err.shape[0])


@njit(cache=True, error_model="numpy")
def dopri5(t0, t1, y0, t_eval, rtol, atol, h0, max_step, max_steps, work, args):
    """Integrate dy/dt = rhs_kernel(t, y, *args) from t0 to t1, starting with step h0 (> 0; see
    :func:`initial_step`), making at most ``max_steps`` step attempts (accepted or rejected), so
    that no call can run forever. ``work`` is unused (the same signature as :func:`rkc`).

    Returns (Y (n, len(t_eval)), n_eval, y, t, h_last, h_next, nfev, n_steps, status): the first
    n_eval columns of Y hold y at t_eval[:n_eval] ⊂ (t0, t], y the state at t (t1 unless stopped),
    h_last the last accepted step, h_next the proposed next step. status: 0 ok, 1 step budget
    used up (resume from (t, y) with h_next: the same steps follow), -1 non-finite error estimate
    at the smallest step (or a non-finite step), -2 step too small.
    The right-hand side is called from one place only (stage loop, FSAL), which keeps the compiled
    code, and the compile time, small.
    """
    n = y0.shape[0]
    K = np.empty((7, n))
    Y = np.empty((n, t_eval.shape[0]))
    y = y0.copy()
    t = t0
    nfev = 0
    h = h0
    h_last = h
    i_eval = 0
    y_new = np.empty(n)
    ys = np.empty(n)
    err = np.empty(n)
    first = 0  # stage 0 (f at the start) is evaluated once, then carried over (FSAL)
    n_steps = 0
    while t < t1:
        if n_steps >= max_steps:
            return Y, i_eval, y, t, h_last, h, nfev, n_steps, BUDGET
        h = min(h, max_step)
        if not (h > 0.0 and h < np.inf):  # a NaN step would never shrink below the limits
            return Y, i_eval, y, t, h_last, h, nfev, n_steps, NON_FINITE
        if t + h >= t1 or t1 - (t + h) < 1e-12 * max(1.0, abs(t1)):
            h = t1 - t
        rejected = False
        while True:
            n_steps += 1
            for s in range(first, 7):
                if s == 0:
                    ys[:] = y
                    ts = t
                elif s < 6:
                    for i in range(n):
                        acc = 0.0
                        for j in range(s):
                            acc += _A[s, j] * K[j, i]
                        ys[i] = y[i] + h * acc
                    ts = t + _C[s] * h
                else:
                    for i in range(n):
                        acc = 0.0
                        for j in range(6):
                            acc += _B[j] * K[j, i]
                        ys[i] = y[i] + h * acc
                    y_new[:] = ys
                    ts = t + h
                K[s] = rhs_kernel(ts, ys, *args)
                nfev += 1
            first = 1
            for i in range(n):
                acc = 0.0
                for j in range(7):
                    acc += _E[j] * K[j, i]
                err[i] = h * acc
            en = _rms(err, y, y_new, rtol, atol)
            if not np.isfinite(en):
                if h < 1e-12 * max(1.0, abs(t)):
                    return Y, i_eval, y, t, h_last, h, nfev, n_steps, NON_FINITE
                h *= 0.2
                rejected = True
                continue
            if en < 1.0:
                break
            h *= max(0.2, 0.9 * en ** (-0.2))
            rejected = True
            if h < 1e-14 * max(1.0, abs(t)):
                return Y, i_eval, y, t, h_last, h, nfev, n_steps, STEP_TOO_SMALL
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
        K[0] = K[6]
        factor = 10.0 if en == 0.0 else min(10.0, 0.9 * en ** (-0.2))
        if rejected:
            factor = min(1.0, factor)
        h *= factor
    return Y, i_eval, y, t, h_last, h, nfev, n_steps, OK


def initial_step(fun, t0: float, y0: np.ndarray, rtol: float, atol: np.ndarray) -> float:
    """Hairer's starting step for an order-4 method (as scipy's ``select_initial_step``)."""
    f0 = fun(t0, y0)
    sc = atol + np.abs(y0) * rtol
    d0 = np.sqrt(np.mean((y0 / sc) ** 2))
    d1 = np.sqrt(np.mean((f0 / sc) ** 2))
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    f1 = fun(t0 + h0, y0 + h0 * f0)
    d2 = np.sqrt(np.mean(((f1 - f0) / sc) ** 2)) / h0
    h1 = max(1e-6, h0 * 1e-3) if max(d1, d2) <= 1e-15 else (0.01 / max(d1, d2)) ** (1 / 5)
    return float(min(100 * h0, h1))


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


@njit(cache=True, error_model="numpy")
def spectral_radius(t, y, f0, args, v0, iters):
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
        fv = rhs_kernel(t, y + v, *args)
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


@njit(cache=True, error_model="numpy")
def rkc(t0, t1, y0, t_eval, rtol, atol, h0, max_step, max_steps, work, args):
    """Second-order Runge–Kutta–Chebyshev method (Sommeijer, Shampine & Verwer 1997, J Comput
    Appl Math 88:315) for problems whose stiff eigenvalues lie near the negative real axis, such
    as the Kelvin–Voigt damping of the bending modes (overdamped above ω = 2 EI/δ).

    Stages s = 1 + sqrt(1 + 1.54 h ρ) with ρ from :func:`spectral_radius` (every 25 steps);
    damping ε = 2/13; local error estimate 0.8 (y_n − y_{n+1}) + 0.4 h (F_n + F_{n+1}).
    Output at t_eval by cubic Hermite interpolation. Same arguments and returns as
    :func:`dopri5`; ``work`` (n + 2,) carries ρ, the steps since its estimate and the power
    iteration's direction between calls (ρ = 0 on the first call: estimated here), so that a
    resumed call continues the same step sequence.
    """
    n = y0.shape[0]
    Y = np.empty((n, t_eval.shape[0]))
    y = y0.copy()
    t = t0
    f = rhs_kernel(t, y, *args)
    nfev = 1
    if work[0] > 0.0:
        rho = work[0]
        v = work[2:].copy()
        steps_since_rho = int(work[1])
    else:
        v = f.copy() + 1e-3
        rho, v = spectral_radius(t, y, f, args, v, 20)
        nfev += 20
        steps_since_rho = 0
    h = h0
    if h <= 0.0:
        h = min(max_step, 0.1 / max(rho, 1.0) * 10.0, 1e-3)
    i_eval = 0
    n_steps = 0
    yjm1 = np.empty(n)
    yjm2 = np.empty(n)
    yj = np.empty(n)
    h_last = h
    status = OK
    while t < t1:
        if n_steps >= max_steps:
            status = BUDGET
            break
        if steps_since_rho >= 25:
            rho, v = spectral_radius(t, y, f, args, v, 10)
            nfev += 10
            steps_since_rho = 0
        h = min(h, max_step)
        if not (h > 0.0 and h < np.inf and np.isfinite(rho)):
            status = NON_FINITE
            break
        if t + h >= t1 or t1 - (t + h) < 1e-12 * max(1.0, abs(t1)):
            h = t1 - t
        failed = False
        while True:
            n_steps += 1
            if 1.54 * h * rho > _RKC_HRHO_MAX:  # at most ~10^4 stages: shorten the step instead
                h = _RKC_HRHO_MAX / (1.54 * rho)
            s = 1 + int(np.sqrt(1.0 + 1.54 * h * rho))
            s = max(s, 2)
            # Chebyshev coefficients (RKC, eps = 2/13)
            w0 = 1.0 + 2.0 / (13.0 * s * s)
            temp1 = w0 * w0 - 1.0
            temp2 = np.sqrt(temp1)
            arg = s * np.log(w0 + temp2)
            w1 = np.sinh(arg) * temp1 / (np.cosh(arg) * s * temp2 - w0 * np.sinh(arg))
            bjm1 = 1.0 / (2.0 * w0) ** 2
            bjm2 = bjm1
            # stage 1
            mus = w1 * bjm1
            for i in range(n):
                yjm2[i] = y[i]
                yjm1[i] = y[i] + h * mus * f[i]
            thjm2 = 0.0
            thjm1 = mus
            zjm1 = w0
            zjm2 = 1.0
            dzjm1 = 1.0
            dzjm2 = 0.0
            d2zjm1 = 0.0
            d2zjm2 = 0.0
            for _j in range(2, s + 1):
                zj = 2.0 * w0 * zjm1 - zjm2
                dzj = 2.0 * w0 * dzjm1 - dzjm2 + 2.0 * zjm1
                d2zj = 2.0 * w0 * d2zjm1 - d2zjm2 + 4.0 * dzjm1
                bj = d2zj / (dzj * dzj)
                ajm1 = 1.0 - zjm1 * bjm1
                mu = 2.0 * w0 * bj / bjm1
                nu = -bj / bjm2
                mus = mu * w1 / w0
                fj = rhs_kernel(t + h * thjm1, yjm1, *args)
                for i in range(n):
                    yj[i] = (
                        (1.0 - mu - nu) * y[i]
                        + mus * h * (fj[i] - ajm1 * f[i])
                        + mu * yjm1[i]
                        + nu * yjm2[i]
                    )
                thj = mu * thjm1 + nu * thjm2 + mus * (1.0 - ajm1)
                # shift
                for i in range(n):
                    yjm2[i] = yjm1[i]
                    yjm1[i] = yj[i]
                thjm2, thjm1 = thjm1, thj
                bjm2, bjm1 = bjm1, bj
                zjm2, zjm1 = zjm1, zj
                dzjm2, dzjm1 = dzjm1, dzj
                d2zjm2, d2zjm1 = d2zjm1, d2zj
            nfev += s - 1
            y_new = yjm1.copy()
            f_new = rhs_kernel(t + h, y_new, *args)
            nfev += 1
            acc = 0.0
            for i in range(n):
                e = 0.8 * (y[i] - y_new[i]) + 0.4 * h * (f[i] + f_new[i])
                sc = atol[i] + rtol * max(abs(y[i]), abs(y_new[i]))
                acc += (e / sc) ** 2
            err = np.sqrt(acc / n)
            if not np.isfinite(err):
                if h < 1e-12 * max(1.0, abs(t)):
                    status = NON_FINITE
                    failed = True
                    break
                h *= 0.1
                continue
            if err <= 1.0:
                break
            h *= max(0.1, 0.8 / err ** (1.0 / 3.0))
            if h < 1e-14 * max(1.0, abs(t)):
                status = STEP_TOO_SMALL
                failed = True
                break
        if failed:
            break
        t_new = t + h if t + h < t1 else t1
        while i_eval < t_eval.shape[0] and t_eval[i_eval] <= t_new + 1e-14:
            th = (t_eval[i_eval] - t) / h
            h00 = (1 + 2 * th) * (1 - th) ** 2
            h10 = th * (1 - th) ** 2
            h01 = th * th * (3 - 2 * th)
            h11 = th * th * (th - 1)
            for i in range(n):
                Y[i, i_eval] = h00 * y[i] + h10 * h * f[i] + h01 * y_new[i] + h11 * h * f_new[i]
            i_eval += 1
        h_last = h
        t = t_new
        y[:] = y_new
        f = f_new
        steps_since_rho += 1
        # step-size proposal of RKC (with the previous error)
        fac = 0.8 * (1.0 / max(err, 1e-10)) ** (1.0 / 3.0)
        h *= min(10.0, max(0.1, fac))
    work[0] = rho
    work[1] = steps_since_rho
    work[2:] = v
    return Y, i_eval, y, t, h_last, h, nfev, n_steps, status
