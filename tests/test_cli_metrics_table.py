"""The metrics table of ``anguilliform run``: every name, value and unit printed in full, however
narrow the terminal (a name cut to "spline_two_cycles_t_on…" cannot be looked up)."""

from __future__ import annotations

import pytest

from anguilliform.analysis.metrics import METRIC_UNITS
from anguilliform.analysis.waves import VARIANTS
from anguilliform.cli._common import print_metrics


@pytest.mark.parametrize("columns", ["40", "80", "200"])
def test_every_metric_name_printed_in_full(capsys, monkeypatch, columns):
    monkeypatch.setenv("COLUMNS", columns)
    metrics = {k: -1.23456789e-5 for k in METRIC_UNITS if k != "wave_speed_ratio_variants"}
    metrics["wave_speed_ratio_variants"] = {v: 0.987654321 for v in VARIANTS}
    metrics["notes"] = {"turning_radius": "not a turn"}
    print_metrics(metrics, "control -> control.nc")
    text = capsys.readouterr().out
    assert "…" not in text
    rows: list[list[str]] = []  # [name, value, unit]; a folded name's lines joined
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("│").split("│")]
        if len(cells) != 3 or not line.startswith("│"):
            continue
        if cells[1:] == ["", ""] and rows:
            rows[-1][0] += cells[0]
        else:
            rows.append(cells)
    by_name = {r[0]: r[1:] for r in rows}
    names = [k for k in metrics if k not in ("notes", "wave_speed_ratio_variants")]
    names += [f"wave_speed_ratio_variants.{v}" for v in VARIANTS]
    assert set(names) <= set(by_name)
    lines = [line for line in text.splitlines() if line.startswith("│")]
    if columns == "80":  # the default width of a pipe: one line per metric, none folded
        assert len(lines) == len(names) and max(len(line) for line in lines) <= 80
    for name in names:
        base = name.split(".")[0]
        value = "0.987654" if base == "wave_speed_ratio_variants" else "-1.23457e-05"
        assert by_name[name] == [value, METRIC_UNITS.get(base, "")]
    assert "note: turning_radius: not a turn" in text


def test_a_run_without_metrics_prints_an_empty_table_and_its_notes(capsys):
    print_metrics({"notes": {"swim_speed": "the run stopped before a cycle"}}, "empty")
    text = capsys.readouterr().out
    assert "metric" in text and "note: swim_speed: the run stopped before a cycle" in text
