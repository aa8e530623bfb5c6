"""The `prescribed` swimmer set up in PyElastica (bench extra only), to compare cost side by side.

Every parameter is taken from anguilliform's configuration (default: the `prescribed` preset) and
its :class:`~anguilliform.model.Swimmer`, so the two models match by construction:

- geometry: a straight Cosserat rod of length l along +x with n_elem = N elements (our links);
  PyElastica assumes a circular section, so after construction the element masses (our link
  masses m = ρ π a b h), the in-plane bending stiffness at the Voronoi points (our joint stiffness
  EI_j = E π a b_j³/4, "ab3") and the element moment of inertia about the vertical director d1
  (J11 = ρ h π a b³/4, the section's; the A h²/12 of our rigid links is carried by PyElastica's
  node masses and changes the swim speed by 10⁻⁵) are overwritten with the tapered elliptical
  values (spec §2, §4);
- prescribed curvature (spec §8): rest_kappa[0] = K sin(2π(s/λ − f t)) at the Voronoi points
  (our joints); PyElastica computes its internal torques before the forcings run, so the wave
  set at one step acts from the next: a delay of one step (≤ 10⁻⁴ of the period) of the drive;
- Kelvin–Voigt bending damping (spec (S 13), (S 21)): our joint damping δ_j = a b_j³ γ̄/2 as an
  internal couple δ κ̇ at every Voronoi point, from the *current* curvature rate
  κ̇ = (ω_{i+1} − ω_i)/ℓ_i (material frame; in-plane bending is about d1, whose direction the two
  elements share, so this is the exact rate of PyElastica's κ₁), applied as torques ±δκ̇ on the
  two elements exactly as PyElastica applies its elastic couple B(κ − κ_rest);
- fluid: Taylor's resistive forces of spec §8b (our C_N, c_T, ρ_f, μ and hydrodynamic radius a)
  on every node, with the node's tangent, as a custom forcing;
- inextensibility: ours is exact; PyElastica's rod stretches and shears. Its shear and stretch
  stiffnesses are raised ``stiff_factor`` (default 100) times above the material's (E A and
  27/28 G A, G = E/3) so that the rod is nearly inextensible like ours. At E = 1 kPa the
  material's own values let the rod stretch enough to lower the swim speed by 2 %; the stiffer
  rod costs no smaller step (the step is limited by the explicit damping, dt < J h/(2δ) ≈
  6.9·10⁻⁵ s at N = 100, far below the stretch waves' h/c ≈ 2·10⁻⁴ s at c = 10 m/s);
- integration: PyElastica's PositionVerlet at the largest time step on the grid 10⁻⁴ · 0.8^k s
  that is stable and whose swim speed agrees with that of a step 4× smaller within 0.5 %
  (:func:`converged_dt`);
- swim speed: the centre-of-mass distance over the last full cycle [t_end − 1/f, t_end], sampled
  at the steps nearest those times, divided by the sampled interval and by l (our definition,
  spec §9).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import elastica as ea
import numpy as np
from numba import njit

from anguilliform import ConfigError, load_config, simulate
from anguilliform.config import Config
from anguilliform.model import Swimmer

RESULTS = Path(__file__).parent / "results"
STIFF_FACTOR = 100.0  # shear/stretch stiffness over the material's (near-inextensible rod)


class _Sim(ea.BaseSystemCollection, ea.Forcing, ea.CallBacks):
    pass


# The three forcings run once per step; compiled like PyElastica's own forcings (in numpy they took
# 105 of a step's ≈ 380 µs at N = 100), so that PyElastica's cost is that of its best set-up.


@njit(cache=True)
def _prescribed(rest_kappa, s, K, lam, f, t):
    for j in range(s.shape[0]):
        rest_kappa[0, j] = K * np.sin(2 * np.pi * (s[j] / lam - f * t))


@njit(cache=True)
def _kelvin_voigt(torques, omega, delta, rest_voronoi_lengths):
    for j in range(delta.shape[0]):
        couple = delta[j] * (omega[0, j + 1] - omega[0, j]) / rest_voronoi_lengths[j]
        torques[0, j] += couple
        torques[0, j + 1] -= couple


@njit(cache=True)
def _taylor(forces, velocity, tangents, a, rho, mu, cn, ct, node_len):
    n_node = velocity.shape[1]
    c_lin = np.sqrt(8 * rho * a * mu)
    c_tan = ct * np.sqrt(2 * rho * a * mu)
    tn = np.empty(3)
    vperp = np.empty(3)
    for i in range(n_node):
        # the node's tangent: the mean of its elements' (the end element's at the ends)
        lo, hi = max(i - 1, 0), min(i, n_node - 2)
        for k in range(3):
            tn[k] = 0.5 * (tangents[k, lo] + tangents[k, hi])
        norm = np.sqrt(tn[0] ** 2 + tn[1] ** 2 + tn[2] ** 2)
        vt = 0.0
        for k in range(3):
            tn[k] /= norm
            vt += velocity[k, i] * tn[k]
        vn = 0.0
        for k in range(3):
            vperp[k] = velocity[k, i] - vt * tn[k]
            vn += vperp[k] ** 2
        vn = np.sqrt(vn)
        fn = rho * a * cn * vn + c_lin * np.sqrt(vn)
        ft = c_tan * np.sqrt(vn) * vt
        for k in range(3):
            forces[k, i] -= (fn * vperp[k] + ft * tn[k]) * node_len[i]


class PrescribedCurvature(ea.NoForces):
    """rest_kappa = K sin(2π(s/λ − f t)) (1/m; the prescribed wave, spec §8)."""

    def __init__(self, s_vor, K, lam, f):
        super().__init__()
        self.s, self.K, self.lam, self.f = s_vor, K, lam, f

    def apply_torques(self, system, time: float = 0.0):
        _prescribed(system.rest_kappa, self.s, self.K, self.lam, self.f, float(time))


class KelvinVoigtDamping(ea.NoForces):
    """Internal damping couple δ κ̇ (N m) from the current curvature rate (spec (S 13), (S 21))."""

    def __init__(self, delta):
        super().__init__()
        self.delta = delta

    def apply_torques(self, system, time: float = 0.0):
        _kelvin_voigt(
            system.external_torques, system.omega_collection, self.delta,
            system.rest_voronoi_lengths,
        )  # fmt: skip


class TaylorForces(ea.NoForces):
    """Taylor's resistive force (spec §8b) on each node (per unit length × nodal length, N):
    F_N = ρ_f a C_N |v⊥| v⊥ + √(8 ρ_f a μ) |v⊥|^½ v⊥, F_T = c_T √(2 ρ_f a μ) |v⊥|^½ v∥."""

    def __init__(self, a, rho_f, mu, cn, ct, node_len):
        super().__init__()
        self.a, self.rho, self.mu, self.cn, self.ct, self.dl = a, rho_f, mu, cn, ct, node_len

    def apply_forces(self, system, time: float = 0.0):
        _taylor(
            system.external_forces, system.velocity_collection, system.tangents, self.a,
            self.rho, self.mu, self.cn, self.ct, self.dl,
        )  # fmt: skip


class COMCallback(ea.CallBackBaseClass):
    """Centre of mass (m) at the given step numbers."""

    def __init__(self, steps, store):
        super().__init__()
        self.steps, self.store = steps, store

    def make_callback(self, system, time, current_step: int):
        if current_step in self.steps:
            self.store.append((float(time), system.compute_position_center_of_mass().copy()))


@dataclass(frozen=True)
class Rod:
    """A built simulation: the system collection, the rod, the centre-of-mass samples."""

    sim: _Sim
    rod: ea.CosseratRod
    store: list
    delta: np.ndarray  # (N-1,) damping coefficient at the Voronoi points (N m^2 s)
    period: float  # of the drive (s)


def _check(cfg: Config) -> None:
    """Refuse options the PyElastica model does not represent."""
    supported = {
        "drive.kind": (cfg.drive.kind, "prescribed"),
        "drive.ramp_time": (cfg.drive.ramp_time, 0.0),
        "drive.offset": (cfg.drive.offset, 0.0),
        "fluid.model": (cfg.fluid.model, "resistive"),
        "fluid.tangential_law": (cfg.fluid.tangential_law, "normal_velocity"),
        "body.damping_target": (cfg.body.damping_target, "joint"),
    }
    for key, (value, want) in supported.items():
        if value != want:
            raise ValueError(f"elastica_rod: {key} = {value!r} is not modelled (only {want!r})")


def build(
    n_elem: int, dt: float, t_end: float = 2.0, preset: str = "prescribed",
    stiff_factor: float = STIFF_FACTOR,
) -> Rod:  # fmt: skip
    """The PyElastica model of ``preset`` with N = n_elem, sampled for a run to ``t_end`` (s)."""
    cfg = load_config(preset, {"simulation.n_links": n_elem})
    _check(cfg)
    sw = Swimmer.from_config(cfg)
    b, fl, dr = cfg.body, cfg.fluid, cfg.drive
    a, h = b.semi_height, sw.h
    sim = _Sim()
    rod = ea.CosseratRod.straight_rod(
        n_elem, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), b.length,
        np.sqrt(a * sw.b_link), b.density, youngs_modulus=b.young_modulus,
        shear_modulus=b.young_modulus / 3,
    )  # fmt: skip
    mass = np.zeros(n_elem + 1)  # each element's mass split between its two nodes
    mass[:-1] += sw.mass / 2
    mass[1:] += sw.mass / 2
    rod.mass[:] = mass
    rod.bend_matrix[0, 0, :] = sw.EI
    j11 = b.density * h * np.pi * a * sw.b_link**3 / 4
    rod.mass_second_moment_of_inertia[0, 0, :] = j11
    rod.inv_mass_second_moment_of_inertia[0, 0, :] = 1 / j11
    rod.shear_matrix[:] *= stiff_factor
    sim.append(rod)
    sim.add_forcing_to(rod).using(
        PrescribedCurvature, sw.s_joint, dr.amplitude, dr.wavelength * b.length, dr.frequency
    )
    sim.add_forcing_to(rod).using(KelvinVoigtDamping, sw.delta)
    node_len = np.full(n_elem + 1, h)
    node_len[[0, -1]] = h / 2
    sim.add_forcing_to(rod).using(
        TaylorForces, a, fl.density, fl.viscosity, fl.normal_coefficient,
        fl.tangential_coefficient, node_len,
    )  # fmt: skip
    store: list = []
    period = 1.0 / dr.frequency
    steps = {int(round(t / dt)) for t in np.arange(0.0, t_end + 1e-12, 0.01 * period)}
    steps |= {int(round((t_end - period) / dt)), int(round(t_end / dt))}
    sim.collect_diagnostics(rod).using(COMCallback, steps=steps, store=store)
    sim.finalize()
    return Rod(sim, rod, store, sw.delta, period)


def run(n_elem: int, t_end: float, dt: float, stiff_factor: float = STIFF_FACTOR) -> dict:
    """Simulate; returns wall time per simulated second and the swim speed of the last cycle."""
    m = build(n_elem, dt, t_end, stiff_factor=stiff_factor)
    stepper = ea.PositionVerlet()
    n_steps = int(round(t_end / dt))
    t0 = time.perf_counter()
    ea.integrate(stepper, m.sim, n_steps * dt, n_steps, progress_bar=False)
    wall = time.perf_counter() - t0
    ts = np.array([s[0] for s in m.store])
    com = np.array([s[1] for s in m.store])
    ok = bool(np.isfinite(com).all() and np.isfinite(m.rod.position_collection).all())
    speed = None  # unstable, or shorter than a cycle
    if ok and ts[-1] >= m.period:
        k = int(np.argmin(abs(ts - (ts[-1] - m.period))))
        dist = float(np.hypot(*(com[-1][:2] - com[k][:2])))
        speed = dist / (ts[-1] - ts[k]) / m.rod.rest_lengths.sum()
    return {
        "wall_per_sim_s": wall / t_end, "swim_speed": speed, "stable": ok, "dt": dt,
        "n_elem": n_elem, "stiff_factor": stiff_factor,
    }  # fmt: skip


def converged_dt(
    n_elem: int, start: float = 1e-4, t_end: float = 2.0, tol: float = 0.005,
    stiff_factor: float = STIFF_FACTOR,
) -> tuple[float, list]:  # fmt: skip
    """Largest dt = start · 0.8^k that is stable and whose swim speed is within ``tol`` of the run
    at dt/4. Returns it and every run made (dt, stability, speed, cost)."""
    runs: dict[float, dict] = {}

    def at(dt: float) -> dict:
        key = float(f"{dt:.6g}")
        if key not in runs:
            runs[key] = run(n_elem, t_end, key, stiff_factor)
        return runs[key]

    dt = start
    for _ in range(12):
        r = at(dt)
        if r["stable"] and r["swim_speed"] is not None:
            fine = at(dt / 4)
            if fine["swim_speed"] and abs(r["swim_speed"] / fine["swim_speed"] - 1) < tol:
                return float(f"{dt:.6g}"), sorted(runs.values(), key=lambda x: -x["dt"])
        dt *= 0.8
    raise RuntimeError("no converged time step found")


def _ours(method: str, n: int, t_end: float) -> tuple[float, dict]:
    """One timed anguilliform run of `prescribed` (wall per simulated second, and its facts)."""
    cfg = load_config("prescribed", {"simulation.n_links": n, "simulation.t_end": t_end,
                                     "simulation.stop": "t_end", "simulation.method": method})  # fmt: skip
    t0 = time.perf_counter()
    res = simulate(cfg)
    wall = (time.perf_counter() - t0) / t_end
    facts = {"method": res.dataset.attrs["method"], "nfev": res.nfev,
             "swim_speed": res.metrics()["swim_speed"]}  # fmt: skip
    return wall, facts


def compare(methods: list[str], repeats: int = 3, n: int = 100, t_end: float = 2.0) -> dict:
    """PyElastica at its converged dt against anguilliform with each of ``methods``, in one
    process, the repeats interleaved (medians); writes results/elastica.json and returns it."""
    load = [os.getloadavg()]
    run(n, 0.01, 1e-4)  # JIT compilation of PyElastica's kernels
    dt, tried = converged_dt(n, t_end=t_end)
    _, tried_material = converged_dt(n, t_end=t_end, stiff_factor=1.0)
    ok = []
    for method in methods:
        try:
            _ours(method, n, 1.0)  # warm-up: loads the JIT cache
            ok.append(method)
        except ConfigError as exc:
            print(f"method {method!r} skipped: {exc}", flush=True)
    walls: dict[str, list[float]] = {"pyelastica": [], **{m: [] for m in ok}}
    facts: dict[str, dict] = {}
    for _ in range(repeats):
        walls["pyelastica"].append(run(n, t_end, dt)["wall_per_sim_s"])
        for method in ok:
            w, facts[method] = _ours(method, n, t_end)
            walls[method].append(w)
    load.append(os.getloadavg())
    med = {k: statistics.median(v) for k, v in walls.items()}
    out = {
        "command": " ".join(["python", "benchmarks/run.py", *sys.argv[1:]]),
        "commit": _commit(), "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "loadavg_before_after": load, "n": n, "t_end": t_end, "repeats": repeats,
        "dt": dt, "stiff_factor": STIFF_FACTOR, "dt_search": tried,
        "dt_search_material_stretch": tried_material,
        "pyelastica": {"wall_per_sim_s": med["pyelastica"], "runs": walls["pyelastica"],
                       "swim_speed": next(r for r in tried if r["dt"] == dt)["swim_speed"]},
        "anguilliform": {m: {**facts[m], "wall_per_sim_s": med[m], "runs": walls[m]} for m in ok},
        "ratio": {m: med["pyelastica"] / med[m] for m in ok},
        "wall_per_sim_s": med["pyelastica"], "swim_speed": None,
    }  # fmt: skip
    out["swim_speed"] = out["pyelastica"]["swim_speed"]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "elastica.json").write_text(json.dumps(out, indent=1, default=float))
    return out


def _commit() -> str:
    """HEAD of this tree, with '+dirty' when its sources (src/, benchmarks/*.py) are modified."""
    git = ["git", "-C", str(RESULTS.parent.parent)]
    head = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    dirty = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no", "--", "src",
                            "benchmarks/*.py"], capture_output=True, text=True).stdout.strip()  # fmt: skip
    return head.stdout.strip() + ("+dirty" if dirty else "")


def report(e: dict) -> None:
    """Print the dt-convergence tables and the ratios of :func:`compare`."""
    for key, label in (("dt_search", f"shear/stretch x{e['stiff_factor']:g}"),
                       ("dt_search_material_stretch", "material shear/stretch")):  # fmt: skip
        print(f"PyElastica dt search ({label}): dt, stable, swim speed (BL/s), cost (s/s)")
        for r in e[key]:
            v = "–" if r["swim_speed"] is None else f"{r['swim_speed']:.5f}"
            print(f"  {r['dt']:.3g}  {r['stable']!s:5s}  {v:7s}  {r['wall_per_sim_s']:.3f}")
    p = e["pyelastica"]
    print(f"PyElastica, n_elem = {e['n']}, dt {e['dt']:.3g}: {p['wall_per_sim_s']:.4f} s/s, "
          f"speed {p['swim_speed']:.5f} BL/s (runs {', '.join(f'{w:.3f}' for w in p['runs'])})")  # fmt: skip
    for m, a in e["anguilliform"].items():
        print(f"anguilliform {m} ({a['method']}): {a['wall_per_sim_s']:.4f} s/s, speed "
              f"{a['swim_speed']:.5f} BL/s, ratio {e['ratio'][m]:.1f}x "
              f"(runs {', '.join(f'{w:.4f}' for w in a['runs'])})")  # fmt: skip
    print(f"load average before/after: {e['loadavg_before_after']}; commit {e['commit']}")
