"""The animation (viz/animation.py): its geometry in body lengths, the stepping camera, blitting
against a full redraw, the GIF's palette and the written file."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from PIL import Image

from anguilliform import load_config, simulate
from anguilliform.viz import animation as A
from anguilliform.viz.plotting import animate, centreline


@pytest.fixture(scope="module")
def run():
    """A muscle-driven run of 1.5 s, sampled every 10 ms."""
    over = {"simulation.t_end": 1.5, "simulation.stop": "t_end", "simulation.output_interval": 0.01}
    return simulate(load_config("control", over))


def test_frames_in_body_lengths(run):
    fr = A.frames_of(run, every=7)
    ds, cfg = run.dataset, run.config
    length, n = cfg.body.length, cfg.simulation.n_links
    assert fr.body.shape == (len(range(0, ds.sizes["time"], 7)), n + 1, 2)
    # consecutive points are one link apart: h / L = 1 / N body lengths, at every frame
    np.testing.assert_allclose(np.linalg.norm(np.diff(fr.body, axis=1), axis=-1), 1 / n, rtol=1e-9)
    for k in (0, len(fr.t) // 2, len(fr.t) - 1):  # the plots' centreline, divided by L
        i = int(fr.sample[k])
        np.testing.assert_allclose(fr.body[k], centreline(ds, i, length / n) / length, atol=1e-12)
    np.testing.assert_allclose(fr.com[:, 0], ds["com_x"].values[fr.sample] / length)
    # the two sides' muscles lie symmetrically about the centreline, MUSCLE_OFFSET (at most) off
    assert fr.muscles is not None and fr.active is not None
    seg = 0.5 * (fr.muscles[:, 0] + fr.muscles[:, 1])
    np.testing.assert_allclose(seg[:, :, 1], fr.body[:, 1:-1], atol=1e-12)  # the joints
    half = np.linalg.norm(fr.muscles[:, 1] - fr.muscles[:, 0], axis=-1) / 2
    assert np.all(half <= A.MUSCLE_OFFSET + 1e-12) and np.all(half > 0.9 * A.MUSCLE_OFFSET)
    np.testing.assert_array_equal(fr.active, ds["activation"].values[fr.sample] > 0.5)


def test_camera_keeps_the_body_in_view_and_steps_rarely(run):
    fr = A.frames_of(run, every=1)
    centres = A.camera_centres(fr.com, fr.t)
    d = np.abs(fr.com - centres)
    assert np.all(d[:, 0] <= A.RECENTRE_X) and np.all(d[:, 1] <= A.RECENTRE_Y)
    reach = np.abs(fr.body - centres[:, None, :]).max(axis=1)  # the body's farthest point
    assert np.all(reach[:, 0] < A.HALF_WIDTH) and np.all(reach[:, 1] < A.HALF_HEIGHT)
    steps = np.count_nonzero(np.any(np.diff(centres, axis=0) != 0, axis=1))
    travelled = np.sum(np.linalg.norm(np.diff(fr.com, axis=0), axis=1))
    # a recentring gains at least RECENTRE_X - LEAD of travel before the next (in x)
    assert steps <= 1 + travelled / (A.RECENTRE_X - A.LEAD)


def test_blitted_frame_equals_a_full_redraw(run):
    """Frames drawn over the cached background leave nothing of the frames before them."""
    fr = A.frames_of(run, every=3)
    centres = A.camera_centres(fr.com, fr.t)
    k = len(fr.t) - 1
    assert np.array_equal(centres[k], centres[k - 5])  # the last frames share a background
    blit = A._Scene(run.config.name, muscles=True)
    for j in range(k + 1):
        last = blit.frame(fr, j, centres[j], trail=3.0)
    full = A._Scene(run.config.name, muscles=True)
    full.frame(fr, k, centres[k], trail=3.0)  # sets the artists' data
    for artist in full.artists:
        artist.set_animated(False)
    full.canvas.draw()
    redrawn = np.asarray(full.canvas.buffer_rgba())
    assert np.count_nonzero(np.any(last != redrawn, axis=-1)) == 0


def test_time_stamp_gives_the_distance_travelled(run):
    """The stamp's distance is the centre of mass's displacement from the first sample, in BL."""
    fr = A.frames_of(run, every=3)
    k = len(fr.t) - 1
    scene = A._Scene(run.config.name, muscles=True)
    scene.frame(fr, k, A.camera_centres(fr.com, fr.t)[k], trail=3.0)
    ds, length = run.dataset, run.config.body.length
    i = int(fr.sample[k])
    dx = float(ds["com_x"][i] - ds["com_x"][0])
    dy = float(ds["com_y"][i] - ds["com_y"][0])
    moved = np.hypot(dx, dy) / length
    assert moved > 0.01  # the swimmer has gone somewhere
    assert scene.clock.get_text().endswith(f"COM moved {moved:.3f} BL")


def test_palette_holds_the_drawn_colours(run):
    fr = A.frames_of(run, every=10)
    centres = A.camera_centres(fr.com, fr.t)
    scene = A._Scene(run.config.name, muscles=True)
    rgba = scene.frame(fr, len(fr.t) // 2, centres[len(fr.t) // 2], trail=3.0)
    rgb = Image.fromarray(np.ascontiguousarray(rgba[..., :3]))
    mapped = rgb.quantize(palette=A.gif_palette(), dither=Image.Dither.NONE).convert("RGB")
    err = np.abs(np.asarray(mapped, dtype=int) - np.asarray(rgb, dtype=int)).max(axis=-1)
    assert len(A.gif_palette().getpalette()) // 3 <= 256
    assert err.mean() < 1.0  # grey levels of 255
    assert np.mean(err > 24) < 1e-3  # a blend of three colours, rarely


def test_gif_written_frames_and_timing(run, tmp_path):
    path = tmp_path / "swim.gif"
    n = animate(run, path, fps=25, every=10, progress=True)
    assert n == len(range(0, run.dataset.sizes["time"], 10))
    with Image.open(path) as im:
        assert im.n_frames == n
        assert im.info["loop"] == 0 and im.info["duration"] == 40  # 1000 / fps ms
        assert im.size == (540, 360)
    assert [p.name for p in tmp_path.iterdir()] == ["swim.gif"]  # no temporary file left


def _has_mp4_writer() -> bool:
    from anguilliform.cli.figures import _mp4_writer

    return _mp4_writer()


@pytest.mark.skipif(
    importlib.util.find_spec("imageio") is None or not _has_mp4_writer(),
    reason="no MP4 writer (pip install imageio-ffmpeg, or av)",
)
def test_mp4_written(run, tmp_path):
    import imageio.v3 as iio

    path = tmp_path / "swim.mp4"
    n = animate(run, path, fps=20, every=10)
    frames = iio.imread(path, index=None)
    assert frames.shape[0] == n and frames.shape[1:3] == (360, 540)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"fps": 0}, r"fps = 0: .*1\.\.120"),
        ({"every": 0}, r"every = 0: .*>= 1"),
        ({"trail": -1.0}, r"trail = -1\.0: .*>= 0 s"),
    ],
)
def test_bad_arguments_are_refused_before_any_work(run, tmp_path, kw, match):
    with pytest.raises(ValueError, match=match):
        animate(run, tmp_path / "swim.gif", **kw)
    assert not list(tmp_path.iterdir())


def test_the_snapshot_frame_follows_the_body_axis_not_a_sideways_drift(run):
    """The snapshots' swimming direction is the body's mean axis over the last cycle: within a
    few degrees of the centre of mass's travel for this swimmer, and unmoved by a sideways drift
    of the whole body larger than its forward travel (a slow swimmer's case)."""
    from types import SimpleNamespace

    from anguilliform.viz.plotting import _swim_frame

    ds, cfg = run.dataset, run.config
    c0, e, nrm, t0, t1 = _swim_frame(run)
    d = np.array([ds["com_x"].values[-1], ds["com_y"].values[-1]]) - c0
    assert np.degrees(np.arccos(d @ e / np.hypot(*d))) < 10
    assert e @ nrm == pytest.approx(0.0, abs=1e-15)
    t = ds["time"].values
    drift = 3 * np.hypot(*d) * (t - t[0]) / (t1 - t0)  # (time,), along the normal
    moved = ds.copy(deep=True)
    moved["com_x"] = ds["com_x"] + drift * nrm[0]
    moved["com_y"] = ds["com_y"] + drift * nrm[1]
    moved["x"] = ds["x"] + (drift * nrm[0])[:, None]
    moved["y"] = ds["y"] + (drift * nrm[1])[:, None]
    _, e2, _, _, _ = _swim_frame(SimpleNamespace(dataset=moved, config=cfg))
    np.testing.assert_allclose(e2, e, atol=1e-12)
