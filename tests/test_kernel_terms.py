"""The right-hand side compiles only the terms a configuration switches on (model/term.py,
docs/performance.md "First run"): a structural check by numba's dispatcher signatures in a fresh
process with an empty JIT cache, not a timing."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

from anguilliform import Swimmer, load_config
from anguilliform.model import rhs
from anguilliform.model.fluid import ReactiveParams
from anguilliform.model.prescribed import PrescribedParams

#: The compiled helpers of each term's kernel (the kernels themselves are inlined into the
#: generated sequence, so they have no dispatcher signatures of their own).
HELPERS = {
    "taylor": "anguilliform.model.fluid:taylor_forces",
    "prescribed": "anguilliform.model.prescribed:add_prescribed_curvature",
    "cpg": "anguilliform.model.cpg:cpg_stimulus",
    "muscles": "anguilliform.model.muscle:solve_pdot",
    "reactive": "anguilliform.model.fluid:reactive_forces",
}

_PROBE = """
import importlib, json, sys
import numpy as np
from anguilliform import Swimmer, load_config
from anguilliform.model.rhs import rhs_kernel
from anguilliform.numerics.kernel_cache import rhs_cached
sw = Swimmer.from_config(load_config(sys.argv[1]))
p = sw.kernel_args(np.zeros(2 * sw.n_act))
before = rhs_cached(p)
dy = rhs_kernel(0.0, sw.initial_state(), p)
helpers = json.loads(sys.argv[2])
out = {"cached before": before, "cached after": rhs_cached(p)}
for term, where in helpers.items():
    module, name = where.split(":")
    out[term] = len(getattr(importlib.import_module(module), name).signatures)
print(json.dumps(out))
"""


def _compiled_helpers(preset: str, tmp_path) -> dict[str, Any]:
    """{term: number of compiled signatures of its helper} after one rhs call of ``preset``'s
    swimmer in a fresh process on an empty cache, and ``rhs_cached`` before and after it."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / f"cache-{preset}")}
    run = subprocess.run(
        [sys.executable, "-c", _PROBE, preset, json.dumps(HELPERS)],
        capture_output=True, text=True, env=env, timeout=600, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.splitlines()[-1])


def test_a_switched_off_term_gets_its_off_type_with_the_same_fields() -> None:
    sw = Swimmer.from_config(load_config("control"))
    terms = rhs.build_params(sw, np.zeros(2 * sw.n_act)).terms
    by_name = {t.name: t for t in rhs.REGISTRY}
    assert type(terms.reactive) is by_name["reactive"].off_type
    assert isinstance(terms.reactive, ReactiveParams) and not terms.reactive.on
    assert type(terms.prescribed) is by_name["prescribed"].off_type
    assert isinstance(terms.prescribed, PrescribedParams)
    built = by_name["prescribed"].build(sw)  # the same values in the same fields
    assert terms.prescribed._fields == built._fields
    assert all(np.array_equal(a, b) for a, b in zip(terms.prescribed, built, strict=True))
    assert type(terms.muscles) is by_name["muscles"].params and terms.muscles.on
    assert type(terms.taylor) is by_name["taylor"].params


@pytest.mark.parametrize(
    ("preset", "used"),
    [("control", {"taylor", "muscles"}), ("prescribed", {"taylor", "prescribed"})],
)
def test_the_rhs_compiles_only_the_terms_a_run_uses(preset, used, tmp_path) -> None:
    compiled = _compiled_helpers(preset, tmp_path)
    # the cache lacks the rhs before its first call and holds it after (the run's notice)
    assert compiled.pop("cached before") is False and compiled.pop("cached after") is True
    assert {term for term, n in compiled.items() if n > 0} == used, compiled
