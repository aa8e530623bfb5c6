"""``simulation.accuracy``: the error budgets and the tolerances they resolve to
(docs/performance.md, "Error budget"), the precedence of an explicit rtol/atol, the refusal of an
unknown level, that the default tolerance holds the control ratio to its budget, and where a
method's looser entry (METHOD_TOLERANCES) applies."""

import pytest

from anguilliform import Config, ConfigError, Swimmer, load_config, simulate
from anguilliform.config.tolerances import ACCURACY_BUDGETS, METHOD_TOLERANCES, TOLERANCES
from anguilliform.numerics.policy import solver_method, solver_tolerances


@pytest.mark.parametrize("level", list(TOLERANCES))
@pytest.mark.parametrize(("preset", "drive"), [("control", "muscle"), ("prescribed", "prescribed"), ("cpg", "cpg")])  # fmt: skip
def test_levels_resolve_per_drive(level: str, preset: str, drive: str) -> None:
    cfg = load_config(preset, {"simulation.accuracy": level})
    assert cfg.drive.kind == drive
    assert (cfg.simulation.rtol, cfg.simulation.atol) == TOLERANCES[level][drive]


def test_levels_are_ordered_by_their_budgets() -> None:
    levels = sorted(ACCURACY_BUDGETS, key=ACCURACY_BUDGETS.__getitem__)
    assert levels == ["publication", "default", "exploration"]
    assert list(TOLERANCES) == list(ACCURACY_BUDGETS)
    for drive in ("muscle", "prescribed", "cpg"):
        rtols = [TOLERANCES[lv][drive][0] for lv in levels]
        assert rtols == sorted(rtols)


def test_default_level_is_the_default() -> None:
    for preset, drive in (("control", "muscle"), ("prescribed", "prescribed"), ("cpg", "cpg")):
        sim = load_config(preset).simulation
        assert sim.accuracy == "default"
        assert (sim.rtol, sim.atol) == TOLERANCES["default"][drive]
    assert (Config().simulation.rtol, Config().simulation.atol) == TOLERANCES["default"]["muscle"]


def test_explicit_tolerances_override_each_key_on_its_own() -> None:
    both = load_config(
        "cpg",
        {"simulation.accuracy": "exploration", "simulation.rtol": 1e-8, "simulation.atol": 1e-12},
    )
    assert (both.simulation.rtol, both.simulation.atol) == (1e-8, 1e-12)
    only = load_config("control", {"simulation.rtol": 1e-8})
    assert only.simulation.rtol == 1e-8
    assert only.simulation.atol == TOLERANCES["default"]["muscle"][1]


def test_replace_re_resolves_what_was_not_given() -> None:
    cfg = load_config("control")
    cpg = cfg.replace("drive.kind", "cpg")
    assert (cpg.simulation.rtol, cpg.simulation.atol) == TOLERANCES["default"]["cpg"]
    pub = cfg.replace("simulation.accuracy", "publication")
    assert (pub.simulation.rtol, pub.simulation.atol) == TOLERANCES["publication"]["muscle"]
    given = cfg.replace("simulation.rtol", 1e-8).replace("simulation.accuracy", "exploration")
    assert given.simulation.rtol == 1e-8  # given: kept
    assert given.simulation.atol == TOLERANCES["exploration"]["muscle"][1]
    copied = cfg.model_copy(update={"simulation": cfg.simulation.model_copy(update={"t_end": 5.0})})
    assert copied.replace("drive.kind", "cpg").simulation.rtol == TOLERANCES["default"]["cpg"][0]


def test_a_result_files_configuration_reloads_to_the_same_tolerances(tmp_path) -> None:
    cfg = load_config("cpg", {"simulation.accuracy": "exploration"})
    path = tmp_path / "run.toml"
    path.write_text(cfg.to_toml())
    again = load_config(path)
    assert (again.simulation.rtol, again.simulation.atol) == TOLERANCES["exploration"]["cpg"]


@pytest.mark.parametrize("bad", ["fast", "strict", "", "Default"])
def test_unknown_level_is_refused_naming_the_allowed_ones(bad: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config("control", {"simulation.accuracy": bad})
    msg = str(info.value)
    assert "simulation.accuracy" in msg and repr(bad) in msg
    for level in TOLERANCES:
        assert repr(level) in msg


def test_default_tolerance_holds_the_control_ratio_to_its_budget() -> None:
    """The new default against a tight run (rtol 1e-10): the control ratio within 2e-4 relative
    (N = 21, 3 s, the ratio of the third cycle; a few seconds)."""
    base = {"simulation.stop": "t_end", "simulation.t_end": 3.0}
    tight = simulate(
        load_config("control", {**base, "simulation.rtol": 1e-10, "simulation.atol": 1e-13})
    ).metrics()["wave_speed_ratio"]
    got = simulate(load_config("control", base)).metrics()["wave_speed_ratio"]
    assert abs(got - tight) <= ACCURACY_BUDGETS["default"] * abs(tight)


def test_the_methods_entry_holds_only_where_the_level_has_one() -> None:
    """The muscle drive's ark4 entry for ark4 (control at N = 100, which 'auto' runs with it);
    not for dopri5, nor where a tolerance was given, nor for a level or drive without one."""
    entry = METHOD_TOLERANCES["default"][("muscle", "ark4")]
    control = Swimmer.from_config(load_config("control", {"simulation.n_links": 100}))
    assert solver_method(control) == "ark4"
    assert solver_tolerances(control, "ark4") == entry
    assert solver_tolerances(control, "dopri5") == TOLERANCES["default"]["muscle"]
    for overrides in ({"simulation.rtol": 1e-6}, {"simulation.atol": 1e-9}):
        given = Swimmer.from_config(load_config("control", overrides))
        assert solver_tolerances(given, "ark4") == TOLERANCES["default"]["muscle"]
    publication = Swimmer.from_config(
        load_config("control", {"simulation.accuracy": "publication"})
    )
    assert solver_tolerances(publication, "ark4") == TOLERANCES["publication"]["muscle"]
    for preset in ("cpg", "prescribed"):
        sw = Swimmer.from_config(load_config(preset))
        assert solver_tolerances(sw, "ark4") == TOLERANCES["default"][sw.config.drive.kind]


def test_a_run_uses_its_methods_tolerances_and_keeps_the_configuration(tmp_path) -> None:
    """The run integrates with its method's entry (the same steps as with that entry given) and
    says so in its attributes and in its configuration (the entry given, the rest as given), so
    that its stored TOML reloads to the same run."""
    short = {"simulation.t_end": 1.0, "simulation.stop": "t_end", "simulation.n_links": 40}
    cfg = load_config("control", short)
    result = simulate(cfg)
    assert result.dataset.attrs["method"] == "ark4"
    rtol, atol = METHOD_TOLERANCES["default"][("muscle", "ark4")]
    assert (result.dataset.attrs["rtol"], result.dataset.attrs["atol"]) == (rtol, atol)
    given = simulate(cfg.replace({"simulation.rtol": rtol, "simulation.atol": atol}))
    assert given.dataset.attrs["nfev"] == result.dataset.attrs["nfev"]
    tight = simulate(cfg.replace("simulation.rtol", 1e-6))  # atol stays the level's
    assert tight.dataset.attrs["nfev"] > result.dataset.attrs["nfev"]
    assert result.config == cfg.replace({"simulation.rtol": rtol, "simulation.atol": atol})
    path = tmp_path / "run.toml"
    path.write_text(result.config.to_toml())
    again = simulate(load_config(path))
    assert again.dataset.attrs["nfev"] == result.dataset.attrs["nfev"]
