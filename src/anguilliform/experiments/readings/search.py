"""The readings search on the sweep engine, and its ranked report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..._io import write_text_atomic
from .design import EXPERIMENTS, FITTED_LABEL, describe, reading_points, run_reading
from .overlays import write_overlay

__all__ = ["ranked_rows", "readings_search", "search_report", "sweep_readings"]


def readings_search(
    out: Path,
    *,
    quick: bool = False,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    limit: int | None = None,
) -> dict[str, int]:
    """Run (or resume) the search into ``out`` and write its ranked report; returns the counts.

    ``limit`` runs only the first ``limit`` design points (the rest stay to be resumed).
    """
    points = [{"reading.id": -1.0}, *reading_points(quick)]  # the defaults first, for reference
    if limit is not None:
        points = points[:limit]
    name = "readings-quick" if quick else "readings"
    counts = sweep_readings(name, points, out, jobs=jobs, scheduler=scheduler, progress=progress)
    search_report(out, quick=quick, total=len(reading_points(quick)) + 1)
    return counts


def sweep_readings(
    name: str,
    points: list[dict[str, Any]],
    out: Path,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> dict[str, int]:
    """Run (or resume) the control case under each point's reading (``reading.*`` keys, each
    recalibrated by :func:`run_reading`) on the sweep engine into ``out``; returns the counts."""
    from ..sweep import SweepSpec, run_sweep

    spec = SweepSpec(
        name=name,
        base="control",
        design="points",
        parameters={},
        points_list=points,
        meta_prefix="reading.",
    )
    return run_sweep(
        spec, out, jobs=jobs, scheduler=scheduler, progress=progress, runner=run_reading
    )


def ranked_rows(out: Path) -> list[dict[str, Any]]:
    """Finished readings from the journal, best first: most claims, then smallest distance."""
    from ..sweep import Journal

    rows = list(Journal(out).rows.values())
    ok = [r for r in rows if r["status"] == "ok"]
    ok.sort(key=lambda r: (-r["metrics"]["claims_reproduced"], r["metrics"]["ratio_distance"]))
    return ok + [r for r in rows if r["status"] != "ok"]


def search_report(
    out: Path,
    *,
    quick: bool = False,
    total: int | None = None,
    n_overlays: int = 3,
    overlay_dir: Path | None = None,
) -> Path:
    """Ranked table (``readings.md``, ``readings.csv``), figures, and the best readings' overlays."""
    from ...viz._save import save_png
    from ...viz.readings import plot_readings

    rows = ranked_rows(out)
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    pub = _published_ratios()
    exps = [e for e in ["control", *EXPERIMENTS[:-1]] if e in pub]
    header = ["rank", "reading", "c_ζ", "claims", "RMS Δratio", *exps]
    lines = [
        f"# Readings search{' (QUICK: a smoke test, not the search)' if quick else ''}\n",
        f"{len(rows)} of {total or len(rows)} readings finished: {len(ok)} calibrated and scored, "
        f"{len(failed)} failed. Each reading is recalibrated on its own (c_ζ root-found so that its "
        f"control ratio is 0.78), then every experiment is run. The best readings are "
        f"**{FITTED_LABEL}**: the package defaults stay the spec's reading.\n",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        "| – | published | – | – | – | " + " | ".join(f"{pub[e]:.2f}" for e in exps) + " |",
    ]
    csv = [
        ",".join(
            [
                "rank",
                "id",
                "reading",
                "status",
                "curvature_gain",
                "claims_reproduced",
                "ratio_distance",
                *(f"ratio_{e}" for e in exps),
                "error",
            ]
        )
    ]
    for i, r in enumerate(rows, 1):
        label = "defaults (spec)" if r["point"].get("reading.id") == -1 else describe(r["point"])
        lines.append(_markdown_row(i, label, r, exps))
        csv.append(_csv_row(i, label, r, exps))
    lines.append("")
    write_text_atomic(out / "readings.csv", "\n".join(csv) + "\n")
    if ok:
        save_png(plot_readings(ok, exps, pub), out / "readings.png", dpi=100)
        lines.append(
            "![Left: histogram of claims reproduced per reading; right: ratio per experiment of "
            "the five best readings against the published values](readings.png)\n\n"
            "*Left: how many claims each reading reproduces (red: the defaults). Right: the "
            "ratio per experiment of the five best readings (bars: analysis spread) against the "
            "published values (black squares).*\n"
        )
    if overlay_dir is not None:
        overlay_dir.mkdir(parents=True, exist_ok=True)
        best = [r for r in ok if r["point"].get("reading.id") != -1][:n_overlays]
        for k, r in enumerate(best):
            name = "best_fit" if k == 0 else f"fit_{k + 1}"
            write_overlay(overlay_dir / f"{name}.toml", name, r["point"], r)
            lines.append(f"Shipped as reading `{name}`: {describe(r['point'])}.\n")
    return write_text_atomic(out / "readings.md", "\n".join(lines))


def _published_ratios() -> dict[str, float]:
    """The published wave-speed ratio of each experiment the claims quote one for."""
    from ..claims import CLAIMS, Quantity

    return {
        p.experiment: p.published
        for c in CLAIMS
        for p in c.parts
        if isinstance(p, Quantity) and p.label == "ratio"
    }


def _markdown_row(i: int, label: str, r: dict[str, Any], exps: list[str]) -> str:
    m = r["metrics"]
    if r["status"] != "ok":
        return f"| {i} | {label} | failed | – | – | " + " | ".join("–" for _ in exps) + " |"
    vals = [f"{m.get(f'ratio.{e}'):.3f}" if m.get(f"ratio.{e}") is not None else "–" for e in exps]
    return (
        f"| {i} | {label} | {m['curvature_gain']:.3f} | {m['claims_reproduced']}/13 | "
        f"{m['ratio_distance']:.3f} | " + " | ".join(vals) + " |"
    )


def _csv_row(i: int, label: str, r: dict[str, Any], exps: list[str]) -> str:
    m = r["metrics"]
    return ",".join(
        [
            str(i),
            str(int(r["point"].get("reading.id", -1))),
            f'"{label}"',
            r["status"],
            f"{m.get('curvature_gain', float('nan')):.6g}",
            str(m.get("claims_reproduced", "")),
            f"{m.get('ratio_distance', float('nan')):.6g}",
            *(f"{m.get(f'ratio.{e}') or float('nan'):.6g}" for e in exps),
            '"' + r["error"].replace('"', "'")[:300] + '"',
        ]
    )
