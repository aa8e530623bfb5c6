"""Compiled integrators around the compiled right-hand side (no Python in the time-stepping loop).

``dopri5``: the Dormand–Prince 5(4) pair with the same tableau, error norm, step-size control and
4th-order dense output as ``scipy.integrate.RK45`` (Hairer, Nørsett & Wanner, Solving ODEs I, §II.5),
compiled with numba. ``fd_jacobian``: a forward-difference Jacobian for the implicit methods.
Both call ``_kernels.rhs_kernel(t, y, p)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.cpg import cpg_stimulus
from ..model.muscle import _muscle_point
from ..model.rhs import rhs_kernel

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
def dopri5(t0, t1, y0, t_eval, rtol, atol, h0, max_step, max_steps, work, p):
    """Integrate dy/dt = rhs_kernel(t, y, p) from t0 to t1, starting with step h0 (> 0; see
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
                K[s] = rhs_kernel(ts, ys, p)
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


@njit(cache=True, error_model="numpy")
def rkc(t0, t1, y0, t_eval, rtol, atol, h0, max_step, max_steps, work, p):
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
    f = rhs_kernel(t, y, p)
    nfev = 1
    if work[0] > 0.0:
        rho = work[0]
        v = work[2:].copy()
        steps_since_rho = int(work[1])
    else:
        v = f.copy() + 1e-3
        rho, v = spectral_radius(t, y, f, p, v, 20)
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
            rho, v = spectral_radius(t, y, f, p, v, 10)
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
                fj = rhs_kernel(t + h * thjm1, yjm1, p)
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
            f_new = rhs_kernel(t + h, y_new, p)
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


# ---- linearly implicit Rosenbrock-W method with the O(N) chain solve --------------------------
# ROS34PW2 (Rang & Angermann 2005, BIT 45:761, Table 4.3): 4 stages, W-order 3 for *any* matrix T
# in the stage equations, embedded order 2, L-stable, stiffly accurate; coefficients as tabulated
# for PETSc's TSROSWRA34PW2, with its order-3 dense output.
_RW_GAMMA = 0.43586652150845900
_RW_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [0.87173304301691801, 0.0, 0.0, 0.0],
        [0.84457060015369423, -0.11299064236484185, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]
)
_RW_G = np.array(
    [
        [_RW_GAMMA, 0.0, 0.0, 0.0],
        [-0.87173304301691801, _RW_GAMMA, 0.0, 0.0],
        [-0.90338057013044082, 0.054180672388095326, _RW_GAMMA, 0.0],
        [0.24212380706095346, -1.2232505839045147, 0.54526025533510214, _RW_GAMMA],
    ]
)
_RW_B = np.array([0.24212380706095346, -1.2232505839045147, 1.5452602553351020, _RW_GAMMA])
_RW_BHAT = np.array([0.37810903145819369, -0.096042292212423178, 0.5, 0.21793326075422950])
_RW_THETA = np.array(
    [
        [1.0564298455794094, -1.3864882699759573, 0.5721822314575016],
        [2.296429974281067, -8.262611700275677, 4.742931142090097],
        [-1.307599564525376, 7.250979895056055, -4.398120075195578],
        [-1.045260255335102, 2.398120075195581, -0.9169932983520199],
    ]
)
# Transformed variables u_i = sum_j G_ij k_j (Hairer & Wanner II, §IV.7, (7.25)): no product with T
#   (I - h g T) u_i = h g f(t + alpha_i h, y + sum_j AT_ij u_j) + sum_{j<i} CT_ij u_j,
#   y1 = y + sum MT_j u_j, error = sum ET_j u_j, y(t + th h) = y + sum_p th^(p+1) sum_j DT_pj u_j.
_RW_GI = np.linalg.inv(_RW_G)
_RW_AT = _RW_A @ _RW_GI
_RW_CT = -_RW_GAMMA * (_RW_GI - np.diag(np.diag(_RW_GI)))
_RW_MT = _RW_B @ _RW_GI
_RW_ET = (_RW_B - _RW_BHAT) @ _RW_GI
_RW_DT = _RW_THETA.T @ _RW_GI
_RW_ALPHA = _RW_A.sum(axis=1)
_REFRESH = 4  # muscle rows of T recomputed every 4 steps (a W-method needs no exact Jacobian)
STEP_LIMIT = 1_000_000  # default cap on attempted steps per call of :func:`rosw`: the loop ends
TOO_MANY_STEPS = -3


@njit(cache=True, error_model="numpy")
def muscle_partials(t, y, p, coef):
    """Partial derivatives of each muscle's rates at (t, y), by forward differences, into coef
    (5, 2 n_act): dCa'/dCa, dCaf'/dCaf, dP'/dP, dP'/dpsi, dP'/dpsi' (psi: its joint's angle).

    They are the muscle rows of the W-matrix T: the series elastic element makes the stress a stiff
    spring on the joint while the muscle is active ((S 27-35) through (S 36)).
    """
    ms = p.terms.muscles
    n, h, act, stim, mpar, w, L0, scale = (
        p.chain.n, p.chain.h, ms.act, p.stim, ms.mpar, ms.w, ms.L0, ms.scale,
    )  # fmt: skip
    nact = act.shape[0]
    nm = 2 * nact
    base = ms.off
    if p.terms.cpg.on:  # the stimulus is a function of the oscillator phases (docs/cpg.md)
        stim = np.empty(nm)
        off = p.terms.cpg.off
        cpg_stimulus(y[off : off + nact], p.terms.cpg.duty, stim)
    eps = 1e-7
    for k in range(nact):
        j = act[k]
        psi = y[3 + j] - y[2 + j]
        dpsi = y[n + 5 + j] - y[n + 4 + j]
        ch = np.cos(0.5 * psi)
        sh = np.sin(0.5 * psi)
        for side in range(2):
            sg = 1.0 if side == 0 else -1.0  # left: L = h cos + 2 w sin (S 36); right: minus
            arm = -0.5 * h * sh + sg * w[k] * ch
            lx = L0 + scale * L0 * ((h * ch + sg * 2.0 * w[k] * sh) / h - 1.0)
            vx = scale * L0 * arm * dpsi / h
            dl_dpsi = scale * L0 * arm / h
            dv_dpsi = scale * L0 * (-0.25 * h * ch - 0.5 * sg * w[k] * sh) * dpsi / h
            i = side * nact + k
            ca, caf, pp = y[base + i], y[base + nm + i], y[base + 2 * nm + i]
            st = stim[i]
            r0, r1, r2 = _muscle_point(ca, caf, pp, lx, vx, st, mpar)
            dca = eps * max(1.0, abs(ca))
            coef[0, i] = (_muscle_point(ca + dca, caf, pp, lx, vx, st, mpar)[0] - r0) / dca
            dcf = eps * max(1.0, abs(caf))
            coef[1, i] = (_muscle_point(ca, caf + dcf, pp, lx, vx, st, mpar)[1] - r1) / dcf
            dp = eps * max(mpar[12], abs(pp))  # P0
            coef[2, i] = (_muscle_point(ca, caf, pp + dp, lx, vx, st, mpar)[2] - r2) / dp
            dlx = eps * max(1e-3, abs(lx))
            p_l = (_muscle_point(ca, caf, pp, lx + dlx, vx, st, mpar)[2] - r2) / dlx
            dvx = eps * max(1e-3, abs(vx))
            p_v = (_muscle_point(ca, caf, pp, lx, vx + dvx, st, mpar)[2] - r2) / dvx
            coef[3, i] = p_l * dl_dpsi + p_v * dv_dpsi
            coef[4, i] = p_v * dl_dpsi


@njit(cache=True, error_model="numpy")
def _joint_coefficients(p, hg, coef, cj, ej):
    """Per joint: C_j of (M + A^T diag(C) A) w = g (see :func:`chain_solve`); per muscle, ej (4,
    2 n_act): its moment per unit stress e (mom_j = EI_j (psi_j/h - kappa_j), kappa from (S 37)) and
    1/(1 - hg r) for its rates r = dP'/dP, dCa'/dCa, dCaf'/dCaf."""
    n, h, EI, delta, damp_abs, act, gain = (
        p.chain.n, p.chain.h, p.terms.elasticity.EI, p.terms.elasticity.delta, p.terms.elasticity.damp_abs, p.terms.muscles.act, p.terms.muscles.gain,
    )  # fmt: skip
    for j in range(n - 1):
        cj[j] = hg * hg * EI[j] / h
        if not damp_abs:
            cj[j] += hg * delta[j] / h
    nact = act.shape[0]
    for k in range(nact):
        j = act[k]
        for side in range(2):
            i = side * nact + k
            e = EI[j] * gain[0, k] if side == 0 else -EI[j] * gain[1, k]
            ej[0, i] = e
            ej[1, i] = 1.0 / (1.0 - hg * coef[2, i])
            ej[2, i] = 1.0 / (1.0 - hg * coef[0, i])
            ej[3, i] = 1.0 / (1.0 - hg * coef[1, i])
            cj[j] += hg * e * hg * (hg * coef[3, i] + coef[4, i]) * ej[1, i]


@njit(cache=True, error_model="numpy")
def chain_factor(p, phi, hg, coef, cj, ej, ab):
    """Assemble and LU-factor (in place, no pivoting) the matrix of (M(q) + S) w = g, in O(N).

    M(q) is the chain's mass matrix in the reduced coordinates (spec §3) and S = A^T diag(C) A,
    A the joint-angle differences, C_j = hg (hg EI_j + delta_j)/h plus the active muscles' share
    (:func:`_joint_coefficients`), hg = h gamma. Written as the Newton-Euler equations (S 10-12) at
    rest with the link accelerations a_i = (lambda_i - lambda_{i-1})/m_i eliminated; unknowns
    ordered link by link, alpha_i, (lambda_x, lambda_y)_i (joint forces): a band matrix of
    half-bandwidth 3 of the form [[A + S, -B^T], [B, P]] with A + S and P = B_a A_a^{-1} B_a^T
    positive definite, so its symmetric part is positive definite and elimination without pivoting
    is well defined. ab (3N - 2, 7): row r, column r + k - 3 at ab[r, k] (the diagonal of U stored
    as its reciprocal).
    """
    n, h, m, J, damp_abs, delta_link = (
        p.chain.n,
        p.chain.h,
        p.chain.m,
        p.chain.J,
        p.terms.elasticity.damp_abs,
        p.terms.elasticity.delta_link,
    )
    _joint_coefficients(p, hg, coef, cj, ej)
    ab[:, :] = 0.0
    nj = n - 1
    uy1 = 0.5 * h * np.cos(phi[0])
    ux1 = -0.5 * h * np.sin(phi[0])
    rm1 = 1.0 / m[0]
    for i in range(n):
        ux, uy, rm = ux1, uy1, rm1
        if i < nj:
            ux1 = -0.5 * h * np.sin(phi[i + 1])
            uy1 = 0.5 * h * np.cos(phi[i + 1])
            rm1 = 1.0 / m[i + 1]
        r = 3 * i
        dg = J[i]
        if damp_abs:
            dg += hg * delta_link[i] / h
        if i < nj:
            dg += cj[i]
            ab[r, 6] = -cj[i]
            ab[r, 4] = -ux
            ab[r, 5] = -uy
            # joint i: a_i + alpha_i u_i - a_{i+1} + alpha_{i+1} u_{i+1} = 0
            im = rm + rm1
            ab[r + 1, 2] = ux
            ab[r + 1, 3] = im
            ab[r + 1, 5] = ux1
            ab[r + 2, 1] = uy
            ab[r + 2, 3] = im
            ab[r + 2, 4] = uy1
            if i > 0:
                ab[r + 1, 0] = -rm
                ab[r + 2, 0] = -rm
            if i < nj - 1:
                ab[r + 1, 6] = -rm1
                ab[r + 2, 6] = -rm1
        if i > 0:
            dg += cj[i - 1]
            ab[r, 0] = -cj[i - 1]
            ab[r, 1] = -ux
            ab[r, 2] = -uy
        ab[r, 3] = dg
    nu = ab.shape[0]
    for k in range(nu):
        rpiv = 1.0 / ab[k, 3]
        ab[k, 3] = rpiv  # the reciprocal pivot is kept for the back substitution
        for i in range(k + 1, min(k + 4, nu)):
            lik = ab[i, k - i + 3] * rpiv
            ab[i, k - i + 3] = lik
            for jj in range(k + 1, min(k + 4, nu)):
                ab[i, jj - i + 3] -= lik * ab[k, jj - k + 3]


@njit(cache=True, error_model="numpy")
def chain_solve(p, hg, coef, cj, ej, ab, x, b, u):
    """u = (I - hg T)^{-1} b for the W-matrix T of :func:`rosw`, in O(N).

    T: q' = v exactly; v' = -M^{-1}(K q + D v) + M^{-1} A^T (dmom/dP) P (joint stiffness, damping
    (S 13, S 21) and muscle stress (S 37)); the muscle rows of :func:`muscle_partials`.
    Eliminating u_q = b_q + hg u_v and each stress u_P = (b_P + hg (P_psi du_q + P_psi' du_v)) /
    (1 - hg P_P) leaves (M + S) w = g for w = u_v - b_v, with g a generalised force on the link
    angles (torques of joint moments, (S 12-14)); ab from :func:`chain_factor`, x (3N - 2,) workspace.
    """
    n, h, EI, damp_abs, delta_link, act = (
        p.chain.n,
        p.chain.h,
        p.terms.elasticity.EI,
        p.terms.elasticity.damp_abs,
        p.terms.elasticity.delta_link,
        p.terms.muscles.act,
    )
    nq = n + 2
    nu = ab.shape[0]
    nact = act.shape[0]
    nm = 2 * nact
    base = p.terms.muscles.off
    x[:] = 0.0
    hgh = hg / h
    for j in range(n - 1):
        mom = hgh * EI[j] * (b[3 + j] - b[2 + j]) + cj[j] * (b[nq + 3 + j] - b[nq + 2 + j])
        x[3 * j] += mom
        x[3 * j + 3] -= mom
    for k in range(nact):
        j = act[k]
        dq = b[3 + j] - b[2 + j]
        mom = 0.0
        for side in range(2):
            i = side * nact + k
            mom += hg * ej[0, i] * (b[base + 2 * nm + i] + hg * coef[3, i] * dq) * ej[1, i]
        x[3 * j] += mom
        x[3 * j + 3] -= mom
    if damp_abs:
        for i in range(n):
            x[3 * i] -= hgh * delta_link[i] * b[nq + 2 + i]
    for k in range(nu):
        xk = x[k]
        for i in range(k + 1, min(k + 4, nu)):
            x[i] -= ab[i, k - i + 3] * xk
    for k in range(nu - 1, -1, -1):
        acc = x[k]
        for jj in range(k + 1, min(k + 4, nu)):
            acc -= ab[k, jj - k + 3] * x[jj]
        x[k] = acc * ab[k, 3]
    u[:] = b
    m0 = p.chain.m[0]
    u[nq] += x[1] / m0  # head link: m_1 a_1 = lambda_1 (S 10-11, S 14)
    u[nq + 1] += x[2] / m0
    for i in range(n):
        u[nq + 2 + i] += x[3 * i]
    for i in range(nq):
        u[i] = b[i] + hg * u[nq + i]
    for k in range(nact):
        j = act[k]
        dq = u[3 + j] - u[2 + j]
        dv = u[nq + 3 + j] - u[nq + 2 + j]
        for side in range(2):
            i = side * nact + k
            ip = base + 2 * nm + i
            u[ip] = (b[ip] + hg * (coef[3, i] * dq + coef[4, i] * dv)) * ej[1, i]
            u[base + i] = b[base + i] * ej[2, i]
            u[base + nm + i] = b[base + nm + i] * ej[3, i]


@njit(cache=True, error_model="numpy")
def rosw(t0, t1, y0, t_eval, rtol, atol, h0, max_step, p, max_steps=STEP_LIMIT):
    """Linearly implicit Rosenbrock-W method ROS34PW2 with the stiff linear part of the chain
    implicit: T = [[0, I], [-M(q_n)^{-1} K, -M(q_n)^{-1} D]] (joint stiffness and Kelvin-Voigt
    damping mapped through the mass matrix at the step's start), zero for the CPG states.

    Being a W-method it keeps order 3 although T is not the exact Jacobian (fluid and centripetal
    terms, the variation of M(q), calcium -> stress coupling are explicit). Each stage is one rhs
    call and one O(N) banded solve (:func:`chain_factor`, :func:`chain_solve`), one factorisation
    per step attempt. With muscles, T also holds each muscle's own rates and the stress's coupling
    to its joint (:func:`muscle_partials`, refreshed every ``_REFRESH`` steps), folded into the
    same banded system.
    Returns (Y, y(t1), h_last, nfev, status, t_fail), the form dopri5 had before its chunked
    resume; status -3 (TOO_MANY_STEPS) after ``max_steps`` attempted steps in one call.
    """
    n_s = y0.shape[0]
    n = p.chain.n
    nm = 2 * p.terms.muscles.act.shape[0]  # muscles, left and right
    muscles = p.terms.muscles.on
    nu = 3 * n - 2
    ab = np.empty((nu, 7))
    xw = np.empty(nu)
    coef = np.zeros((5, nm))
    cj = np.empty(n - 1)
    ej = np.zeros((4, nm))
    since = 0  # steps since the muscle partials were computed
    U = np.empty((4, n_s))
    Y = np.empty((n_s, t_eval.shape[0]))
    y = y0.copy()
    ys = np.empty(n_s)
    bs = np.empty(n_s)
    y_new = np.empty(n_s)
    err = np.empty(n_s)
    t = t0
    h = h0
    h_last = h
    nfev = 0
    i_eval = 0
    attempts = 0
    f0 = rhs_kernel(t, y, p)
    nfev += 1
    phi = y[2 : n + 2]
    while t < t1:
        h = min(h, max_step)
        if t + h >= t1 or t1 - (t + h) < 1e-12 * max(1.0, abs(t1)):
            h = t1 - t
        rejected = False
        while True:
            attempts += 1
            if attempts > max_steps:
                return Y, y, h_last, nfev, TOO_MANY_STEPS, t
            hg = h * _RW_GAMMA
            if muscles and not rejected and since % _REFRESH == 0:
                muscle_partials(t, y, p, coef)
            chain_factor(p, phi, hg, coef, cj, ej, ab)
            for s in range(4):
                if s == 0:
                    f = f0
                else:
                    for i in range(n_s):
                        acc = y[i]
                        for j in range(s):
                            acc += _RW_AT[s, j] * U[j, i]
                        ys[i] = acc
                    f = rhs_kernel(t + _RW_ALPHA[s] * h, ys, p)
                    nfev += 1
                for i in range(n_s):
                    acc = hg * f[i]
                    for j in range(s):
                        acc += _RW_CT[s, j] * U[j, i]
                    bs[i] = acc
                chain_solve(p, hg, coef, cj, ej, ab, xw, bs, U[s])
            for i in range(n_s):
                a1 = y[i]
                a2 = 0.0
                for j in range(4):
                    a1 += _RW_MT[j] * U[j, i]
                    a2 += _RW_ET[j] * U[j, i]
                y_new[i] = a1
                err[i] = a2
            en = _rms(err, y, y_new, rtol, atol)
            if not np.isfinite(en):
                if h < 1e-12 * max(1.0, abs(t)):
                    return Y, y, h_last, nfev, NON_FINITE, t
                h *= 0.2
                rejected = True
                continue
            if en <= 1.0:
                break
            h *= max(0.2, 0.9 * en ** (-1.0 / 3.0))
            rejected = True
            if h < 1e-14 * max(1.0, abs(t)):
                return Y, y, h_last, nfev, STEP_TOO_SMALL, t
        t_new = t + h if t + h < t1 else t1
        while i_eval < t_eval.shape[0] and t_eval[i_eval] <= t_new + 1e-14:
            th = (t_eval[i_eval] - t) / h
            th1, th2, th3 = th, th * th, th * th * th
            for i in range(n_s):
                acc = y[i]
                for j in range(4):
                    acc += (th1 * _RW_DT[0, j] + th2 * _RW_DT[1, j] + th3 * _RW_DT[2, j]) * U[j, i]
                Y[i, i_eval] = acc
            i_eval += 1
        h_last = h
        t = t_new
        y[:] = y_new
        since += 1
        if t < t1:
            f0 = rhs_kernel(t, y, p)
            nfev += 1
        factor = 5.0 if en == 0.0 else min(5.0, 0.9 * en ** (-1.0 / 3.0))
        if rejected:
            factor = min(1.0, factor)
        h *= factor
    return Y, y, h_last, nfev, OK, t
