"""``Result.plot``: the figures of a run as methods of its result, the same functions that
``anguilliform plot`` draws (:data:`FIGURES`, :mod:`.plotting`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..driver.result import Result, register_result_accessor

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FIGURES", "ResultPlot"]


def _plotting() -> Any:
    from . import plotting  # matplotlib is imported with the first figure, not with the package

    return plotting


#: ``anguilliform plot --NAME`` -> the function of :mod:`.plotting` that draws it.
FIGURES: dict[str, str] = {
    "snapshots": "plot_snapshots",
    "waves": "plot_waves",
    "muscles": "plot_muscles",
    "phase": "plot_phase",
    "path": "plot_path",
    "vorticity": "plot_vorticity",
}


def figure_maker(name: str) -> Callable[..., Figure]:
    """The function drawing the figure ``name`` of :data:`FIGURES` (ValueError for another)."""
    if name not in FIGURES:
        raise ValueError(f"figure {name!r}: not one of {', '.join(FIGURES)}")
    return getattr(_plotting(), FIGURES[name])  # type: ignore[no-any-return]


@register_result_accessor("plot")
class ResultPlot:
    """The figures of one run (``result.plot.waves()``), each a new matplotlib ``Figure`` with
    labelled axes (lengths in body lengths, time in s), as ``anguilliform plot`` saves them.

    Raises ValueError where a figure needs what the run lacks (muscles, phase lags of a
    prescribed drive), as the command does.
    """

    def __init__(self, result: Result) -> None:
        self._result = result

    def snapshots(self, n_frames: int = 10) -> Figure:
        """Centreline over the last cycle in the swimming frame, ``n_frames`` snapshots, the
        stimulated segments coloured and the unactuated head shaded (``plot --snapshots``)."""
        return figure_maker("snapshots")(self._result, n_frames=n_frames)

    def waves(self) -> Figure:
        """Activation bars and the loci of maximal convex and concave curvature with the fitted
        wave speeds over the last cycle (``plot --waves``)."""
        return figure_maker("waves")(self._result)

    def muscles(self, positions: tuple[float, ...] = (0.5, 0.9)) -> Figure:
        """Muscle force and length over the last two cycles at the joints nearest the
        ``positions`` (fractions of the body length), with activation bars (``plot --muscles``)."""
        return figure_maker("muscles")(self._result, positions=positions)

    def phase(self, others: list[Result] | None = None, labels: list[str] | None = None) -> Figure:
        """Phase lag (activation onset to maximal convex curvature) against position, with the
        lamprey's; ``others`` are drawn on the same axes (``plot --phase``)."""
        return figure_maker("phase")([self._result, *(others or [])], labels=labels)

    def path(self) -> Figure:
        """Path of the centre of mass in the lab frame, in body lengths (``plot --path``)."""
        return figure_maker("path")(self._result)

    def vorticity(self, n_panels: int = 3) -> Figure:
        """The wake of a run in Navier-Stokes water: vorticity at ``n_panels`` snapshot times
        with the body's outline, in m (``plot --vorticity``)."""
        return figure_maker("vorticity")(self._result, n_panels=n_panels)
