"""A toy force term for tests/test_toy_term.py: the drag of a uniform current on every link,
F_i = -c h (v_i - U), in ONE module (the recipe of docs/architecture.md, "How to add a force term").

Registered for the test only (``register``), so that the default right-hand side, its compile
cost and the configuration (and its hash) stay as they are. A real term would read ``c`` and ``U``
from a configuration key (e.g. ``fluid.current_drag``, default 0: off) in ``build``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from anguilliform.model.term import FX, FY, VX, VY, Samples, Term

C_DRAG = 0.7  # drag per unit length and relative velocity (N s/m^2)
CURRENT = (0.03, -0.02)  # velocity of the current U (m/s)


class CurrentParams(NamedTuple):
    c: float  # drag per unit length and velocity (N s/m^2)
    ux: float  # current velocity (m/s)
    uy: float


def build(sw) -> CurrentParams:
    return CurrentParams(C_DRAG, *CURRENT)


@njit(error_model="numpy", inline="always")
def current_term(p, t, y, dy, ctx):
    """F_i = -c h (v_i - U) on every link."""
    if p.c != 0.0:
        kin, load = ctx.kin, ctx.load
        for i in range(ctx.n):
            load[FX, i] -= p.c * ctx.h * (kin[VX, i] - p.ux)
            load[FY, i] -= p.c * ctx.h * (kin[VY, i] - p.uy)


def forces(sw, samples: Samples) -> np.ndarray:
    """The same law in numpy: (2, n_t, N) link forces (N) at the samples."""
    p = build(sw)
    return np.array([-p.c * sw.h * (samples.vx - p.ux), -p.c * sw.h * (samples.vy - p.uy)])


def variables(sw, samples: Samples) -> dict[str, tuple]:
    f = forces(sw, samples).sum(axis=2)
    return {
        "current_force_x": (("time",), f[0], {"units": "N", "long_name": "current drag x"}),
        "current_force_y": (("time",), f[1], {"units": "N", "long_name": "current drag y"}),
    }


def budget(sw, samples: Samples) -> dict[str, np.ndarray]:
    f = forces(sw, samples)
    return {"current_power": (f[0] * samples.vx + f[1] * samples.vy).sum(axis=1)}


CURRENT_DRAG = Term("current", CurrentParams, current_term, build, variables=variables,
                    budget=budget)  # fmt: skip
