"""The explorer's figures: the animated body (Bokeh, drawn from
:func:`anguilliform.viz.animation.frames_of`, the geometry of ``anguilliform animate``), the passage and phase-lag figures (matplotlib, the
figures of ``anguilliform plot``), and the table of metrics beside the source's values."""

from __future__ import annotations

import html
from typing import Any

import numpy as np
from bokeh.models import ColumnDataSource, Range1d
from bokeh.models.annotations import LegendItem
from bokeh.plotting import figure

from ..analysis.metrics import METRIC_UNITS
from ..driver import Result
from ..viz.animation import frames_of
from ..viz.plotting import LAMPREY_PHASE_LAG

__all__ = ["BodyView", "frames", "metrics_table"]

#: Cycles of the run the animation plays (the last ones), and its frames per cycle.
CYCLES, FRAMES_PER_CYCLE = 2, 40


def frames(res: Result) -> list[dict[str, Any]]:
    """The animation's frames over the last CYCLES cycles, in body lengths (the drawing of
    ``anguilliform animate``, :func:`anguilliform.viz.animation.frames_of`): per frame the
    centreline ``body`` (x, y: N+1 points), the ``head``, the ``left`` and ``right`` stimulated
    muscles (multi-line xs, ys), the centre-of-mass ``trail`` since the first frame and the
    ``time`` (s)."""
    cfg, t = res.config, res.dataset["time"].values
    dt = float(np.median(np.diff(t)))
    fr = frames_of(res, max(1, round(1.0 / (cfg.frequency * FRAMES_PER_CYCLE * dt))))
    t0 = max(float(t[0]), float(fr.t[-1]) - CYCLES / cfg.frequency)
    lo = int(np.searchsorted(fr.t_all, t0))
    out = []
    for k in np.flatnonzero(fr.t >= t0 - 1e-9).tolist():
        i = int(fr.sample[k])
        sides: list[Any] = [[], []]
        if fr.muscles is not None and fr.active is not None:
            sides = [fr.muscles[k, s][fr.active[k, s]] for s in (0, 1)]
        out.append(
            {
                "body": {"x": fr.body[k, :, 0], "y": fr.body[k, :, 1]},
                "head": {"x": fr.body[k, :1, 0], "y": fr.body[k, :1, 1]},
                "left": {"xs": [m[:, 0] for m in sides[0]], "ys": [m[:, 1] for m in sides[0]]},
                "right": {"xs": [m[:, 0] for m in sides[1]], "ys": [m[:, 1] for m in sides[1]]},
                "trail": {"x": fr.com_all[lo : i + 1, 0], "y": fr.com_all[lo : i + 1, 1]},
                "time": float(fr.t[k]),
            }
        )
    return out


class BodyView:
    """The body in the lab frame (body lengths): centreline, head, muscles (red left, blue right), the
    centre-of-mass trail (green) and, for the comparison, the control's centreline (grey)."""

    def __init__(self) -> None:
        self.fig = figure(
            height=330,
            sizing_mode="stretch_width",
            match_aspect=True,
            x_axis_label="x (body lengths)",
            y_axis_label="y (body lengths)",
            toolbar_location="above",
            tools="pan,wheel_zoom,reset",
        )
        self.fig.x_range = Range1d(start=-1.5, end=0.5)
        self.fig.y_range = Range1d(start=-0.5, end=0.5)
        self.src = {k: ColumnDataSource({"x": [], "y": []}) for k in ("body", "head", "trail")}
        self.src |= {k: ColumnDataSource({"xs": [], "ys": []}) for k in ("left", "right")}
        self.src["ghost"] = ColumnDataSource({"x": [], "y": []})
        f = self.fig
        self._ghost = f.line("x", "y", source=self.src["ghost"], color="#999999", line_width=3,
                             alpha=0.6, legend_label="control")  # fmt: skip
        f.line("x", "y", source=self.src["trail"], color="#2ca02c", line_width=1.5,
               legend_label="centre of mass")  # fmt: skip
        f.line("x", "y", source=self.src["body"], color="#333333", line_width=4)
        f.scatter("x", "y", source=self.src["head"], size=7, color="black")
        f.multi_line("xs", "ys", source=self.src["left"], color="#d62728", line_width=4,
                     legend_label="left muscles on")  # fmt: skip
        f.multi_line("xs", "ys", source=self.src["right"], color="#1f77b4", line_width=4,
                     legend_label="right muscles on")  # fmt: skip
        f.legend.location, f.legend.label_text_font_size = "top_left", "8pt"
        f.legend.background_fill_alpha = 0.6
        self.frames: list[dict[str, Any]] = []
        self.ghost: list[dict[str, Any]] = []

    def load(self, frames: list[dict[str, Any]], ghost: list[dict[str, Any]] | None) -> None:
        """New frames (and the control's, or None); the view spans the motion they cover."""
        self.frames, self.ghost = frames, ghost or []
        xs = np.concatenate([f["body"]["x"] for f in frames + self.ghost])
        ys = np.concatenate([f["body"]["y"] for f in frames + self.ghost])
        pad = 0.1 * (xs.max() - xs.min()) + 0.05
        self.fig.x_range.update(start=xs.min() - pad, end=xs.max() + pad)
        mid, half = 0.5 * (ys.max() + ys.min()), 0.5 * (ys.max() - ys.min()) + 2 * pad
        self.fig.y_range.update(start=mid - half, end=mid + half)
        if not self.ghost:
            self.src["ghost"].data = {"x": [], "y": []}
        for item in self.fig.legend.items:  # the control's entry only when it is drawn
            if isinstance(item, LegendItem) and self._ghost in item.renderers:
                item.visible = bool(self.ghost)
        self.show(0)

    def show(self, k: int) -> float:
        """Draw frame ``k`` (wrapped); its time (s)."""
        if not self.frames:
            return 0.0
        frame = self.frames[k % len(self.frames)]
        for name in ("body", "head", "left", "right", "trail"):
            self.src[name].data = frame[name]
        if self.ghost:
            self.src["ghost"].data = self.ghost[k % len(self.ghost)]["body"]
        return frame["time"]


def _cell(value: Any, digits: int, factor: float = 1.0) -> str:
    return "–" if value is None else f"{factor * value:.{digits}f}"


#: The table's rows: metric, label, digits shown.
ROWS = (
    ("wave_speed_ratio", "wave-speed ratio (curvature / activation)", 3),
    ("curvature_wave_speed", "curvature wave speed", 3),
    ("activation_wave_speed", "activation wave speed", 3),
    ("swim_speed", "swimming speed", 3),
    ("slip", "slip (swimming / curvature wave speed)", 3),
    ("phase_lag_24", "phase lag at 24 % of the body", 3),
    ("phase_lag_76", "phase lag at 76 % of the body", 3),
    ("work_net", "net muscle work per cycle", 3),
)
#: Shown in another unit than the metric's: metric -> (unit, factor).
SHOWN_IN = {"work_net": ("mJ/cycle", 1e3)}


def metrics_table(
    m: dict[str, Any], published: dict[str, str], source: str, control: dict[str, Any] | None
) -> str:
    """The metrics as an HTML table: this run, the source's value (``source`` names where it
    comes from) and, with ``control``, the control run's."""
    lamprey = dict(
        zip(("phase_lag_24", "phase_lag_76"), (p[1] for p in LAMPREY_PHASE_LAG), strict=True)
    )
    head = "<th>this run</th><th>source</th>" + ("<th>control</th>" if control else "")
    rows = []
    for key, label, digits in ROWS:
        unit, factor = SHOWN_IN.get(key, (METRIC_UNITS.get(key, ""), 1.0))
        unit = "" if unit == "1" else unit
        src = published.get(key) or (f"{lamprey[key]:.2f} (lamprey)" if key in lamprey else "–")
        value = _cell(m.get(key), digits, factor)
        cells = f'<td class="num" id="m-{key}">{value}</td><td class="num">{src}</td>'
        if control:
            cells += f'<td class="num" id="c-{key}">{_cell(control.get(key), digits, factor)}</td>'
        rows.append(f"<tr><td>{label}</td><td>{unit}</td>{cells}</tr>")
    notes = "".join(
        f"<li>{html.escape(k)}: {html.escape(str(v))}</li>"
        for k, v in (m.get("notes") or {}).items()
    )
    return (
        f'<table class="metrics"><tr><th>quantity</th><th>unit</th>{head}</tr>{"".join(rows)}</table>'
        f'<p class="source">{html.escape(source)}</p>'
        + (f'<ul class="notes">{notes}</ul>' if notes else "")
    )
