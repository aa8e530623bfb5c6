"""Whether two source trees give bit-identical runs: link angles, rhs calls and every numeric
metric (wall time excepted) of five 2-s runs (control, prescribed at N = 40, cpg_feedback,
control_combined, no_fluid):

    PYTHONPATH=OLD/src python benchmarks/same_results.py old.npz
    PYTHONPATH=NEW/src python benchmarks/same_results.py new.npz
    python benchmarks/same_results.py --compare old.npz new.npz
"""

from __future__ import annotations

import sys

import numpy as np

CASES = [("control", 21), ("prescribed", 40), ("cpg_feedback", 21), ("control_combined", 21),
         ("no_fluid", 21)]  # fmt: skip


def record(path: str) -> None:
    from anguilliform import load_config, simulate

    out = {}
    for preset, n in CASES:
        over = {"simulation.n_links": n, "simulation.t_end": 2.0, "simulation.stop": "t_end"}
        r = simulate(load_config(preset, over), handle_signals=False)
        metrics = sorted((k, v) for k, v in r.metrics().items() if "wall" not in k)
        out[f"{preset}_phi"] = r.dataset["phi"].values
        out[f"{preset}_nfev"] = np.array(r.dataset.attrs["nfev"])
        out[f"{preset}_metrics"] = np.array(
            [float(v) if isinstance(v, (int, float)) else np.nan for _, v in metrics]
        )
    np.savez(path, **out)


def compare(a_path: str, b_path: str) -> None:
    a, b = np.load(a_path), np.load(b_path)
    differ = [k for k in a.files if not np.array_equal(a[k], b[k], equal_nan=True)]
    print("bit-identical" if not differ else f"differ: {differ}")


if __name__ == "__main__":
    if sys.argv[1] == "--compare":
        compare(sys.argv[2], sys.argv[3])
    else:
        record(sys.argv[1])
