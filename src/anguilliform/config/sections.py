"""The sections of a configuration: one pydantic model per TOML table, every field with its unit,
range and description (spec: model.md). Invalid values raise :class:`ConfigError`."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal, Self

import annotated_types
from pydantic import BaseModel, ConfigDict, Field, ValidationError

# the tolerance tables live in .tolerances; their names stay importable from here
from .tolerances import ACCURACY_BUDGETS as ACCURACY_BUDGETS
from .tolerances import DEFAULT_ATOL, DEFAULT_RTOL, TOLERANCES
from .tolerances import METHOD_TOLERANCES as METHOD_TOLERANCES


class ConfigError(ValueError):
    """A configuration key has a value outside its allowed range (message names key, value, range)."""


class _Section(BaseModel):
    # allow_inf_nan=False: NaN and ±inf are refused for every float (a NaN gain would make the
    # integrator spin forever); the one exception, simulation.max_step, opts back in to inf.
    model_config = ConfigDict(
        frozen=True, extra="forbid", strict=False, validate_default=True, allow_inf_nan=False
    )

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Self:
        """A copy with ``update`` applied, validated (pydantic's own copy skips validation):
        an invalid value raises :class:`ConfigError` naming the key, the value and the range."""
        if not update:
            return super().model_copy(deep=deep)
        # the given keys only: a tolerance resolved from simulation.accuracy stays unresolved
        given = {k: v for k, v in self.model_dump().items() if k in self.model_fields_set}
        try:
            return type(self).model_validate({**given, **update})
        except ValidationError as exc:
            name = next((k for k, v in SECTIONS.items() if v is type(self)), None)
            raise ConfigError(format_errors(exc, prefix=(name,) if name else ())) from None


def resolved_tolerances(accuracy: str, drive: str) -> tuple[float, float]:
    """(rtol, atol) of accuracy level ``accuracy`` for drive kind ``drive`` (:data:`TOLERANCES`)."""
    try:
        by_drive = TOLERANCES[accuracy]
    except KeyError:
        allowed = ", ".join(repr(k) for k in TOLERANCES)
        raise ConfigError(
            f"simulation.accuracy = {accuracy!r}: unknown level (allowed: {allowed})"
        ) from None
    return by_drive[drive]


class SimulationConfig(_Section):
    """Integration settings."""

    n_links: int = Field(21, ge=2, le=2000, description="number of rigid links N")
    t_end: float = Field(
        10.0, gt=0, le=1e5, description="end time (s); the maximum time when stop='steady'"
    )
    method: Literal[
        "auto", "dopri5", "rkc", "rosw", "ark4", "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA"
    ] = Field(
        "auto",
        description="'dopri5', 'rkc', 'rosw' or 'ark4' (compiled), a solve_ivp method, or 'auto' (by stiffness; docs/solvers.md)",
    )
    accuracy: Literal["publication", "default", "exploration"] = Field(
        "default",
        description="error budget of the headline metrics: 'publication' (2e-5 relative), "
        "'default' (2e-4) or 'exploration' (2e-3); sets rtol and atol per drive (TOLERANCES) "
        "unless they are given",
    )
    rtol: float = Field(
        DEFAULT_RTOL,
        gt=0,
        lt=1,
        description="relative tolerance; if not given, from accuracy and the drive (TOLERANCES)",
    )
    atol: float = Field(
        DEFAULT_ATOL,
        gt=0,
        lt=1,
        description="absolute tolerance (m, rad, m/s; stress scaled by P0); if not given, from "
        "accuracy and the drive (TOLERANCES)",
    )
    output_interval: float = Field(0.01, gt=0, description="spacing of output samples (s)")
    max_step: float = Field(
        float("inf"), gt=0, allow_inf_nan=True, description="largest solver step (s); inf: none"
    )
    max_steps: int = Field(
        1_000_000,
        ge=1,
        le=10**9,
        description="cap on solver steps (accepted + rejected) per segment (at most one cycle)",
    )
    stop: Literal["t_end", "steady"] = Field(
        "t_end", description="'t_end': run to t_end; 'steady': stop when the cycle speed settles"
    )
    steady_tolerance: float = Field(
        0.01,
        gt=0,
        lt=1,
        description="relative change of cycle-mean swim speed that counts as steady",
    )


class BodyConfig(_Section):
    """Tapered elliptical body (spec §2, §4). Defaults: the control body of experiments.md."""

    length: float = Field(0.21, gt=0, le=100, description="body length l (m)")
    semi_height: float = Field(0.01, gt=0, description="constant semi-axis a (m)")
    head_half_width: float = Field(0.01, gt=0, description="half-width at the head b0 (m)")
    taper: float = Field(0.8, ge=0, lt=1, description="b(s) = b0 (1 - taper s/l) (dimensionless)")
    density: float = Field(1000.0, gt=0, description="body density rho (kg/m^3)")
    young_modulus: float = Field(1000.0, ge=0, description="Young's modulus E (Pa)")
    damping: float = Field(50.0, ge=0, description="viscous coefficient gamma-bar (N s/m^2)")
    stiffness_scaling: Literal["auto", "ab2", "ab3"] = Field(
        "auto",
        description="EI ~ a b0 b^2 ('ab2') or a b^3 ('ab3'); 'auto': ab2 muscle, ab3 prescribed",
    )
    damping_scaling: Literal["ab3", "ab2"] = Field(
        "ab3", description="delta = a b^3 g/2 or a b0 b^2 g/2"
    )
    link_inertia: Literal["rigid_link", "printed"] = Field(
        "rigid_link",
        description="J = rho h (I + A h^2/12) or rho h (I + a b h^2/12) (spec §2, §10)",
    )
    damping_target: Literal["joint", "absolute"] = Field(
        "joint",
        description="damping on the joint strain rate (S 13) or on each link's phi-dot (§10)",
    )


class FluidConfig(_Section):
    """Hydrodynamic forces: Taylor's resistive law (spec §8b) and Lighthill's reactive (added-mass)
    forces (docs/fluid.md, docs/model.md "Reactive forces")."""

    enabled: bool = Field(True, description="hydrodynamic forces on (False: no fluid at all)")
    model: Literal["resistive", "reactive", "combined", "navier_stokes"] = Field(
        "resistive",
        description="'resistive' (Taylor), 'reactive' (Lighthill added mass alone), 'combined' or"
        " 'navier_stokes' (2-D flow by the lbmpy engine, the cfd extra; docs/fluid.md)",
    )
    added_mass_coefficient: float = Field(
        1.0,
        ge=0,
        le=100,
        description="C_a: lateral added mass per unit length m_a = C_a rho_f pi a^2 (dimensionless)",
    )
    density: float = Field(1000.0, ge=0, description="fluid density rho_f (kg/m^3)")
    viscosity: float = Field(1e-3, ge=0, description="dynamic viscosity mu (Pa s)")
    normal_coefficient: float = Field(1.0, ge=0, description="C_N (dimensionless)")
    tangential_coefficient: float = Field(
        1.35, ge=0, description="c_T (dimensionless; 2.7 as printed)"
    )
    tangential_law: Literal["normal_velocity", "tangential_velocity"] = Field(
        "normal_velocity", description="F_T ~ |v_perp|^1/2 v_par (Taylor) or |v_par|^1/2 v_par"
    )
    cells_per_length: int = Field(
        64, ge=8, le=4096, description="navier_stokes: grid cells per body length l (-)"
    )
    box_length: float = Field(
        4.0, gt=1.0, le=100.0, description="navier_stokes: periodic box along x (body lengths)"
    )
    box_width: float = Field(
        2.0, gt=0.2, le=100.0, description="navier_stokes: periodic box along y (body lengths)"
    )
    lattice_viscosity: float = Field(
        0.02,
        ge=1e-4,
        le=0.5,
        description="navier_stokes: nu dt/dx^2, sets the flow step dt (-; tau = 3 value + 1/2)",
    )
    collision: Literal["trt", "cumulant"] = Field(
        "trt",
        description="navier_stokes: the lattice's collision operator, two-relaxation-time 'trt' or"
        " lbmpy's 'cumulant' (higher cumulants at rate 1; docs/fluid.md)",
    )
    solid_collision: Literal[1, 2, 3] = Field(
        2,
        description="navier_stokes: lbmpy's PSM solid collision in the body's cells (-): 2 relaxes"
        " their stress as the water's (under 'trt'), 1 and 3 keep it (docs/fluid.md)",
    )
    stabilising_mass: float = Field(
        0.5,
        ge=0.0,
        le=100.0,
        description="navier_stokes: scale of the added-mass estimate of the coupling (-)",
    )
    coupling_iterations: int = Field(
        6,
        ge=1,
        le=50,
        description="navier_stokes: flow-chain sub-iterations per flow step, Aitken-relaxed (-);"
        " the largest number when coupling_tolerance > 0",
    )
    coupling_tolerance: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="navier_stokes: the sub-iterations stop once the change of the links'"
        " acceleration iterate is below this fraction of the acceleration, per component (-);"
        " 0: always coupling_iterations passes",
    )
    carry_covered_water: bool = Field(
        True,
        description="navier_stokes: the water inside the outline moves with the body (its"
        " inertia is not subtracted from the flow's force)",
    )
    flow_output_interval: float = Field(
        0.05, gt=0.0, description="navier_stokes: time between vorticity snapshots (s)"
    )
    flow_output_stride: int = Field(
        2, ge=1, le=64, description="navier_stokes: snapshot decimation, every k-th cell (-)"
    )
    target: Literal["cpu", "gpu"] = Field(
        "cpu",
        description="navier_stokes: where the engine's kernel runs: 'cpu' or 'gpu' (needs cupy and"
        " a CUDA/HIP device; docs/three_fluids.md)",
    )


class DriveConfig(_Section):
    """What bends the body: a prescribed curvature wave (spec §8) or the muscles (§4-§6)."""

    kind: Literal["prescribed", "muscle", "cpg"] = Field(
        "muscle", description="'prescribed', 'muscle' (square wave) or 'cpg' (oscillator chain)"
    )
    amplitude: float = Field(16.0, description="prescribed curvature amplitude K (1/m)")
    wavelength: float = Field(1.0, gt=0, description="prescribed wavelength (body lengths)")
    frequency: float = Field(1.0, gt=0, le=1e3, description="prescribed frequency (Hz)")
    ramp_time: float = Field(
        0.0, ge=0, description="smooth start: amplitude ramps up over this time (s)"
    )
    offset: float = Field(0.0, description="constant preferred curvature added to the wave (1/m)")


class ActivationConfig(_Section):
    """Travelling square wave of muscle stimulus (spec §6)."""

    frequency: float = Field(1.0, gt=0, le=1e3, description="activation frequency f (Hz)")
    duty: float = Field(0.36, gt=0, lt=1, description="fraction of the cycle a side is on")
    wavelength: float = Field(1.0, gt=0, description="activation wavelength (body lengths)")
    head_fraction: float = Field(
        0.1, ge=0, lt=1, description="joints with s < head_fraction l carry no muscle"
    )
    leading_side: Literal["left", "right"] = Field(
        "left",
        description="side whose first onset is at s/lambda_a (the other follows half a cycle later)",
    )


class MuscleConfig(_Section):
    """Muscles of the swimmer (spec §5, §7, §10)."""

    parameter_set: Literal["sine", "isometric"] = Field("sine", description="Table M1 column")
    force_density: float = Field(0.05, ge=0, description="zeta of (S 37) (dimensionless, spec §7)")
    curvature_gain: float = Field(
        1.0, ge=0, description="c_zeta, the one calibration (dimensionless)"
    )
    length_dependence: bool = Field(
        True, description="lambda(l_c) on; off: lambda = constant_lambda"
    )
    velocity_dependence: bool = Field(
        True, description="alpha(v_c) on; off: alpha = constant_alpha"
    )
    constant_lambda: float = Field(
        0.86, ge=0, le=1, description="lambda when length dependence is off"
    )
    constant_alpha: float = Field(1.0, ge=0, description="alpha when velocity dependence is off")
    left_force_factor: float = Field(
        1.0, ge=0, description="scales the left muscles' force density"
    )
    right_force_factor: float = Field(
        1.0, ge=0, description="scales the right muscles' force density"
    )
    alpha_labels: Literal["S30", "S35"] = Field(
        "S30", description="alpha slopes as (S 30) or with the (S 35) labels as printed (§10)"
    )
    strain_scale: float = Field(
        1.0, gt=0, le=100, description="body strain -> preparation strain (§10)"
    )
    arm: Literal["half_width", "full_width"] = Field(
        "half_width", description="muscle arm w = b/2 or b"
    )
    stress_scaling: Literal["uniform", "area"] = Field(
        "uniform",
        description="same P0 everywhere, or P0 scaled with a b relative to the head (§10)",
    )


class CpgConfig(_Section):
    """Central pattern generator: a chain of phase oscillators, one per active joint (docs/cpg.md).

    Intrinsic frequency and duty are those of ``activation``.
    """

    coupling_descending: float = Field(
        6.0, ge=0, description="a_d, coupling from the head neighbour (rad/s)"
    )
    coupling_ascending: float = Field(
        6.0, ge=0, description="a_a, coupling from the tail neighbour (rad/s)"
    )
    phase_bias: float | None = Field(
        None,
        description="phi per joint (rad); None: 2 pi h / lambda_a, the control activation's lag",
    )
    feedback_gain: float = Field(
        0.0,
        description="g = ipsilateral excitation + contralateral inhibition (rad/s per unit strain)",
    )
    feedback_delay: float = Field(0.0, ge=0, description="sensory delay, as a first-order lag (s)")
    initial_phase: Literal["locked", "random"] = Field(
        "locked", description="start in the travelling-wave state, or from random phases"
    )
    seed: int = Field(0, description="seed for random initial phases")
    forcing_amplitude: float = Field(
        0.0, description="tail bending: preferred curvature amplitude (1/m)"
    )
    forcing_frequency: float = Field(1.0, gt=0, description="tail bending frequency (Hz)")
    forcing_region: float = Field(
        0.8, ge=0, le=1, description="tail bending applies for s >= this x l"
    )


#: The sections of a configuration, by their TOML table.
SECTIONS: dict[str, type[_Section]] = {
    "simulation": SimulationConfig,
    "body": BodyConfig,
    "fluid": FluidConfig,
    "drive": DriveConfig,
    "activation": ActivationConfig,
    "muscle": MuscleConfig,
    "cpg": CpgConfig,
}


def format_errors(
    exc: ValidationError, top: Sequence[str] = (), prefix: tuple[str, ...] = ()
) -> str:
    """One line per error of ``exc``, naming the key, the value and the allowed range.

    ``top``: the fields of the whole configuration (for an unknown top-level key); ``prefix``:
    the section of a section's own validation (e.g. ``("body",)``)."""
    lines = []
    for err in exc.errors():
        loc = (*prefix, *err["loc"])
        key = ".".join(str(p) for p in loc)
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            section = str(loc[0]) if len(loc) > 1 else None
            fields = SECTIONS[section].model_fields if section in SECTIONS else top
            allowed = ", ".join(fields)
            lines.append(f"{key} = {err['input']!r}: unknown key (allowed: {allowed})")
            continue
        if err["type"] == "value_error":
            lines.append(msg.removeprefix("Value error, "))
            continue
        value = err.get("input")
        if isinstance(value, float) and not math.isfinite(value) and len(loc) == 2:
            what = "not a number" if math.isnan(value) else "not finite"
            lines.append(f"{key} = {value!r}: {what} (allowed: {_allowed(*loc)})")
            continue
        if key:
            lines.append(f"{key} = {err.get('input')!r}: {msg.lower()}")
        else:
            lines.append(msg)
    if len(lines) == 1:  # one error, one line
        return f"invalid configuration: {lines[0]}"
    return "invalid configuration:\n  " + "\n  ".join(lines)


def _allowed(section: Any, name: Any) -> str:
    """The allowed range of a numeric field, e.g. '0 < t_end <= 100000' (for error messages)."""
    model = SECTIONS.get(str(section))
    info = getattr(model, "model_fields", {}).get(str(name))
    if info is None:
        return "a finite number"
    lo: tuple[str, float] | None = None
    hi: tuple[str, float] | None = None
    for c in info.metadata:
        if isinstance(c, annotated_types.Gt):
            lo = (">", float(c.gt))  # type: ignore[arg-type]
        elif isinstance(c, annotated_types.Ge):
            lo = (">=", float(c.ge))  # type: ignore[arg-type]
        elif isinstance(c, annotated_types.Lt):
            hi = ("<", float(c.lt))  # type: ignore[arg-type]
        elif isinstance(c, annotated_types.Le):
            hi = ("<=", float(c.le))  # type: ignore[arg-type]
    extra = ", or inf" if name == "max_step" else ""
    if lo and hi:
        rng = f"{lo[1]:g} {lo[0].replace('>', '<')} {name} {hi[0]} {hi[1]:g}"
    elif lo or hi:
        op, bound = lo or hi  # type: ignore[misc]
        rng = f"{name} {op} {bound:g}"
    else:
        return "any finite number"
    return f"a finite number, {rng}{extra}"
