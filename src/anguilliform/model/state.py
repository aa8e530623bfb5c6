"""The one layout of the swimmer's state vector: offsets, views, labels, tolerances, restore.

The mechanical block comes first and is the chain's (spec §3); after it come the blocks that the
force terms declare (:attr:`anguilliform.model.term.Term.state`), in the order of ``rhs.REGISTRY``::

    y = [x1, y1, phi_1..phi_N, vx1, vy1, omega_1..omega_N,        # mechanics (spec §3)
         Ca (2, n_act), Caf (2, n_act), P (2, n_act),               # muscles term (spec §5)
         theta (n_act), sigma (n_act)]                              # CPG term (docs/cpg.md)

Units: m, rad, m/s, rad/s; calcium dimensionless; stress Pa; phase rad; strain dimensionless.
The offsets of the mechanical block are named once, in :func:`mechanics_offsets` (compiled and
plain Python alike); a term reads its own block's offset from :meth:`StateLayout.block`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from numba import njit

__all__ = ["FINAL_STATE", "PHI", "X1", "Y1", "StateBlock", "StateLayout", "mechanics_offsets"]

FINAL_STATE = "state_final"  # dataset variable holding the full state at the last sample

#: Offsets of the head's midpoint x1, y1 and of the first link angle phi_1 (any N).
X1, Y1, PHI = 0, 1, 2


@njit(cache=True, error_model="numpy", inline="always")
def mechanics_offsets(n):
    """Offsets (phi_1, vx1, vy1, omega_1, end) of the mechanical block for ``n`` links:
    q = [x1, y1, phi] fills ``[0, n + 2)``, its rates [vx1, vy1, omega] ``[n + 2, 2 n + 4)``."""
    return PHI, n + 2, n + 3, n + 4, 2 * n + 4


@dataclass(frozen=True, eq=False)
class StateBlock:
    """A block of the state vector that a force term declares (its own state variables)."""

    name: str  # the key of StateLayout.block and StateLayout.unpack
    shape: tuple[int, ...]  # shape of one state's block, e.g. (2, n_act) or (n_act,)
    labels: tuple[str, ...]  # a name per entry, row-major (error messages, dataset coordinate)
    atol_scale: float = 1.0  # factor on simulation.atol for this block (e.g. P0 for stresses, Pa)
    initial: np.ndarray | None = field(default=None)  # initial values, flat; None: zeros

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=int))


@dataclass(frozen=True, eq=False)
class StateLayout:
    """Where each block of the state vector lives: the mechanics of ``n_links`` links, then the
    terms' ``blocks``."""

    n_links: int
    blocks: tuple[StateBlock, ...] = ()

    # ---- offsets ------------------------------------------------------------------------------
    @property
    def mechanics(self) -> int:
        """Length of the mechanical block [x1, y1, phi, vx1, vy1, omega]."""
        return 2 * self.n_links + 4

    @property
    def size(self) -> int:
        return self.mechanics + sum(b.size for b in self.blocks)

    def _slices(self) -> dict[str, slice]:
        phi, vx1, vy1, om, end = mechanics_offsets(self.n_links)
        out = {
            "x1": slice(X1, X1 + 1), "y1": slice(Y1, Y1 + 1), "phi": slice(phi, vx1),
            "vx1": slice(vx1, vx1 + 1), "vy1": slice(vy1, vy1 + 1), "omega": slice(om, end),
        }  # fmt: skip
        start = end
        for b in self.blocks:
            out[b.name] = slice(start, start + b.size)
            start += b.size
        return out

    def block(self, name: str) -> slice:
        """Slice of one named block of the state vector."""
        blocks = self._slices()
        if name not in blocks:
            raise KeyError(f"state block {name!r}: expected one of {sorted(blocks)}")
        return blocks[name]

    def has(self, name: str) -> bool:
        """Whether the layout has a block ``name``."""
        return name in self._slices()

    # ---- views --------------------------------------------------------------------------------
    def unpack(self, y: np.ndarray) -> dict[str, np.ndarray]:
        """Named views of a state ``(size,)`` or of states stacked along the last axis ``(size, n_t)``.

        Scalars (x1, y1, vx1, vy1) come out as ``()`` or ``(n_t,)``; the mechanical vectors as
        ``(N, ...)``; each term's block in its declared shape, e.g. the muscles' ``(2, n_act, ...)``
        (row 0 left, row 1 right).
        """
        if y.shape[0] != self.size:
            raise ValueError(f"state has {y.shape[0]} entries: expected {self.size}")
        sl = self._slices()
        out = {k: y[sl[k].start] for k in ("x1", "y1", "vx1", "vy1")}
        out["phi"] = y[sl["phi"]]
        out["omega"] = y[sl["omega"]]
        for b in self.blocks:
            out[b.name] = y[sl[b.name]].reshape((*b.shape, *y.shape[1:]))
        return out

    def labels(self) -> list[str]:
        """A name for every entry (error messages, the dataset's ``state`` coordinate)."""
        n = self.n_links
        labels = ["x1", "y1"] + [f"phi[link {i + 1}]" for i in range(n)]
        labels += ["vx1", "vy1"] + [f"omega[link {i + 1}]" for i in range(n)]
        for b in self.blocks:
            labels += list(b.labels)
        return labels

    def atol(self, atol: float) -> np.ndarray:
        """Absolute tolerances (size,): ``atol`` everywhere, times each block's ``atol_scale``."""
        out = np.full(self.size, atol)
        sl = self._slices()
        for b in self.blocks:
            if b.atol_scale != 1.0:
                out[sl[b.name]] *= b.atol_scale
        return out

    def initial(self) -> np.ndarray:
        """Zeros, with each block's declared initial values (the chain's are the swimmer's)."""
        y = np.zeros(self.size)
        sl = self._slices()
        for b in self.blocks:
            if b.initial is not None:
                y[sl[b.name]] = b.initial
        return y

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
            blocks = ", ".join(f"{b.name} {b.size}" for b in self.blocks) or "none"
            raise ValueError(
                f"the result's state has {y.shape[0]} entries, this configuration needs "
                f"{self.size} (n_links = {self.n_links}; blocks of the terms: {blocks}): "
                "restart with the configuration of the file"
            )
        return y.copy()
