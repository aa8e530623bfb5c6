"""The explorer's page (Panel): the controls on the left, the animated body, the passage and
phase-lag figures and the metrics beside the source's values on the right.

Each browser session is one :class:`Explorer`. A control's new value (a slider on release, a
typed value on Enter) makes the configuration (:func:`.controls.make_config`, the command line's
validation: a refused value shows its one-line message under the control) and asks the
:class:`~.runner.Runner` for its run; a poll every :data:`POLL_MS` shows the result when it is
done.
"""

from __future__ import annotations

import html
import io
import time
import uuid
from functools import lru_cache
from typing import Any

import matplotlib

matplotlib.use("Agg")  # figures are rendered to PNG on the server; no display

import matplotlib.pyplot as plt
import panel as pn

from ..config import ConfigError
from ..driver import Result, open_result
from ..viz.plotting import plot_phase, plot_waves
from . import controls
from .figures import BodyView, frames, metrics_table
from .runner import Job, Runner

__all__ = ["POLL_MS", "SETTLE_S", "Explorer", "control_config"]

#: How often a session looks at its runs (ms).
POLL_MS = 100
#: A slider value that stays this long runs before the slider is released (s).
SETTLE_S = 0.4
CSS = """
.metrics { border-collapse: collapse; font-size: 13px; }
.metrics th, .metrics td { padding: 3px 10px; border-bottom: 1px solid #ddd; text-align: left; }
.metrics td.num { text-align: right; font-variant-numeric: tabular-nums; }
.source, .notes { font-size: 12px; color: #555; }
.error { color: #b00020; font-size: 12px; margin: -4px 0 4px 0; }
.status { font-size: 12px; color: #333; }
code { font-size: 11px; }
"""


def _css_class(key: str) -> str:
    """The class that marks a control's widget on the page (``ctl-body-young_modulus``)."""
    return "ctl-" + key.replace(".", "-")


@lru_cache(maxsize=32)
def _result(path: str) -> Result:
    return open_result(path)


class Explorer:
    """One browser session's page and state."""

    def __init__(self, runner: Runner, reading: str | None = None) -> None:
        self.runner, self.owner = runner, uuid.uuid4().hex
        self.job: Job | None = None
        self.control_job: Job | None = None
        self.displayed: Job | None = None  # the run on the page
        self.sets: dict[str, Any] = {}  # the --set overrides of the run asked for
        self.shown: tuple[str, str] | None = None  # (run key, control key) on the page
        self._syncing = False
        self._pending: tuple[str, float] | None = None  # a control moved, not yet released
        self._make_widgets(reading)
        self.body = BodyView()
        self.passage = pn.pane.Matplotlib(None, dpi=80, tight=True, format="png", height=380)
        self.phase = pn.pane.Matplotlib(None, dpi=80, tight=True, format="png", height=380)
        self.table = pn.pane.HTML("", stylesheets=[CSS])
        self.player = pn.widgets.Player(start=0, end=1, value=0, interval=100, loop_policy="loop",
                                        show_loop_controls=False, width=300, direction=1)  # fmt: skip
        self.player.param.watch(lambda e: self._frame(int(e.new)), "value")
        self._sync_widgets()
        self._changed(None)

    # ---- the controls ----------------------------------------------------------------------

    def _make_widgets(self, reading: str | None) -> None:
        exps = controls.experiments()
        self.preset = pn.widgets.Select(name="experiment", options=list(exps), value="control")
        self.describe = pn.pane.HTML("", stylesheets=[CSS])
        names = controls.readings()
        self.reading = pn.widgets.Select(name="reading", options=names,
                                         value=reading if reading in names else names[0])  # fmt: skip
        self.widgets: dict[str, Any] = {}
        self.errors: dict[str, pn.pane.HTML] = {}
        for n in controls.NUMBERS:
            kind = pn.widgets.EditableIntSlider if n.integer else pn.widgets.EditableFloatSlider
            w: Any = kind(name=n.title, start=n.start, end=n.end, step=n.step, width=300,
                     css_classes=[_css_class(n.key)])  # fmt: skip
            w.param.watch(lambda e, k=n.key: self._changed(k), "value_throttled")
            w.param.watch(lambda e, k=n.key: self._typed(k), "value")
            self.widgets[n.key] = w
        for s in controls.SWITCHES:
            if s.options:
                w = pn.widgets.RadioButtonGroup(name=s.label, options=list(s.options), width=300)
            else:
                w = pn.widgets.Checkbox(name=s.label)
            w.css_classes = [_css_class(s.key)]
            w.param.watch(lambda e, k=s.key: self._changed(k), "value")
            self.widgets[s.key] = w
        for key in self.widgets:
            self.errors[key] = pn.pane.HTML("", stylesheets=[CSS], visible=False)
        self.compare = pn.widgets.Checkbox(name="compare with control", css_classes=["compare"])
        self.compare.param.watch(lambda e: self._changed(None), "value")
        self.preset.param.watch(lambda e: self._preset_changed(), "value")
        self.reading.param.watch(lambda e: self._preset_changed(), "value")
        self.status = pn.pane.HTML("", stylesheets=[CSS])
        self.progress = pn.indicators.Progress(active=False, value=-1, width=300, height=10,
                                               visible=False)  # fmt: skip
        self.command = pn.pane.HTML("", stylesheets=[CSS])
        self.download_nc = pn.widgets.FileDownload(callback=self._netcdf, filename="run.nc",
                                                   label="run (NetCDF)", width=145,
                                                   css_classes=["download-nc"])  # fmt: skip
        self.download_toml = pn.widgets.FileDownload(callback=self._toml, filename="run.toml",
                                                     label="configuration (TOML)", width=145,
                                                     css_classes=["download-toml"])  # fmt: skip

    def _sync_widgets(self) -> None:
        """Set every control to the chosen preset with the chosen reading."""
        values = controls.widget_values(self.preset.value, self.reading.value)
        self._syncing = True
        try:
            for key, w in self.widgets.items():
                w.value = values[key]
        finally:
            self._syncing = False
        descriptions = controls.experiments()
        self.describe.object = f'<p class="source">{descriptions[self.preset.value]}</p>'

    def _preset_changed(self) -> None:
        self._sync_widgets()
        self._changed(None)

    def _values(self) -> dict[str, Any]:
        """The controls' values (numbers to 10 significant digits: no 0.37000000000000005)."""
        out = {}
        for key, w in self.widgets.items():
            v = w.value
            out[key] = float(f"{v:.10g}") if isinstance(v, float) else v
        return out

    def _show_error(self, key: str | None, message: str) -> None:
        """The message under the control it names (else under ``key``); the others cleared."""
        named = next((k for k in self.widgets if f"{k} = " in message), key)
        for k, pane in self.errors.items():
            shown = k == named and bool(message)
            text = f'<p class="error" id="err-{k.replace(".", "-")}">{html.escape(message)}</p>'
            pane.object, pane.visible = (text if shown else ""), shown

    def _typed(self, key: str) -> None:
        """A slider's value changed without its release (dragged, or typed into its box): run
        it once it has stayed for :data:`SETTLE_S`."""
        if not self._syncing:
            self._pending = (key, time.perf_counter())

    def _changed(self, key: str | None) -> None:
        """A control changed: validate, then ask for the run (and the control's, to compare)."""
        self._pending = None
        if self._syncing:
            return
        try:
            config, sets = controls.make_config(self.preset.value, self.reading.value,
                                                self._values())  # fmt: skip
        except ConfigError as exc:
            self._show_error(key, " ".join(str(exc).split()))
            self.status.object = '<p class="status">not run: a value was refused (see above)</p>'
            self.shown = None  # the run on the page is shown again once the value is fixed
            return
        self._show_error(key, "")
        self.job, self.sets = self.runner.request(self.owner, config), sets
        self.control_job = None
        if self.compare.value:
            base = controls.widget_values("control", self.reading.value)
            ctrl, _ = controls.make_config("control", self.reading.value, base)
            self.control_job = self.runner.request(self.owner + ":control", ctrl)
        reading = (
            "" if self.reading.value == controls.NO_READING else f" --reading {self.reading.value}"
        )
        args = " ".join(f"--set {k}={str(v).lower() if isinstance(v, bool) else v}"
                        for k, v in sets.items())  # fmt: skip
        self.command.object = (f'<p class="status">the same run: <code id="cli">anguilliform run '
                               f"{self.preset.value}{reading} {args}</code></p>")  # fmt: skip
        self.poll()

    # ---- the runs ----------------------------------------------------------------------------

    def poll(self) -> None:
        """Show the progress, or the newest finished run (with the control's, to compare)."""
        if self._pending and time.perf_counter() - self._pending[1] >= SETTLE_S:
            self._changed(self._pending[0])
        job, ctrl = self.job, self.control_job
        if job is None:
            return
        waiting = not job.finished or (ctrl is not None and not ctrl.finished)
        self.progress.visible = self.progress.active = waiting
        if waiting:
            what = "queued" if job.state == "queued" else "running"
            self.status.object = (f'<p class="status">{what}… '
                                  f"{time.perf_counter() - job.submitted:.1f} s</p>")  # fmt: skip
            return
        key = (job.key, ctrl.key if ctrl else "")
        if key == self.shown:
            return
        self.shown = key
        if job.state != "done":
            self.status.object = f'<p class="error">run {job.state}: {job.message}</p>'
            return
        with pn.io.hold():  # the figures, the table and the status arrive together
            self._show(job, ctrl if ctrl is not None and ctrl.state == "done" else None)

    def _show(self, job: Job, ctrl: Job | None) -> None:
        res = _result(str(job.nc))
        other = _result(str(ctrl.nc)) if ctrl else None
        m = res.metrics()
        self.body.load(frames(res), frames(other) if other else None)
        self.player.end = max(1, len(self.body.frames) - 1)
        runs, labels = [res, *([other] if other else [])], ["this run", "control"]
        phase = plot_phase(runs, labels=labels[: len(runs)])
        for pane, fig in ((self.passage, plot_waves(res)), (self.phase, phase)):
            old, pane.object = pane.object, fig
            if old is not None:
                plt.close(old)
        exp, sets = self.preset.value, self.sets
        source = (f"source: published for {exp} (McMillen et al. 2008)" if controls.published(exp)
                  else "source: no published value for this experiment")  # fmt: skip
        if sets and controls.published(exp):
            source += f", at the preset's own values (this run changes {', '.join(sets)})"
        self.table.object = metrics_table(m, controls.published(exp), source + "; phase lags: "
                                          "the lamprey's", other.metrics() if other else None)  # fmt: skip
        self.displayed = job
        self.download_nc.filename = f"{job.config.name}_{job.key[:12]}.nc"
        self.download_toml.filename = f"{job.config.name}_{job.key[:12]}.toml"
        took = f"{job.wall_s:.2f} s" if job.wall_s else "from the cache"
        self.status.object = (f'<p class="status">done ({took}), configuration hash '
                              f'<code id="run-hash">{job.key[:12]}</code></p>')  # fmt: skip

    def _forget(self) -> None:
        self.runner.forget(self.owner)
        self.runner.forget(self.owner + ":control")

    def _frame(self, k: int) -> None:
        with pn.io.hold():  # the frame's sources in one message
            self.body.show(k)

    def _netcdf(self) -> io.BytesIO:
        """The file of the run on the page (not of one still running)."""
        return io.BytesIO(self.displayed.nc.read_bytes() if self.displayed else b"")

    def _toml(self) -> io.StringIO:
        return io.StringIO(self.displayed.config.to_toml() if self.displayed else "")

    # ---- the page ----------------------------------------------------------------------------

    def view(self) -> pn.viewable.Viewable:
        rows: list[Any] = [self.preset, self.describe, self.reading]
        for key, w in self.widgets.items():
            rows += [w, self.errors[key]]
        side = pn.Column("## Controls", *rows, self.compare, width=330)
        downloads = pn.Row(self.download_nc, self.download_toml)
        main = pn.Column(
            pn.pane.Markdown("# anguilliform explore · the McMillen–Williams–Holmes swimmer"),
            pn.Row(self.progress, self.status, downloads),
            self.command,
            pn.pane.Bokeh(self.body.fig, sizing_mode="stretch_width"),
            self.player,
            pn.Row(self.passage, self.phase),
            self.table,
            sizing_mode="stretch_width",
        )
        if pn.state.curdoc is not None:
            pn.state.curdoc.title = "anguilliform explore"
        pn.state.add_periodic_callback(self.poll, period=POLL_MS)
        pn.state.on_session_destroyed(lambda ctx: self._forget())
        return pn.Row(side, main, sizing_mode="stretch_width")


def control_config(reading: str) -> Any:
    """The control's configuration with ``reading`` (what the server starts running at once)."""
    return controls.make_config("control", reading, controls.widget_values("control", reading))[0]
