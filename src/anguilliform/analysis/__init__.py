"""Metrics of result datasets: swimming, waves and their analysis variants, phase lags, muscle
work (spec §9), and the reactive fluid's momentum and energy budgets."""

from .metrics import METRIC_UNITS, compute_metrics

__all__ = ["METRIC_UNITS", "compute_metrics"]
