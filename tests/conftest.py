import os
import signal

import pytest
from hypothesis import settings

from anguilliform import load_config
from anguilliform.numerics.kernel_cache import drop_stale_kernels

# the same examples on every run, so that a CI result is reproducible (HYPOTHESIS_PROFILE=explore
# draws new ones)
settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_configure(config):
    """Before any test compiles a kernel: an edited term must not run through a stale cached rhs
    (runs do this themselves; tests that call the kernels directly need it here)."""
    drop_stale_kernels()
    # A shell starts background jobs with SIGINT ignored, and runs keep an ignored SIGINT ignored
    # (driver/signals.py): the interrupt tests need the interpreter's own handler.
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def free_chain():
    """Config factory: no fluid, no damping, no drive (pure chain mechanics)."""

    def make(**over):
        base = {
            "fluid.enabled": False,
            "body.damping": 0.0,
            "drive.amplitude": 0.0,
            "simulation.method": "DOP853",
            "simulation.rtol": 1e-12,
            "simulation.atol": 1e-14,
        }
        base.update(over)
        return load_config("prescribed", base)

    return make
