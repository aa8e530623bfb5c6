"""Which runs restart each segment from the step proposed after the previous segment's first
step (the square-wave muscle drive, whose segments end at stimulus switches) and which from the
step carried over from the segment's end (``numerics.control.restarts_at_switches``)."""

from __future__ import annotations

import numpy as np
import pytest

from anguilliform import Swimmer, load_config
from anguilliform.numerics.control import restarts_at_switches


@pytest.mark.parametrize(
    "preset, switches",
    [("control", True), ("no_fluid", True), ("prescribed", False), ("cpg", False),
     ("cpg_feedback", False)],
)  # fmt: skip
def test_the_restart_follows_where_segments_end(preset, switches):
    sw = Swimmer.from_config(load_config(preset))
    p = sw.kernel_args(np.zeros(2 * sw.n_act))
    assert restarts_at_switches.py_func(p) is switches
