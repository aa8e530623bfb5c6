"""The coefficients of the compiled methods as data: the explicit pair of dopri5, the additive
(IMEX) pair of ark4 and the Rosenbrock-W method of rosw, each with its order and the order of
its error estimate. The methods read them as module-level arrays (compiled as constants); the
order conditions are tested on them (tests/test_integrators.py, tests/test_ark.py).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class ExplicitPair(NamedTuple):
    """An explicit Runge-Kutta pair of s stages and a first-same-as-last stage s + 1: abscissae
    c (s,), the strictly lower matrix a (s, s - 1), weights b (s,), the error weights
    e = b_hat - b (s + 1,) (b_hat the embedded weights, b extended by 0), and the dense-output
    polynomial coefficients (s + 1, 4)."""

    c: np.ndarray
    a: np.ndarray
    b: np.ndarray
    e: np.ndarray
    dense: np.ndarray
    order: int
    error_order: int


class AdditivePair(NamedTuple):
    """An additive Runge-Kutta pair: explicit matrix ae (s, s), implicit ESDIRK matrix ai (s, s;
    strictly lower part, the diagonal is gamma but for the explicit first stage), shared c, b and
    embedded b_hat."""

    gamma: float
    c: np.ndarray
    ae: np.ndarray
    ai: np.ndarray
    b: np.ndarray
    b_hat: np.ndarray
    order: int
    error_order: int


class RosenbrockW(NamedTuple):
    """A Rosenbrock-W method in Hairer & Wanner's (untransformed) form: alpha matrix a, gamma
    matrix g (diagonal gamma), weights b and b_hat, dense-output coefficients theta (s, 3)."""

    gamma: float
    a: np.ndarray
    g: np.ndarray
    b: np.ndarray
    b_hat: np.ndarray
    theta: np.ndarray
    order: int
    error_order: int


def _dormand_prince() -> ExplicitPair:
    """Dormand-Prince 5(4) (Hairer, Norsett & Wanner I, §II.5), as scipy's RK45."""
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
            [
                0,
                127303824393 / 49829197408,
                -318862633887 / 49829197408,
                701980252875 / 199316789632,
            ],
            [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
            [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
        ]
    )
    return ExplicitPair(_C, _A, _B, _E, _P, 5, 4)


def _ark436l2sa() -> AdditivePair:
    """ARK4(3)6L[2]SA (Kennedy & Carpenter 2003, Appl. Numer. Math. 44:139, Tables 4-6)."""
    _GAMMA = 0.25
    _C = np.array([0.0, 0.5, 83.0 / 250.0, 31.0 / 50.0, 17.0 / 20.0, 1.0])
    _AE = np.zeros((6, 6))  # explicit table (Kennedy & Carpenter 2003, Table 5)
    _AE[1, 0] = 0.5
    _AE[2, :2] = [13861.0 / 62500.0, 6889.0 / 62500.0]
    _AE[3, :3] = [
        -116923316275.0 / 2393684061468.0,
        -2731218467317.0 / 15368042101831.0,
        9408046702089.0 / 11113171139209.0,
    ]
    _AE[4, :4] = [
        -451086348788.0 / 2902428689909.0,
        -2682348792572.0 / 7519795681897.0,
        12662868775082.0 / 11960479115383.0,
        3355817975965.0 / 11060851509271.0,
    ]
    _AE[5, :5] = [
        647845179188.0 / 3216320057751.0,
        73281519250.0 / 8382639484533.0,
        552539513391.0 / 3454668386233.0,
        3354512671639.0 / 8306763924573.0,
        4040.0 / 17871.0,
    ]
    _AI = np.zeros((6, 6))  # implicit ESDIRK table, strictly lower part (the diagonal is _GAMMA)
    _AI[1, 0] = 0.25
    _AI[2, :2] = [8611.0 / 62500.0, -1743.0 / 31250.0]
    _AI[3, :3] = [5012029.0 / 34652500.0, -654441.0 / 2922500.0, 174375.0 / 388108.0]
    _AI[4, :4] = [
        15267082809.0 / 155376265600.0,
        -71443401.0 / 120774400.0,
        730878875.0 / 902184768.0,
        2285395.0 / 8070912.0,
    ]
    _AI[5, :5] = [82889.0 / 524892.0, 0.0, 15625.0 / 83664.0, 69875.0 / 102672.0, -2260.0 / 8211.0]
    _B = np.array([82889.0 / 524892.0, 0.0, 15625.0 / 83664.0, 69875.0 / 102672.0, -2260.0 / 8211.0,
                   0.25])  # fmt: skip
    _BHAT = np.array([4586570599.0 / 29645900160.0, 0.0, 178811875.0 / 945068544.0,
                      814220225.0 / 1159782912.0, -3700637.0 / 11593932.0, 61727.0 / 225920.0])  # fmt: skip
    return AdditivePair(_GAMMA, _C, _AE, _AI, _B, _BHAT, 4, 3)


def _ros34pw2() -> RosenbrockW:
    """ROS34PW2 (Rang & Angermann 2005, BIT 45:761, Table 4.3), as PETSc's TSROSWRA34PW2."""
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
    return RosenbrockW(_RW_GAMMA, _RW_A, _RW_G, _RW_B, _RW_BHAT, _RW_THETA, 3, 2)


DORMAND_PRINCE = _dormand_prince()
ARK436L2SA = _ark436l2sa()
ROS34PW2 = _ros34pw2()
