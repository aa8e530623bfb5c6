"""Shared helpers for the tests."""

import shutil

import numpy as np

#: Debian's headless Chromium, or None, and the flags that keep it off the closed network
CHROMIUM = next(
    (p for p in ("chromium", "chromium-browser", "google-chrome") if shutil.which(p)), None
)
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def bent_spinning_state(sw, seed=0):
    """A bent, spinning, drifting initial state for a Swimmer ``sw`` (no muscles)."""
    rng = np.random.default_rng(seed)
    n = sw.n
    y = sw.initial_state()
    y[2 : n + 2] = 0.4 * np.sin(np.linspace(0, 3, n)) + 0.05 * rng.standard_normal(n)
    y[n + 2] = 0.01
    y[n + 3] = -0.02
    y[n + 4 : 2 * n + 4] = 0.5 + 0.3 * np.cos(np.linspace(0, 4, n))
    return y
