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


@njit(cache=True, error_model="numpy")
def dopri5(t0, t1, y0, t_eval, rtol, atol, h0, max_step, args):
    """Integrate dy/dt = rhs_kernel(t, y, *args) from t0 to t1, starting with step h0 (> 0; see
    :func:`initial_step`).

    Returns (Y (n, len(t_eval)) at t_eval ⊂ (t0, t1], y(t1), the last accepted step, nfev, status,
    t_fail). status: 0 ok, -1 non-finite error estimate at the smallest step, -2 step too small.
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
    while t < t1:
        h = min(h, max_step)
        if t + h >= t1 or t1 - (t + h) < 1e-12 * max(1.0, abs(t1)):
            h = t1 - t
        rejected = False
        while True:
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
        K[0] = K[6]
        factor = 10.0 if en == 0.0 else min(10.0, 0.9 * en ** (-0.2))
        if rejected:
            factor = min(1.0, factor)
        h *= factor
    return Y, y, h_last, nfev, OK, t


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
def rkc(t0, t1, y0, t_eval, rtol, atol, h0, max_step, args):
    """Second-order Runge–Kutta–Chebyshev method (Sommeijer, Shampine & Verwer 1997, J Comput
    Appl Math 88:315) for problems whose stiff eigenvalues lie near the negative real axis, such
    as the Kelvin–Voigt damping of the bending modes (overdamped above ω = 2 EI/δ).

    Stages s = 1 + sqrt(1 + 1.54 h ρ) with ρ from :func:`spectral_radius` (every 25 steps);
    damping ε = 2/13; local error estimate 0.8 (y_n − y_{n+1}) + 0.4 h (F_n + F_{n+1}).
    Output at t_eval by cubic Hermite interpolation. Same returns as :func:`dopri5`.
    """
    n = y0.shape[0]
    Y = np.empty((n, t_eval.shape[0]))
    y = y0.copy()
    t = t0
    f = rhs_kernel(t, y, *args)
    nfev = 1
    v = f.copy() + 1e-3
    rho, v = spectral_radius(t, y, f, args, v, 20)
    nfev += 20
    h = h0
    if h <= 0.0:
        h = min(max_step, 0.1 / max(rho, 1.0) * 10.0, 1e-3)
    i_eval = 0
    steps_since_rho = 0
    yjm1 = np.empty(n)
    yjm2 = np.empty(n)
    yj = np.empty(n)
    h_last = h
    while t < t1:
        if steps_since_rho >= 25:
            rho, v = spectral_radius(t, y, f, args, v, 10)
            nfev += 10
            steps_since_rho = 0
        h = min(h, max_step)
        if t + h >= t1 or t1 - (t + h) < 1e-12 * max(1.0, abs(t1)):
            h = t1 - t
        while True:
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
                    return Y, y, h_last, nfev, NON_FINITE, t
                h *= 0.1
                continue
            if err <= 1.0:
                break
            h *= max(0.1, 0.8 / err ** (1.0 / 3.0))
            if h < 1e-14 * max(1.0, abs(t)):
                return Y, y, h_last, nfev, STEP_TOO_SMALL, t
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
    return Y, y, h_last, nfev, OK, t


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
STEP_LIMIT = 1_000_000  # attempted steps per call of :func:`rosw`, so the loop always ends
TOO_MANY_STEPS = -3
_KL = 5  # lower = upper bandwidth of the chain matrix in the interleaved ordering


@njit(cache=True)
def chain_factor(n, h, m, J, EI, delta, damp_abs, delta_link, phi, hg, ab):
    """Assemble and LU-factor (in place, no pivoting) the matrix of (M(q) + S) w = g, in O(N).

    M(q) is the chain's mass matrix in the reduced coordinates (spec §3), S = hg D + hg² K the
    joints' damping and stiffness (S 13, S 21) scaled by hg = h γ. The system is written as the
    Newton-Euler equations (S 10-12) at rest with unknowns ordered link by link,
    (a_x, a_y, alpha)_i, (lambda_x, lambda_y)_i (joint forces): a band matrix of half-bandwidth 5
    of the saddle-point form [[A, -C^T], [C, 0]] with A symmetric positive definite, whose leading
    principal minors are all nonsingular, so elimination without pivoting is well defined.
    ab (5N - 2, 11): row r, column r + k - 5 stored at ab[r, k].
    """
    ab[:, :] = 0.0
    nj = n - 1
    for i in range(n):
        ux = -0.5 * h * np.sin(phi[i])
        uy = 0.5 * h * np.cos(phi[i])
        r = 5 * i
        ab[r, 5] = m[i]
        ab[r + 1, 5] = m[i]
        dg = J[i]
        if damp_abs:
            dg += hg * delta_link[i] / h
        if i < nj:
            ab[r, 8] = -1.0
            ab[r + 1, 8] = -1.0
            cj = hg * hg * EI[i] / h if damp_abs else (hg * delta[i] + hg * hg * EI[i]) / h
            dg += cj
            ab[r + 2, 10] = -cj
            ab[r + 2, 6] = -ux
            ab[r + 2, 7] = -uy
            # joint i: a_i + alpha_i u_i = a_{i+1} - alpha_{i+1} u_{i+1}
            ab[r + 3, 2] = 1.0
            ab[r + 3, 4] = ux
            ab[r + 3, 7] = -1.0
            ab[r + 4, 2] = 1.0
            ab[r + 4, 3] = uy
            ab[r + 4, 7] = -1.0
            ux1 = -0.5 * h * np.sin(phi[i + 1])
            uy1 = 0.5 * h * np.cos(phi[i + 1])
            ab[r + 3, 9] = ux1
            ab[r + 4, 8] = uy1
        if i > 0:
            ab[r, 3] = 1.0
            ab[r + 1, 3] = 1.0
            cj = (
                hg * hg * EI[i - 1] / h
                if damp_abs
                else (hg * delta[i - 1] + hg * hg * EI[i - 1]) / h
            )
            dg += cj
            ab[r + 2, 0] = -cj
            ab[r + 2, 1] = -ux
            ab[r + 2, 2] = -uy
        ab[r + 2, 5] = dg
    nu = ab.shape[0]
    for k in range(nu):
        piv = ab[k, _KL]
        for i in range(k + 1, min(k + _KL + 1, nu)):
            lik = ab[i, k - i + _KL]
            if lik == 0.0:
                continue
            lik /= piv
            ab[i, k - i + _KL] = lik
            for j in range(k + 1, min(k + _KL + 1, nu)):
                ab[i, j - i + _KL] -= lik * ab[k, j - k + _KL]


@njit(cache=True)
def chain_solve(n, h, EI, delta, damp_abs, delta_link, hg, ab, x, b, u):
    """u = (I - hg T)^{-1} b with T = [[0, I], [-M^{-1} K, -M^{-1} D]] on (q, q'), 0 elsewhere.

    Eliminating u_q = b_q + hg u_v leaves (M + S) w = g for w = u_v - b_v, with
    g = -hg K b_q - S b_v a generalised force on the link angles (torques from joint moments as in
    (S 12-14)); ab from :func:`chain_factor`, x (5N - 2,) workspace.
    """
    nq = n + 2
    nu = ab.shape[0]
    x[:] = 0.0
    for j in range(n - 1):
        dq = b[3 + j] - b[2 + j]
        dv = b[nq + 3 + j] - b[nq + 2 + j]
        if damp_abs:
            mom = (hg * EI[j] * dq + hg * hg * EI[j] * dv) / h
        else:
            mom = (hg * EI[j] * dq + (hg * delta[j] + hg * hg * EI[j]) * dv) / h
        x[5 * j + 2] += mom
        x[5 * j + 7] -= mom
    if damp_abs:
        for i in range(n):
            x[5 * i + 2] -= hg * delta_link[i] * b[nq + 2 + i] / h
    for k in range(nu):
        xk = x[k]
        for i in range(k + 1, min(k + _KL + 1, nu)):
            x[i] -= ab[i, k - i + _KL] * xk
    for k in range(nu - 1, -1, -1):
        acc = x[k]
        for j in range(k + 1, min(k + _KL + 1, nu)):
            acc -= ab[k, j - k + _KL] * x[j]
        x[k] = acc / ab[k, _KL]
    u[:] = b
    u[nq] += x[0]
    u[nq + 1] += x[1]
    for i in range(n):
        u[nq + 2 + i] += x[5 * i + 2]
    for i in range(nq):
        u[i] = b[i] + hg * u[nq + i]


@njit(cache=True, error_model="numpy")
def rosw(t0, t1, y0, t_eval, rtol, atol, h0, max_step, args):
    """Linearly implicit Rosenbrock-W method ROS34PW2 with the stiff linear part of the chain
    implicit: T = [[0, I], [-M(q_n)^{-1} K, -M(q_n)^{-1} D]] (joint stiffness and Kelvin-Voigt
    damping mapped through the mass matrix at the step's start), zero for the muscle and CPG states.

    Being a W-method it keeps order 3 although T is not the exact Jacobian (fluid, centripetal and
    muscle terms, the variation of M(q) are explicit). Each stage is one rhs call and one O(N)
    banded solve (:func:`chain_factor`, :func:`chain_solve`), one factorisation per step attempt.
    Same arguments and returns as :func:`dopri5`; status -3 after ``STEP_LIMIT`` attempted steps.
    """
    n_s = y0.shape[0]
    n, hl, m, J, EI, delta, damp_abs, delta_link = (
        args[0], args[1], args[2], args[3], args[4], args[5], args[6], args[7],
    )  # fmt: skip
    nu = 5 * n - 2
    ab = np.empty((nu, 2 * _KL + 1))
    xw = np.empty(nu)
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
    f0 = rhs_kernel(t, y, *args)
    nfev += 1
    phi = y[2 : n + 2]
    while t < t1:
        h = min(h, max_step)
        if t + h >= t1 or t1 - (t + h) < 1e-12 * max(1.0, abs(t1)):
            h = t1 - t
        rejected = False
        while True:
            attempts += 1
            if attempts > STEP_LIMIT:
                return Y, y, h_last, nfev, TOO_MANY_STEPS, t
            hg = h * _RW_GAMMA
            chain_factor(n, hl, m, J, EI, delta, damp_abs, delta_link, phi, hg, ab)
            for s in range(4):
                if s == 0:
                    f = f0
                else:
                    for i in range(n_s):
                        acc = y[i]
                        for j in range(s):
                            acc += _RW_AT[s, j] * U[j, i]
                        ys[i] = acc
                    f = rhs_kernel(t + _RW_ALPHA[s] * h, ys, *args)
                    nfev += 1
                for i in range(n_s):
                    acc = hg * f[i]
                    for j in range(s):
                        acc += _RW_CT[s, j] * U[j, i]
                    bs[i] = acc
                chain_solve(n, hl, EI, delta, damp_abs, delta_link, hg, ab, xw, bs, U[s])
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
        phi = y[2 : n + 2]
        if t < t1:
            f0 = rhs_kernel(t, y, *args)
            nfev += 1
        factor = 5.0 if en == 0.0 else min(5.0, 0.9 * en ** (-1.0 / 3.0))
        if rejected:
            factor = min(1.0, factor)
        h *= factor
    return Y, y, h_last, nfev, OK, t
