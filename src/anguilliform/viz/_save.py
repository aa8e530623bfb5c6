"""Writing a figure: atomically (anguilliform._io.atomic_path), then closing it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._io import atomic_path

__all__ = ["save_png"]


def save_png(fig: Any, path: str | Path, *, dpi: int) -> Path:
    """Write ``fig`` to ``path`` as PNG (a crash leaves no half-written image), then close it."""
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    plt.close(fig)  # a no-op for a figure made without pyplot
    return Path(path)
