"""The readings search's figure: claims reproduced per reading, and the best readings' ratios."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_readings"]


def plot_readings(
    ok: Sequence[dict[str, Any]], exps: Sequence[str], published: dict[str, float]
) -> Figure:
    """Left: histogram of the claims (of 13) each scored reading reproduces, the defaults marked.
    Right: the wave-speed ratio per experiment of the five best readings (bars: the analysis
    range) against the published values.

    ``ok``: the scored journal rows, best first; the defaults are the row with ``reading.id``
    -1."""
    fig = Figure(figsize=(11, 4))
    a1, a2 = fig.subplots(1, 2)
    counts = [r["metrics"]["claims_reproduced"] for r in ok]
    a1.hist(counts, bins=np.arange(-0.5, 14), color="0.5")
    d = next((r for r in ok if r["point"].get("reading.id") == -1), None)
    if d is not None:
        a1.axvline(d["metrics"]["claims_reproduced"], color="C3", label="defaults")
        a1.legend(fontsize=8)
    a1.set_xlabel("claims reproduced (of 13)")
    a1.set_ylabel("readings")
    x = np.arange(len(exps))
    a2.plot(x, [published[e] for e in exps], "ks", ms=8, label="published")
    for k, r in enumerate(ok[:5]):
        m = r["metrics"]
        lo = [m.get(f"ratio_min.{e}") or np.nan for e in exps]
        hi = [m.get(f"ratio_max.{e}") or np.nan for e in exps]
        v = [m.get(f"ratio.{e}") or np.nan for e in exps]
        a2.errorbar(
            x + 0.08 * (k + 1),
            v,
            yerr=[np.subtract(v, lo), np.subtract(hi, v)],
            fmt="o",
            ms=4,
            capsize=2,
            label=f"#{k + 1}: {m['claims_reproduced']}/13",
        )
    if d is not None:
        a2.plot(
            x - 0.08,
            [d["metrics"].get(f"ratio.{e}") or np.nan for e in exps],
            "x",
            color="C3",
            label="defaults",
        )
    a2.set_xticks(x, exps, rotation=40, fontsize=7)
    a2.set_ylabel("wave-speed ratio")
    a2.legend(fontsize=6)
    fig.tight_layout()
    return fig
