"""Load a reproduction's metrics.json and a run file, and replot the control case's waves.

python examples/replot.py reproduction/
"""

import json
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import xarray as xr

from anguilliform import open_result
from anguilliform.viz.plotting import plot_waves

out = Path(sys.argv[1] if len(sys.argv) > 1 else "reproduction")
metrics = json.loads((out / "metrics.json").read_text())
for name in ("control", "no_lv", "no_taper"):
    if name in metrics:
        m = metrics[name]
        print(f"{name:10s} ratio {m['wave_speed_ratio']:.3f}  speed {m['swim_speed']:.3f} BL/s")

ds = xr.open_dataset(out / "runs" / "control.nc", engine="h5netcdf")  # plain xarray access
print("variables:", ", ".join(list(ds.data_vars)[:8]), "...")
ds.close()

res = open_result(out / "runs" / "control.nc")  # the same file with its configuration
fig = plot_waves(res)
fig.savefig(out / "control_waves_replot.png", dpi=110)
plt.close(fig)
print("wrote", out / "control_waves_replot.png")
