"""The one layout of the swimmer's state vector: offsets, views, labels, tolerances, restore.

Layout (length ``2 N + 4 + 6 n_act``, plus ``2 n_act`` for the CPG drive)::

    y = [x1, y1, phi_1..phi_N, vx1, vy1, omega_1..omega_N,        # mechanics (spec §3)
         Ca (2, n_act), Caf (2, n_act), P (2, n_act),               # muscles (spec §5), row 0 left
         theta (n_act), sigma (n_act)]                              # CPG phases, filtered strains

Units: m, rad, m/s, rad/s; calcium dimensionless; stress Pa; phase rad; strain dimensionless.
The compiled terms (``model.rhs``) get their blocks' offsets from it (``MuscleDriveParams.off``,
``CpgParams.off``); the chain's block is fixed at the front.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

__all__ = ["FINAL_STATE", "StateLayout"]

FINAL_STATE = "state_final"  # dataset variable holding the full state at the last sample


@dataclass(frozen=True)
class StateLayout:
    """Where each block of the state vector lives, for ``n_links`` links and ``n_act`` muscles."""

    n_links: int
    n_act: int = 0
    cpg: bool = False

    # ---- offsets ------------------------------------------------------------------------------
    @property
    def mechanics(self) -> int:
        """Length of the mechanical block [x1, y1, phi, vx1, vy1, omega]."""
        return 2 * self.n_links + 4

    @property
    def size(self) -> int:
        return self.mechanics + (8 if self.cpg else 6) * self.n_act

    def block(self, name: str) -> slice:
        """Slice of one named block of the state vector."""
        n, m, b = self.n_links, self.n_act, self.mechanics
        blocks = {
            "x1": slice(0, 1), "y1": slice(1, 2), "phi": slice(2, n + 2),
            "vx1": slice(n + 2, n + 3), "vy1": slice(n + 3, n + 4), "omega": slice(n + 4, b),
            "calcium_free": slice(b, b + 2 * m), "calcium_bound": slice(b + 2 * m, b + 4 * m),
            "stress": slice(b + 4 * m, b + 6 * m),
        }  # fmt: skip
        if self.cpg:
            blocks["cpg_phase"] = slice(b + 6 * m, b + 7 * m)
            blocks["cpg_strain"] = slice(b + 7 * m, b + 8 * m)
        if name not in blocks:
            raise KeyError(f"state block {name!r}: expected one of {sorted(blocks)}")
        return blocks[name]

    # ---- views --------------------------------------------------------------------------------
    def unpack(self, y: np.ndarray) -> dict[str, np.ndarray]:
        """Named views of a state ``(size,)`` or of states stacked along the last axis ``(size, n_t)``.

        Scalars (x1, y1, vx1, vy1) come out as ``()`` or ``(n_t,)``; the muscle blocks as
        ``(2, n_act, ...)`` (row 0 left, row 1 right); the others as ``(n_block, ...)``.
        """
        if y.shape[0] != self.size:
            raise ValueError(f"state has {y.shape[0]} entries: expected {self.size}")
        out = {k: y[self.block(k).start] for k in ("x1", "y1", "vx1", "vy1")}
        out["phi"] = y[self.block("phi")]
        out["omega"] = y[self.block("omega")]
        shape = (2, self.n_act, *y.shape[1:])
        for k in ("calcium_free", "calcium_bound", "stress"):
            out[k] = y[self.block(k)].reshape(shape)
        if self.cpg:
            out["cpg_phase"] = y[self.block("cpg_phase")]
            out["cpg_strain"] = y[self.block("cpg_strain")]
        return out

    def labels(self, active: np.ndarray | None = None) -> list[str]:
        """A name for every entry (error messages, the dataset's ``state`` coordinate).

        ``active``: (n_act,) 0-based joint indices of the muscles (labels use 1-based joints).
        """
        n, m = self.n_links, self.n_act
        labels = ["x1", "y1"] + [f"phi[link {i + 1}]" for i in range(n)]
        labels += ["vx1", "vy1"] + [f"omega[link {i + 1}]" for i in range(n)]
        joints = list(np.asarray(active)[:m] + 1) if m and active is not None else range(1, m + 1)
        for name in ("calcium_free", "calcium_bound", "stress"):
            for side in ("left", "right"):
                labels += [f"{name}[{side}, joint {j}]" for j in joints]
        if self.cpg:
            labels += [f"cpg_phase[joint {j}]" for j in joints]
            labels += [f"cpg_strain[joint {j}]" for j in joints]
        return labels

    def atol(self, atol: float, stress_scale: float) -> np.ndarray:
        """Absolute tolerances (size,): ``atol`` everywhere, times ``stress_scale`` (Pa) from the
        stress block on. (The CPG blocks after it share the scaled tolerance, as since issue 8:
        kept so that results are unchanged; docs/solvers.md.)"""
        out = np.full(self.size, atol)
        out[self.block("stress").start :] *= stress_scale
        return out

    # ---- restore ------------------------------------------------------------------------------
    def from_dataset(self, ds: xr.Dataset) -> np.ndarray:
        """The full state at the last sample of a result dataset (written by ``build_dataset``)."""
        if FINAL_STATE not in ds:
            raise ValueError(
                f"the result has no {FINAL_STATE!r} variable (written by anguilliform >= 0.2); "
                "rerun it to continue from it"
            )
        y = np.asarray(ds[FINAL_STATE].values, dtype=float)
        if y.shape != (self.size,):
            raise ValueError(
                f"the result's state has {y.shape[0]} entries, this configuration needs "
                f"{self.size} (n_links = {self.n_links}, muscles = {self.n_act}, "
                f"cpg = {self.cpg}): restart with the configuration of the file"
            )
        return y.copy()
