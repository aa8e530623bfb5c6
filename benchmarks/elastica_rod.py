"""The `prescribed` swimmer set up in PyElastica (bench extra only), to compare cost side by side.

How the PyElastica model matches ours (anguilliform's `prescribed` preset):

- geometry: a straight Cosserat rod of length l = 0.21 m along +x with n_elem elements; PyElastica
  assumes a circular section, so after construction the element masses, the bending stiffness and
  the mass moment of inertia about the vertical director d1 are overwritten with the tapered
  *elliptical* values: m = ρ π a b h, B11 = E π a b³/4 (homogeneous "ab3" stiffness at the Voronoi
  points), J11 = ρ h π a b³/4, with a = 1 cm and b(s) = 1 cm (1 − 0.8 s/l);
- prescribed curvature: rest_kappa[0] = K sin(2π(s/λ − f t)) at the Voronoi points (K = 16 1/m,
  λ = l, f = 1 Hz), updated every step;
- Kelvin–Voigt bending damping δ = a b³ γ̄/2 (γ̄ = 50 N s/m²) as an internal couple δ κ̇ at every
  Voronoi point, with the *current* curvature rate κ̇ = (ω_{i+1} − ω_i)/ℓ_i (material frame, in-plane
  bending about d1, whose direction the two elements share), applied as torques ±δκ̇ on the two
  elements exactly as PyElastica applies its elastic couple B(κ − κ_rest) (spec (S 13));
- fluid: Taylor's resistive forces of spec §8b (C_N = 1, c_T = 1.35, hydrodynamic radius a) on every
  node, with the node's tangent, as a custom forcing;
- integration: PyElastica's PositionVerlet at the largest time step, on the grid 10⁻⁴ · 0.8^k s,
  whose swim speed agrees with that of a step 4× smaller within 0.5 % (:func:`converged_dt`).

PyElastica's rod also stretches and shears (shear modulus E/3); ours is inextensible. These modes are
stiff but not limiting at E = 1 kPa.
"""

from __future__ import annotations

import time

import elastica as ea
import numpy as np


class _Sim(ea.BaseSystemCollection, ea.Forcing, ea.CallBacks):
    pass


class PrescribedCurvature(ea.NoForces):
    """rest_kappa = K sin(2π(s/λ − f t)) (the prescribed wave, spec §8)."""

    def __init__(self, s_vor, K, lam, f):
        super().__init__()
        self.s, self.K, self.lam, self.f = s_vor, K, lam, f

    def apply_torques(self, system, time: float = 0.0):
        system.rest_kappa[0, :] = self.K * np.sin(2 * np.pi * (self.s / self.lam - self.f * time))


class KelvinVoigtDamping(ea.NoForces):
    """Internal damping couple δ κ̇ from the current curvature rate (spec (S 13), (S 21))."""

    def __init__(self, delta):
        super().__init__()
        self.delta = delta

    def apply_torques(self, system, time: float = 0.0):
        om = system.omega_collection[0]
        couple = self.delta * (om[1:] - om[:-1]) / system.rest_voronoi_lengths
        system.external_torques[0, :-1] += couple
        system.external_torques[0, 1:] -= couple


class TaylorForces(ea.NoForces):
    """Taylor's resistive force (spec §8b) on each node (per unit length × nodal length)."""

    def __init__(self, a, rho_f, mu, cn, ct, node_len):
        super().__init__()
        self.a, self.rho, self.mu, self.cn, self.ct, self.dl = a, rho_f, mu, cn, ct, node_len

    def apply_forces(self, system, time: float = 0.0):
        t = system.tangents  # (3, n_elem)
        tn = np.empty_like(system.velocity_collection)
        tn[:, 1:-1] = 0.5 * (t[:, 1:] + t[:, :-1])
        tn[:, 0], tn[:, -1] = t[:, 0], t[:, -1]
        tn /= np.linalg.norm(tn, axis=0)
        v = system.velocity_collection
        vt = np.sum(v * tn, axis=0)
        vperp = v - vt * tn
        vn = np.linalg.norm(vperp, axis=0)
        fn = (
            self.rho * self.a * self.cn * vn
            + np.sqrt(8 * self.rho * self.a * self.mu) * np.sqrt(vn)
        ) * vperp
        ft = self.ct * np.sqrt(2 * self.rho * self.a * self.mu) * np.sqrt(vn) * vt * tn
        system.external_forces -= (fn + ft) * self.dl


class COMCallback(ea.CallBackBaseClass):
    def __init__(self, every, store):
        super().__init__()
        self.every, self.store = every, store

    def make_callback(self, system, time, current_step: int):
        if current_step % self.every == 0:
            self.store.append((float(time), system.compute_position_center_of_mass().copy()))


def build(n_elem: int, dt: float):
    length, a, b0, taper = 0.21, 0.01, 0.01, 0.8
    rho, E, gamma = 1000.0, 1000.0, 50.0
    h = length / n_elem
    s_elem = (np.arange(n_elem) + 0.5) * h
    s_node = np.arange(n_elem + 1) * h
    s_vor = s_node[1:-1]
    b_elem = b0 * (1 - taper * s_elem / length)
    b_vor = b0 * (1 - taper * s_vor / length)
    sim = _Sim()
    rod = ea.CosseratRod.straight_rod(
        n_elem, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), length,
        np.sqrt(a * b_elem), rho, youngs_modulus=E, shear_modulus=E / 3,
    )  # fmt: skip
    m_elem = rho * np.pi * a * b_elem * h
    mass = np.zeros(n_elem + 1)
    mass[:-1] += m_elem / 2
    mass[1:] += m_elem / 2
    rod.mass[:] = mass
    ei = E * np.pi * a * b_vor**3 / 4
    rod.bend_matrix[0, 0, :] = ei
    j11 = rho * h * np.pi * a * b_elem**3 / 4
    rod.mass_second_moment_of_inertia[0, 0, :] = j11
    rod.inv_mass_second_moment_of_inertia[0, 0, :] = 1 / j11
    sim.append(rod)
    delta = 0.5 * a * b_vor**3 * gamma
    sim.add_forcing_to(rod).using(PrescribedCurvature, s_vor, 16.0, length, 1.0)
    sim.add_forcing_to(rod).using(KelvinVoigtDamping, delta)
    node_len = np.full(n_elem + 1, h)
    node_len[[0, -1]] = h / 2
    sim.add_forcing_to(rod).using(TaylorForces, a, 1000.0, 1e-3, 1.0, 1.35, node_len)
    store: list = []
    sim.collect_diagnostics(rod).using(
        COMCallback, every=max(1, int(round(0.01 / dt))), store=store
    )
    sim.finalize()
    return sim, rod, store


def run(n_elem: int, t_end: float, dt: float) -> dict:
    """Simulate; returns wall time per simulated second and the swim speed over the last second."""
    sim, rod, store = build(n_elem, dt)
    stepper = ea.PositionVerlet()
    n_steps = int(round(t_end / dt))
    t0 = time.perf_counter()
    ea.integrate(stepper, sim, t_end, n_steps, progress_bar=False)
    wall = time.perf_counter() - t0
    ts = np.array([s[0] for s in store])
    com = np.array([s[1] for s in store])
    ok = bool(np.isfinite(com).all() and np.isfinite(rod.position_collection).all())
    speed = float("nan")
    if ok and ts[-1] >= 1.0:
        c1 = com[np.argmin(abs(ts - (ts[-1] - 1.0)))]
        speed = float(np.hypot(*(com[-1][:2] - c1[:2]))) / 0.21
    return {
        "wall_per_sim_s": wall / t_end,
        "swim_speed": speed,
        "stable": ok,
        "dt": dt,
        "n_elem": n_elem,
    }


def converged_dt(
    n_elem: int, start: float = 1e-4, t_end: float = 2.0, tol: float = 0.005
) -> tuple[float, list]:
    """Largest dt = start · 0.8^k that is stable and whose swim speed is within ``tol`` of the run
    at dt/4. Returns it and every run made (dt, stability, speed, cost)."""
    runs: dict[float, dict] = {}

    def at(dt: float) -> dict:
        key = float(f"{dt:.6g}")
        if key not in runs:
            runs[key] = run(n_elem, t_end, key)
        return runs[key]

    dt = start
    for _ in range(12):
        r = at(dt)
        if r["stable"] and np.isfinite(r["swim_speed"]):
            fine = at(dt / 4)
            if abs(r["swim_speed"] / fine["swim_speed"] - 1) < tol:
                return float(f"{dt:.6g}"), sorted(runs.values(), key=lambda x: -x["dt"])
        dt *= 0.8
    raise RuntimeError("no converged time step found")
