"""The physics: the swimmer's geometry, state layout, compiled force kernels, muscles and
activation (spec §1-§8b). Imports only ``config`` and ``units`` from above it."""

from .state import StateLayout
from .swimmer import Swimmer, state_labels

__all__ = ["StateLayout", "Swimmer", "state_labels"]
