"""Calcium kinetics and Hill-type muscle (spec §5, (S 22–35)).

State of one muscle: free calcium ``Ca`` and filament-bound calcium ``Caf`` (both scaled by the
filament sites, dimensionless) and stress ``P`` (Pa). The kernels are pure, numba-compiled and
vectorised over any number of muscles; the swimmer calls them for every side and joint at once.
Parameters are stored in SI; Table M1 of the spec is in the source's units and is converted here only.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Literal

import numpy as np
from numba import njit

from ..units import MM, MN_PER_MM2

__all__ = [
    "PARAMETER_SETS",
    "MuscleParameters",
    "muscle_parameters",
    "solve_pdot",
]

# Table M1 (spec §5), in the source's units: mm, s, mN/mm².
_TABLE_M1_COMMON = dict(
    mu_s=600.0,
    L0=2.7,
    ls0=0.234,
    lc0=2.6,
    lambda2=-2.23,
    alpha_m=0.40,
    alpha_p=1.33,
    alpha_max=1.8,
    k5=100.0,
)
PARAMETER_SETS: dict[str, dict[str, float]] = {
    "sine": dict(k1=10.0, k2=12.0, k3=49.0, k4=40.0, P0=72.0),
    "isometric": dict(k1=9.6, k2=5.9, k3=65.0, k4=45.0, P0=60.86),
}


@dataclass(frozen=True, kw_only=True)
class MuscleParameters:
    """Muscle parameters in SI units (spec §5, Table M1).

    Attributes
    ----------
    mu_s : float
        Series-element stiffness (Pa/m).
    L0, ls0, lc0 : float
        Preparation rest length, series-element rest length, contractile optimum length (m).
    lambda2 : float
        Curvature of the force-length relation (1/m²); λ = 1 + λ2 (l_c − l_c0)², clamped to [0, 1].
    alpha_m, alpha_p : float
        Slopes of the force-velocity relation for shortening and lengthening (s/m), (S 30).
    alpha_max : float
        Upper clamp of α (dimensionless).
    k1, k2, k3, k4, k5 : float
        Rate constants (1/s): release, uptake, binding, unbinding (S 33–34), force transfer (S 32).
    P0 : float
        Maximal isometric stress (Pa).
    C, S : float
        Total calcium and SR sites relative to filament sites (dimensionless), (S 22–26).
    length_dependence, velocity_dependence : bool
        Lesion switches; when off, λ ≡ constant_lambda and α ≡ constant_alpha.
    alpha_labels : {"S30", "S35"}
        "S35" applies the (S 35) case labels as printed: α_p for shortening, α_m for lengthening (§10).
    """

    mu_s: float
    L0: float
    ls0: float
    lc0: float
    lambda2: float
    alpha_m: float
    alpha_p: float
    alpha_max: float
    k1: float
    k2: float
    k3: float
    k4: float
    k5: float
    P0: float
    C: float = 2.0
    S: float = 6.0
    length_dependence: bool = True
    constant_lambda: float = 0.86
    velocity_dependence: bool = True
    constant_alpha: float = 1.0
    alpha_labels: Literal["S30", "S35"] = "S30"

    def __post_init__(self) -> None:
        positive = ("mu_s", "L0", "ls0", "lc0", "alpha_m", "alpha_p", "k1", "k2", "k3", "k4", "k5")
        for name in positive:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"muscle parameter {name} = {value!r}: must be finite and > 0")
        checks = {
            "lambda2": (self.lambda2 <= 0, "must be <= 0 (λ has its maximum at l_c0)"),
            "alpha_max": (self.alpha_max >= 1, "must be >= 1"),
            "P0": (self.P0 >= 0, "must be >= 0"),
            "C": (self.C > 0, "must be > 0"),
            "S": (self.S >= self.C, f"must be >= C = {self.C}"),
            "constant_lambda": (0 <= self.constant_lambda <= 1, "must be in [0, 1]"),
            "constant_alpha": (
                0 <= self.constant_alpha <= self.alpha_max,
                "must be in [0, alpha_max]",
            ),
            "alpha_labels": (self.alpha_labels in ("S30", "S35"), "must be 'S30' or 'S35'"),
        }
        for name, (ok, rule) in checks.items():
            if not ok:
                raise ValueError(f"muscle parameter {name} = {getattr(self, name)!r}: {rule}")

    def with_(self, **changes: float | bool | str) -> MuscleParameters:
        """A copy with some fields changed (validated)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"unknown muscle parameter(s): {', '.join(sorted(unknown))}")
        return replace(self, **changes)  # type: ignore[arg-type]

    def as_array(self) -> np.ndarray:
        """Pack for the compiled kernels (layout: the ``_I_*`` indices of this module)."""
        a_short, a_long = self.alpha_m, self.alpha_p
        if self.alpha_labels == "S35":
            a_short, a_long = a_long, a_short
        lam_c = -1.0 if self.length_dependence else self.constant_lambda
        alpha_c = -1.0 if self.velocity_dependence else self.constant_alpha
        return np.array(
            [
                self.mu_s,
                self.ls0,
                self.lc0,
                self.lambda2,
                a_short,
                a_long,
                self.alpha_max,
                self.k1,
                self.k2,
                self.k3,
                self.k4,
                self.k5,
                self.P0,
                self.C,
                self.S,
                lam_c,
                alpha_c,
            ]
        )

    def to_source_units(self) -> dict[str, float | bool | str]:
        """The parameters in the source's units (mm, s, mN/mm²), for display."""
        d = asdict(self)
        for k in ("L0", "ls0", "lc0"):
            d[k] = d[k] / MM
        d["mu_s"] = self.mu_s * MM / MN_PER_MM2
        d["lambda2"] = self.lambda2 * MM**2
        d["alpha_m"] = self.alpha_m * MM
        d["alpha_p"] = self.alpha_p * MM
        d["P0"] = self.P0 / MN_PER_MM2
        return d


def muscle_parameters(name: str = "sine", **overrides: float | bool | str) -> MuscleParameters:
    """Table M1's parameter set ``name`` ("sine" or "isometric"), converted to SI, with overrides (SI)."""
    if name not in PARAMETER_SETS:
        raise ValueError(f"muscle parameter_set = {name!r}: must be one of {list(PARAMETER_SETS)}")
    t = {**_TABLE_M1_COMMON, **PARAMETER_SETS[name]}
    p = MuscleParameters(
        mu_s=t["mu_s"] * MN_PER_MM2 / MM,
        L0=t["L0"] * MM,
        ls0=t["ls0"] * MM,
        lc0=t["lc0"] * MM,
        lambda2=t["lambda2"] / MM**2,
        alpha_m=t["alpha_m"] / MM,
        alpha_p=t["alpha_p"] / MM,
        alpha_max=t["alpha_max"],
        k1=t["k1"],
        k2=t["k2"],
        k3=t["k3"],
        k4=t["k4"],
        k5=t["k5"],
        P0=t["P0"] * MN_PER_MM2,
    )
    return p.with_(**overrides) if overrides else p


# Layout of MuscleParameters.as_array().
_I_MU, _I_LS0, _I_LC0, _I_LAM2, _I_ASH, _I_ALN, _I_AMAX = 0, 1, 2, 3, 4, 5, 6
_I_K1, _I_K2, _I_K3, _I_K4, _I_K5, _I_P0, _I_C, _I_S, _I_LAMC, _I_ALPC = range(7, 17)


@njit(cache=True, error_model="numpy")
def solve_pdot(A, kP, V, mu, a_short, a_long, a_max):
    """Exact solution x = Ṗ of x = A α(V − x/μ) − kP (spec §5 "Resolved (S 35)").

    ``A = k5 P0 λ Caf`` (Pa/s), ``kP = k5 P`` (Pa/s), ``V`` lengthening velocity (m/s), ``mu`` = μ_s
    (Pa/m); α = 1 + a_short v_c (v_c < 0), 1 + a_long v_c (v_c ≥ 0), clamped to [0, a_max].
    F(x) = x − A α(V − x/μ) + kP is strictly increasing, so the root is unique; the branch is found
    by the sign of F at the breakpoints x = μ(V − v_c) of α. Returns (Ṗ, branch) with branch
    0: α = 0 clamp, 1: shortening, 2: lengthening, 3: α = a_max clamp.
    """
    x0 = mu * V  # v_c = 0
    if x0 - A + kP >= 0.0:  # F(x0) >= 0: root at v_c >= 0 (lengthening)
        vb = (a_max - 1.0) / a_long
        xb = mu * (V - vb)
        if xb - A * a_max + kP >= 0.0:
            return A * a_max - kP, 3
        return (A * (1.0 + a_long * V) - kP) / (1.0 + A * a_long / mu), 2
    va = -1.0 / a_short
    xa = mu * (V - va)
    if xa + kP <= 0.0:
        return -kP, 0
    return (A * (1.0 + a_short * V) - kP) / (1.0 + A * a_short / mu), 1


@njit(cache=True, error_model="numpy")
def _muscle_point(ca, caf, p, L, V, stim, par):
    """(dCa, dCaf, dP) for one muscle; (S 27–35). ``stim`` is 1.0 (on) or 0.0 (off)."""
    mu = par[_I_MU]
    flux = (par[_I_K4] * caf - par[_I_K3] * ca) * (1.0 - caf)  # (S 33-34)
    total = par[_I_C] - ca - caf
    if stim > 0.5:
        dca = flux + par[_I_K1] * total
    else:
        dca = flux + par[_I_K2] * ca * (par[_I_C] - par[_I_S] - ca - caf)
    dcaf = -flux
    if par[_I_LAMC] < 0.0:
        lc = L - par[_I_LS0] - p / mu  # (S 27)
        lam = 1.0 + par[_I_LAM2] * (lc - par[_I_LC0]) ** 2  # (S 29)
        lam = min(max(lam, 0.0), 1.0)
    else:
        lam = par[_I_LAMC]
    A = par[_I_K5] * par[_I_P0] * lam * caf
    kP = par[_I_K5] * p
    if par[_I_ALPC] < 0.0:
        dp, _ = solve_pdot(A, kP, V, mu, par[_I_ASH], par[_I_ALN], par[_I_AMAX])
    else:
        dp = A * par[_I_ALPC] - kP  # (S 32) with α constant
    return dca, dcaf, dp


@njit(cache=True, error_model="numpy")
def force_length_factor(L, p, par):
    """λ(l_c) of (S 29) for flat arrays (the constant when length dependence is off)."""
    out = np.empty(L.shape[0])
    for i in range(L.shape[0]):
        if par[_I_LAMC] < 0.0:
            lc = L[i] - par[_I_LS0] - p[i] / par[_I_MU]
            out[i] = min(max(1.0 + par[_I_LAM2] * (lc - par[_I_LC0]) ** 2, 0.0), 1.0)
        else:
            out[i] = par[_I_LAMC]
    return out
