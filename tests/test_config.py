"""Configuration: validation, presets, extends, overrides."""

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from anguilliform import Config, ConfigError, list_presets, load_config

NEG = st.floats(max_value=-1e-9, allow_nan=False, allow_infinity=False)


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


INVALID = st.one_of(
    st.tuples(st.just("simulation.n_links"), st.integers(max_value=1)),
    st.tuples(st.just("body.taper"), st.floats(min_value=1.0, max_value=1e6)),
    st.tuples(st.just("body.taper"), NEG),
    st.tuples(st.just("fluid.viscosity"), NEG),
    st.tuples(st.just("fluid.density"), NEG),
    st.tuples(
        st.just("body.length"), st.floats(max_value=0.0, allow_nan=False, allow_infinity=False)
    ),
    st.tuples(st.just("body.damping"), NEG),
    st.tuples(st.just("simulation.rtol"), st.floats(min_value=1.0, max_value=1e9)),
    st.tuples(st.just("activation.duty"), st.floats(min_value=1.0, max_value=50.0)),
    st.tuples(
        st.just("muscle.strain_scale"),
        st.floats(max_value=0.0, allow_nan=False, allow_infinity=False),
    ),
    st.tuples(
        st.just("simulation.method"),
        st.text(min_size=1, max_size=8).filter(
            lambda s: (
                s
                not in (
                    "auto",
                    "dopri5",
                    "rkc",
                    "rosw",
                    "ark4",
                    "RK45",
                    "RK23",
                    "DOP853",
                    "Radau",
                    "BDF",
                    "LSODA",
                )
                and not _is_number(s)  # read as a number: the message shows the number
            )
        ),
    ),
    st.tuples(st.just("body.stiffness_scaling"), st.sampled_from(["ab1", "AB2", "b3", ""])),
)


@settings(max_examples=60, deadline=None)
@given(INVALID)
def test_invalid_values_are_rejected_with_key_and_value(case):
    key, value = case
    with pytest.raises(ConfigError) as info:
        load_config("prescribed", {key: value})
    msg = str(info.value)
    assert key in msg
    # an override string is read as a TOML value first ('true' -> True): compare case-blind
    low = msg.lower()
    assert repr(value)[:6].lower() in low or str(value)[:6].lower() in low


@settings(max_examples=30, deadline=None)
@given(st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12))
def test_unknown_key_is_rejected(name):
    if name in Config.model_fields["body"].annotation.model_fields:
        return
    with pytest.raises(ConfigError, match=rf"body\.{name} = .*unknown key"):
        load_config("prescribed", {f"body.{name}": 1.0})


def test_unknown_section_and_malformed_key():
    with pytest.raises(ConfigError, match="unknown section 'bodyy'"):
        load_config("prescribed", {"bodyy.taper": 0.5})
    with pytest.raises(ConfigError, match=r"section\.key"):
        load_config("prescribed", {"taper": 0.5})


def test_wrong_type_rejected():
    with pytest.raises(ConfigError, match=r"fluid\.enabled = 'maybe'"):
        load_config("prescribed", {"fluid.enabled": "maybe"})


def test_presets_listed_and_valid():
    names = list_presets()
    assert {"prescribed", "control"} <= set(names)
    for name, desc in names.items():
        cfg = load_config(name)
        assert cfg.name == name
        assert desc


def test_prescribed_preset_values():
    c = load_config("prescribed")
    assert c.drive.kind == "prescribed"
    assert c.stiffness_scaling == "ab3"
    assert (c.body.young_modulus, c.body.damping, c.drive.amplitude) == (1000.0, 50.0, 16.0)
    assert (c.drive.wavelength, c.drive.frequency, c.simulation.t_end) == (1.0, 1.0, 5.0)


def test_extends_and_overrides(tmp_path: Path):
    f = tmp_path / "mine.toml"
    f.write_text('extends = "prescribed"\n[body]\ntaper = 0.0\n[simulation]\nt_end = 2.0\n')
    c = load_config(f, {"simulation.n_links": "30", "fluid.enabled": "false"})
    assert c.body.taper == 0.0
    assert c.simulation.t_end == 2.0
    assert c.simulation.n_links == 30
    assert c.fluid.enabled is False
    assert c.drive.amplitude == 16.0  # inherited
    assert c.name == "mine"


def test_config_is_immutable_and_roundtrips():
    c = load_config("prescribed")
    with pytest.raises(Exception):  # noqa: B017
        c.body.taper = 0.1  # type: ignore[misc]
    import tomllib

    from anguilliform.config import _build

    again = _build(tomllib.loads(c.to_toml()), source="prescribed")
    assert again == c


def test_extends_cycle(tmp_path: Path):
    a = tmp_path / "a.toml"
    a.write_text(f'extends = "{tmp_path / "a.toml"}"\n')
    with pytest.raises(ConfigError, match="cycle"):
        load_config(a)


def test_t_end_shorter_than_a_cycle_rejected():
    with pytest.raises(ConfigError, match=r"simulation\.t_end = 0\.5"):
        load_config("prescribed", {"simulation.t_end": 0.5})
