"""The animation of a run (``anguilliform animate``): the body in the lab frame, its stimulated
muscles coloured, the centre-of-mass trail (over the flow's vorticity for a run in Navier-Stokes
water, :mod:`.flow`: the snapshot nearest each frame's time), streamed frame by frame to a GIF or
MP4 writer.

Speed: the artists are made once and updated in place, and the axes (ticks, labels, title) are
drawn only when the camera moves. The camera steps: it stays put while the centre of mass is in
the middle of the view and then recentres ahead of it, so that between steps a frame is the cached
background with the moving artists drawn over it (blitting, on matplotlib's Agg canvas).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from .._io import atomic_path
from .flow import Wake, draw_wake, nearest, wake_of

if TYPE_CHECKING:
    from ..driver import Result

__all__ = ["animate"]

#: Half the width and height of the view, in body lengths.
HALF_WIDTH, HALF_HEIGHT = 1.25, 0.75
#: The camera recentres when the centre of mass is this far (BL) from the view's centre in x or y.
RECENTRE_X, RECENTRE_Y = 0.45, 0.25
#: ... and puts the new centre this far (BL) ahead of the centre of mass, along its mean velocity.
LEAD = 0.35
#: The muscles are drawn this far (BL) beside the centreline, left (red) and right (blue).
MUSCLE_OFFSET = 0.02
#: Every colour drawn: background, text and head, body, left and right muscles, trail.
COLOURS = ("white", "black", "0.2", "tab:red", "tab:blue", "tab:green")


class Frames(NamedTuple):
    """A run's drawing, in body lengths (BL) and seconds, at the animated samples only."""

    t: np.ndarray  # (n_f,) s
    body: np.ndarray  # (n_f, N + 1, 2): head end, joints, tail end
    muscles: np.ndarray | None  # (n_f, 2, N - 1, 3, 2): per side and joint, 3 points
    active: np.ndarray | None  # (n_f, 2, N - 1) bool: stimulated (activation > 0.5)
    com: np.ndarray  # (n_f, 2): centre of mass
    t_all: np.ndarray  # (n_t,) every sample's time, for the trail
    com_all: np.ndarray  # (n_t, 2)
    sample: np.ndarray  # (n_f,) the frames' sample indices


def frames_of(res: Result, every: int) -> Frames:
    """Every ``every``-th sample of ``res`` as drawing coordinates (all frames at once, numpy)."""
    ds, cfg = res.dataset, res.config
    length = cfg.body.length
    h = length / cfg.simulation.n_links
    idx = np.arange(0, ds.sizes["time"], max(1, every))
    x, y, phi = (np.asarray(ds[k].values)[idx] for k in ("x", "y", "phi"))
    c, s = np.cos(phi), np.sin(phi)
    ends = np.stack([x - 0.5 * h * c, y - 0.5 * h * s], -1)  # each link's head-side end
    tail = np.stack([x[:, -1] + 0.5 * h * c[:, -1], y[:, -1] + 0.5 * h * s[:, -1]], -1)
    body = np.concatenate([ends, tail[:, None]], 1) / length
    muscles = active = None
    if "activation" in ds:
        # joint j's muscles span links j and j + 1, offset along their mean normal
        seg = np.stack([body[:, :-2], body[:, 1:-1], body[:, 2:]], 2)  # (n_f, N - 1, 3, 2)
        nrm = 0.5 * (np.stack([-s[:, :-1], c[:, :-1]], -1) + np.stack([-s[:, 1:], c[:, 1:]], -1))
        off = MUSCLE_OFFSET * nrm[:, :, None, :]
        muscles = np.stack([seg - off, seg + off], 1)  # side 0 (left) on the minus side
        active = np.asarray(ds["activation"].values)[idx] > 0.5
    com_all = np.stack([ds["com_x"].values, ds["com_y"].values], -1) / length
    t_all = np.asarray(ds["time"].values)
    return Frames(t_all[idx], body, muscles, active, com_all[idx], t_all, com_all, idx)


def camera_centres(com: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The view's centre (BL) at each frame: fixed until the centre of mass ``com`` (n_f, 2)
    leaves the middle of the view, then recentred ``LEAD`` ahead of it along its velocity over
    the last second (times ``t``, s)."""
    centres = np.empty_like(com)
    centre = com[0].copy()
    for k in range(len(com)):
        d = com[k] - centre
        if abs(d[0]) > RECENTRE_X or abs(d[1]) > RECENTRE_Y:
            back = int(np.searchsorted(t, t[k] - 1.0))
            v = com[k] - com[back]
            speed = float(np.hypot(*v))
            centre = com[k] + (LEAD * v / speed if speed > 0 else 0.0)
        centres[k] = centre
    return centres


class _Scene:
    """The figure on its own Agg canvas, its moving artists, and the cached background."""

    def __init__(self, name: str, muscles: bool, wake: Wake | None = None) -> None:
        self.fig = Figure(figsize=(6, 4), dpi=90)
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.ax = self.fig.subplots()
        ax.set_aspect("equal")
        ax.set_xlabel("x (body lengths)")
        ax.set_ylabel("y (body lengths)")
        ax.set_title(
            f"{name}   (red: left muscles on, blue: right; green: COM path)"
            if muscles
            else f"{name}   (green: COM path)",
            fontsize=8,
        )
        white, black, grey, red, blue, green = COLOURS
        self.fig.set_facecolor(white)
        # drawn in this order (zorder): body, head, muscles over the body, trail, time stamp
        (self.body,) = ax.plot([], [], color=grey, lw=2, zorder=2.0, animated=True)
        (self.head,) = ax.plot([], [], "o", color=black, ms=4, zorder=2.1, animated=True)
        self.sides = [
            LineCollection([], colors=col, linewidths=3, zorder=2.2, animated=True)
            for col in (red, blue)
        ]
        for lines in self.sides:
            ax.add_collection(lines)
        (self.trail,) = ax.plot([], [], color=green, lw=1, zorder=2.3, animated=True)
        self.clock = ax.text(
            0.02, 0.95, "", transform=ax.transAxes, fontsize=8, zorder=3.0, animated=True
        )
        self.artists = [self.body, self.head, *self.sides, self.trail, self.clock]
        self.wake, self.image = wake, None
        if wake is not None:  # the flow's vorticity under the body, in body lengths
            self.image = draw_wake(ax, wake, 0, zorder=1.0, animated=True)
            self.fig.colorbar(self.image, ax=ax, label="vorticity (1/s)", shrink=0.7)
            self.artists.insert(0, self.image)
        self.centre: np.ndarray | None = None
        self.background: Any = None

    def frame(self, fr: Frames, k: int, centre: np.ndarray, trail: float) -> np.ndarray:
        """Frame ``k``: the canvas's RGBA buffer (height, width, 4), uint8, valid until the next
        frame is drawn."""
        if self.centre is None or not np.array_equal(centre, self.centre):
            self.ax.set_xlim(centre[0] - HALF_WIDTH, centre[0] + HALF_WIDTH)
            self.ax.set_ylim(centre[1] - HALF_HEIGHT, centre[1] + HALF_HEIGHT)
            self.canvas.draw()  # everything but the animated artists
            self.background = self.canvas.copy_from_bbox(self.fig.bbox)
            self.centre = centre
        else:
            self.canvas.restore_region(self.background)
        i = int(fr.sample[k])
        lo = int(np.searchsorted(fr.t_all, fr.t_all[i] - trail))
        self.trail.set_data(fr.com_all[lo : i + 1, 0], fr.com_all[lo : i + 1, 1])
        self.body.set_data(fr.body[k, :, 0], fr.body[k, :, 1])
        self.head.set_data(fr.body[k, :1, 0], fr.body[k, :1, 1])
        if fr.muscles is not None and fr.active is not None:
            for side, lines in enumerate(self.sides):
                lines.set_segments(list(fr.muscles[k, side][fr.active[k, side]]))
        # the distance travelled, readable where the trail is hidden under a slow swimmer's body
        moved = float(np.hypot(*(fr.com_all[i] - fr.com_all[0])))
        self.clock.set_text(f"t = {fr.t[k]:6.2f} s   COM moved {moved:.3f} BL")
        if self.wake is not None and self.image is not None:
            j = nearest(self.wake.t, fr.t[k])  # the snapshot nearest the frame's time
            x, y = self.wake.x[j], self.wake.y
            hx, hy = 0.5 * (x[1] - x[0]), 0.5 * (y[1] - y[0])
            self.image.set_data(self.wake.w[j].T)
            self.image.set_extent((x[0] - hx, x[-1] + hx, y[0] - hy, y[-1] + hy))
        for artist in self.artists:
            self.fig.draw_artist(artist)
        return np.asarray(self.canvas.buffer_rgba())


def _rendered(res: Result, every: int, trail: float, bar: Any) -> Iterator[np.ndarray]:
    fr = frames_of(res, every)
    centres = camera_centres(fr.com, fr.t)
    wake = None
    if "vorticity" in res.dataset and res.dataset.sizes["flow_time"]:
        w = wake_of(res.dataset)
        length = res.config.body.length
        wake = w._replace(x=w.x / length, y=w.y / length)
    scene = _Scene(res.config.name, fr.muscles is not None, wake)
    for k in range(len(fr.t)):
        yield scene.frame(fr, k, centres[k], trail)
        if bar is not None:
            bar.update(advance=1)


def gif_palette() -> Any:
    """A PIL palette image of the drawn colours and their blends, pairwise in 16 steps: Agg's
    antialiasing mixes a line's colour with what lies beneath, so every pixel is near one of them
    (225 colours of GIF's 256)."""
    from PIL import Image

    base = [np.array(to_rgb(c)) for c in COLOURS]
    mixes = [
        (1 - w) * a + w * b
        for a, b in itertools.combinations(base, 2)
        for w in np.linspace(0.0, 1.0, 17)[1:-1]
    ]
    rgb = np.unique(np.round(255 * np.array(base + mixes)).astype(np.uint8), axis=0)
    palette = Image.new("P", (1, 1))
    palette.putpalette(rgb.ravel().tolist())
    return palette


def _write_gif(tmp: Path, frames: Iterator[np.ndarray], fps: int) -> int:
    """Pillow's GIF writer, fed one frame at a time, each mapped to the palette of the drawn
    colours (:func:`gif_palette`, nearest colour, no dithering)."""
    from PIL import Image

    palette = gif_palette()
    count = 0

    def images() -> Iterator[Any]:
        nonlocal count
        for rgba in frames:
            count += 1
            height, width = rgba.shape[:2]
            rgb = Image.frombuffer("RGBA", (width, height), rgba, "raw", "RGBA", 0, 1).convert(
                "RGB"
            )
            yield rgb.quantize(palette=palette, dither=Image.Dither.NONE)

    stream = images()
    first = next(stream)
    first.save(tmp, format="GIF", save_all=True, append_images=stream, duration=1000 / fps, loop=0)
    return count


def _write_mp4(tmp: Path, frames: Iterator[np.ndarray], fps: int) -> int:
    """H.264 (yuv420p), one frame at a time: through PyAV when installed, else imageio-ffmpeg."""
    import importlib.util

    count = 0
    if importlib.util.find_spec("av") is not None:
        import imageio.v3 as iio

        with iio.imopen(tmp, "w", extension=".mp4", plugin="pyav", container="mp4") as file:
            file.init_video_stream("libx264", fps=fps)
            for rgba in frames:
                file.write_frame(np.ascontiguousarray(rgba[..., :3]))
                count += 1
        return count
    import imageio_ffmpeg

    writer = None
    for rgba in frames:
        if writer is None:
            height, width = rgba.shape[:2]
            writer = imageio_ffmpeg.write_frames(
                str(tmp),
                (width, height),
                fps=fps,
                codec="libx264",
                macro_block_size=2,
                output_params=["-f", "mp4"],  # the temporary file's name says no format
            )
            writer.send(None)  # start the encoder
        writer.send(np.ascontiguousarray(rgba[..., :3]))
        count += 1
    if writer is not None:
        writer.close()
    return count


def animate(
    res: Result,
    path: Any,
    *,
    fps: int = 20,
    every: int = 1,
    trail: float = 3.0,
    progress: bool = False,
) -> int:
    """Write an animation (GIF, or MP4 when an ffmpeg writer is installed) of the body in the lab
    frame, in body lengths, with the stimulated muscles coloured on each side, the centre-of-mass
    path trailing ``trail`` seconds, and a time stamp with the distance the centre of mass has
    moved since the first sample; every ``every``-th output sample is a frame, shown at ``fps``
    frames per second. ``progress``: a progress bar over the frames. The file is
    written atomically (streamed to a temporary file beside it). Returns the number of frames.
    ValueError, before any work, for ``fps`` outside 1..120, ``every`` < 1 or ``trail`` < 0 s."""
    from ..driver.progress import ProgressBar

    if not 1 <= fps <= 120:
        raise ValueError(f"fps = {fps}: frames per second must be in 1..120")
    if every < 1:
        raise ValueError(f"every = {every}: the sample step must be >= 1")
    if not trail >= 0.0:
        raise ValueError(f"trail = {trail}: the trail's duration must be >= 0 s")

    n = len(range(0, res.dataset.sizes["time"], max(1, every)))
    bar = ProgressBar("animating", n, delay=1.0, transient=True) if progress else None
    try:
        frames = _rendered(res, every, trail, bar)
        with atomic_path(path) as tmp:
            write = _write_mp4 if str(path).endswith(".mp4") else _write_gif
            count = write(tmp, frames, fps)
    finally:
        if bar is not None:
            bar.close()
    return count
