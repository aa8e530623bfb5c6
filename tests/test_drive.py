"""dopri5's and ark4's segments in compiled batches (numerics/drive.py) give bit for bit
the run of the per-segment loop: samples, final state, solver statistics, the step cap's partial
result, and an interrupt stops at a segment boundary with the
uninterrupted run's samples."""

import os
import signal

import numpy as np
import pytest

from anguilliform import SimulationError, SimulationInterrupted, load_config, simulate
from anguilliform.driver import loop as LOOP  # which methods run batched, the chunk size
from anguilliform.numerics import drive


def _both(monkeypatch, cfg, **kw):
    """The run batched (the default) and with the per-segment loop."""
    batched = simulate(cfg, **kw)
    monkeypatch.setattr(LOOP, "_BATCHED", ())
    looped = simulate(cfg, **kw)
    monkeypatch.undo()
    return batched, looped


def _same(a, b):
    for name in a.dataset.data_vars:
        np.testing.assert_array_equal(a.dataset[name].values, b.dataset[name].values, name)
    np.testing.assert_array_equal(a.dataset["time"].values, b.dataset["time"].values)
    for key in ("nfev", "n_segments", "last_step_s", "status", "method"):
        assert a.dataset.attrs[key] == b.dataset.attrs[key], key
    np.testing.assert_array_equal(
        a.dataset.attrs["cycle_speeds_m_per_s"], b.dataset.attrs["cycle_speeds_m_per_s"]
    )


@pytest.mark.parametrize(
    "preset, over",
    [
        ("control", {"simulation.t_end": 3.0}),  # stop='steady' checked at every cycle
        ("cpg", {"simulation.t_end": 1.5}),
        ("freq_2hz", {"simulation.t_end": 1.0, "simulation.output_interval": 0.0123}),
    ],
)
def test_batched_run_is_the_per_segment_run(monkeypatch, preset, over):
    batched, looped = _both(monkeypatch, load_config(preset, over))
    assert batched.dataset.attrs["method"] == "dopri5"
    _same(batched, looped)


def test_batched_run_resumed_every_three_attempts(monkeypatch):
    cfg = load_config("control", {"simulation.t_end": 1.0, "simulation.stop": "t_end"})
    monkeypatch.setattr(LOOP, "_CHUNK_STEPS", 3)
    batched = simulate(cfg)
    monkeypatch.setattr(LOOP, "_BATCHED", ())
    looped = simulate(cfg)
    _same(batched, looped)


def test_batched_restart_is_the_per_segment_restart(monkeypatch):
    first = simulate(load_config("control", {"simulation.t_end": 1.0}))
    cfg = load_config("control", {"simulation.t_end": 2.0, "simulation.stop": "t_end"})
    batched, looped = _both(monkeypatch, cfg, initial=first)
    _same(batched, looped)


def _step_cap_both(monkeypatch, cfg):
    """The step-cap errors of the batched run and of the per-segment loop, checked equal."""
    errors = []
    for batched in (True, False):
        if not batched:
            monkeypatch.setattr(LOOP, "_BATCHED", ())
        cap = cfg.simulation.max_steps
        with pytest.raises(SimulationError, match=rf"simulation\.max_steps = {cap}") as info:
            simulate(cfg)
        errors.append(info.value)
    assert str(errors[0]) == str(errors[1]) and errors[0].time == errors[1].time
    _same(errors[0].partial, errors[1].partial)
    return errors


def _interrupted_after_two_calls(monkeypatch, cfg, name):
    """The run interrupted (SIGINT) while the second call of the batch driver ``name`` runs, and
    the uninterrupted run; the flag is seen when the compiled call returns."""
    full = simulate(cfg)
    real = getattr(drive, name)
    calls = [0]

    def interrupted_after_two(*args):
        out = real(*args)
        calls[0] += 1
        if calls[0] == 2:
            os.kill(os.getpid(), signal.SIGINT)
        return out

    monkeypatch.setattr(drive, name, interrupted_after_two)
    with pytest.raises(SimulationInterrupted) as info:
        simulate(cfg)
    part = info.value.partial.dataset
    n = part["time"].size
    np.testing.assert_array_equal(part["phi"].values, full.dataset["phi"].values[:n])
    return info.value, n, full.dataset["time"].size, calls[0]


def test_batched_step_cap_gives_the_same_partial_result(monkeypatch):
    cfg = load_config(
        "control",
        {"simulation.t_end": 2.0, "simulation.max_steps": 40, "simulation.method": "dopri5"},
    )
    _step_cap_both(monkeypatch, cfg)


def test_interrupt_inside_a_batch_stops_at_a_segment_boundary(monkeypatch):
    cfg = load_config("control", {"simulation.t_end": 2.0, "simulation.stop": "t_end"})
    exc, n, n_full, _ = _interrupted_after_two_calls(monkeypatch, cfg, "dopri5_segments")
    assert 0 < exc.time < 2.0 and 1 < n < n_full


# ark4 at N = 30 (auto picks it from N ~ 35 for the muscle drive): hundreds of segments per second
_ARK = {"simulation.n_links": 30, "simulation.method": "ark4", "simulation.stop": "t_end"}


@pytest.mark.parametrize(
    "preset, over",
    [
        ("control", {"simulation.t_end": 2.0}),
        ("prescribed", {"simulation.t_end": 1.0, "simulation.output_interval": 0.0123}),
        ("control", {"simulation.t_end": 3.0, "simulation.stop": "steady"}),
    ],
)
def test_ark4_batched_run_is_the_per_segment_run(monkeypatch, preset, over):
    batched, looped = _both(monkeypatch, load_config(preset, {**_ARK, **over}))
    assert batched.dataset.attrs["method"] == "ark4"
    _same(batched, looped)


def test_ark4_batches_return_every_chunk(monkeypatch):
    """A chunk of 6 evaluations: back in Python after every segment, the same run."""
    cfg = load_config("control", {**_ARK, "simulation.t_end": 1.0})
    calls = []
    real = drive.ark4_segments

    def counted(*args):
        out = real(*args)
        calls.append(out.at.i_seg - args[1].i_seg)  # segments finished by this call
        return out

    monkeypatch.setattr(LOOP, "_CHUNK_STEPS", 1)
    monkeypatch.setattr(drive, "ark4_segments", counted)
    batched = simulate(cfg)
    assert max(calls) == 1 and len(calls) == batched.dataset.attrs["n_segments"]
    monkeypatch.setattr(LOOP, "_BATCHED", ())
    _same(batched, simulate(cfg))


def test_ark4_batched_step_cap_gives_the_same_partial_result(monkeypatch):
    # at rtol 1e-6 (given: not ark4's looser default) a later segment needs more than 30 steps
    over = {**_ARK, "simulation.t_end": 2.0, "simulation.max_steps": 30, "simulation.rtol": 1e-6}
    errors = _step_cap_both(monkeypatch, load_config("control", over))
    assert errors[0].time > 0.05  # a later segment, not the first, hit the cap


def test_ark4_interrupt_inside_a_batch_stops_at_a_segment_boundary(monkeypatch):
    cfg = load_config("control", {**_ARK, "simulation.t_end": 2.0})
    monkeypatch.setattr(LOOP, "_CHUNK_STEPS", 20)
    exc, n, n_full, calls = _interrupted_after_two_calls(monkeypatch, cfg, "ark4_segments")
    # inside the first cycle: the flag is seen after a chunk, not only at a cycle boundary
    assert 0 < exc.time < 1.0 and 1 < n < n_full
    assert calls == 2


def test_ark4_batched_restart_is_the_per_segment_restart(monkeypatch):
    first = simulate(load_config("control", {**_ARK, "simulation.t_end": 1.0}))
    cfg = load_config("control", {**_ARK, "simulation.t_end": 2.0})
    batched, looped = _both(monkeypatch, cfg, initial=first)
    assert batched.dataset.attrs["method"] == "ark4"
    _same(batched, looped)
