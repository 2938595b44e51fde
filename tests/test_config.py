"""Config model, TOML tables, round trips, errors, scenarios (pure Python, no core)."""
from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

import hydrofrac as hf
from hydrofrac.config import CORE_KEYS, PYTHON_ONLY_KEYS, Config, ConfigError, load_config, save_config
from typing import Literal



def test_defaults_are_table_one():
    c = Config()
    assert (c.dt, c.density, c.young_modulus, c.shear_modulus, c.granular_modulus) == (
        1e-4, 3000.0, 34.5e9, 13.8e9, 69e9)
    assert (c.thickness, c.damping, c.threshold_tensile, c.viscosity) == (0.3, 1.622e5, 0.02, 1e-3)
    assert c.permeability == pytest.approx(5 * 9.869233e-16, rel=1e-3)  # 5 mD
    assert (c.nx, c.ny, c.cell, c.record_every, c.snapshot_every, c.checkpoint_every) == (
        25, 25, 4.8, 1.0, 10.0, 60.0)
    assert c.t_end is None and c.target_volume is None and c.hole is None


def test_defaults_match_the_core_params():
    """Every Config default equals the core's own default (``Params::default()``, exported by
    the core), and every core parameter is a Config field."""
    from hydrofrac import _core

    core = _core.default_params()
    assert len(core) > 40
    c = Config()
    assert set(core) <= set(Config.model_fields), set(core) - set(Config.model_fields)
    lattice = {"nx", "ny", "cell", "seed", "jitter"}  # the tessellation's, not Params'
    assert set(core) == set(CORE_KEYS) - lattice
    for name, default in core.items():
        value = getattr(c, name)
        if name == "threshold_seed":  # None in Python: the rock's seed, whose default it is
            assert value is None and default == c.seed, name
        elif isinstance(default, float) and math.isinf(default):
            assert value is None and c.core_params()[name] == math.inf, name
        elif isinstance(value, tuple):
            assert value == tuple(default), name
        else:
            assert value == default and type(value) is type(default), name


def test_every_field_has_a_description():
    for name, info in Config.model_fields.items():
        assert info.description, name


def test_core_params_has_only_core_keys_and_inf_for_none():
    p = Config(hole=(10.0, 20.0)).core_params()
    assert set(p) == set(CORE_KEYS) - {"threshold_seed"} and not set(p) & set(PYTHON_ONLY_KEYS)
    assert p["t_end"] == math.inf and p["target_volume"] == math.inf
    assert p["hole"] == (10.0, 20.0) and p["neighbor_skin"] is None
    assert Config(t_end=5.0).core_params()["t_end"] == 5.0


def test_replace_validates_and_is_frozen():
    c = Config().replace(sigma_x=69e6, nx=40)
    assert (c.sigma_x, c.nx) == (69e6, 40)
    with pytest.raises(ConfigError, match=r"^nxx: unknown field.*'nx'"):
        Config().replace(nxx=3)
    with pytest.raises(ConfigError, match=r"^nx: "):
        Config().replace(nx=0)
    with pytest.raises(Exception):
        c.nx = 3  # frozen
    assert Config(t_end=float("inf")).t_end is None


@pytest.mark.parametrize("cfg", [Config(), Config(hole=(1.5, 2.5), t_end=10.0, neighbor_skin=0.1,
                                                  checkpoint_every=None, snapshot_every=None,
                                                  fluid_model="injection", leakoff=True)])
def test_toml_round_trip(tmp_path, cfg):
    path = save_config(cfg, tmp_path / "c.toml")
    assert load_config(path) == cfg
    assert hf.config.parse_config_text(cfg.to_toml()) == cfg


def test_tables_and_flat_keys_mix(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('name = "x"\nnx = 10\n[rock]\nny = 12\n[fluid]\nfluid_model = "column"\n'
                 '[leakoff]\nleakoff = true\n[run]\ndt = 5e-5\nt_end = 3.0\n')
    c = load_config(f)
    assert (c.nx, c.ny, c.fluid_model, c.dt, c.leakoff, c.t_end) == (10, 12, "column", 5e-5, True, 3.0)


BAD_TOML = {
    "malformed": ("nx = = 3\n", r"invalid TOML"),
    "unknown key": ("[rock]\nyoung = 1e9\n", r"^young: unknown field"),
    "unknown table": ("[rocks]\nnx = 3\n", r"^rocks: unknown table"),
    "key twice": ("nx = 3\n[rock]\nnx = 4\n", r"^nx: given twice"),
    "key in the wrong table": ("[fluid]\ndt = 5e-5\n", r"^dt: belongs in \[run\], not in \[fluid\]"),
    "wrong type": ('nx = "ten"\n', r"^nx: .*integer"),
    "float for int": ("nx = 2.5\n", r"^nx: .*integer"),
    "negative modulus": ("young_modulus = -1.0\n", r"^young_modulus: must be > 0, got -1.0 \(allowed: finite number > 0"),
    "dt nan": ("dt = nan\n", r"^dt: .*finite"),
    "fluid_model typo": ('fluid_model = "colum"\n', r"^fluid_model: .*allowed: one of 'none'"),
    "loading typo": ('loading = "quasistatic"\n', r"^loading: .*allowed: one of 'dynamic', 'quasi_static'\)$"),
    "boundary typo": ('boundary = "wall"\n', r"^boundary: .*allowed: one of 'free', 'walls', 'elastic'\)$"),
    "nx zero": ("nx = 0\n", r"^nx: .*>= 2"),
    "nx one": ("nx = 1\nny = 1\n", r"^nx: .*>= 2"),
    "threshold above one": ("threshold_tensile = 2.0\n", r"^threshold_tensile: .*<= 1"),
    "damping factor above one": ("quasi_static_damping_factor = 1.5\n", r"^quasi_static_damping_factor: .*<= 1"),
    "bool as int": ("leakoff = 1\n", r"^leakoff: .*bool"),
    "hole wrong length": ("hole = [1.0]\n", r"^hole\[1\]: "),
    "negative t_end": ("t_end = -1.0\n", r"^t_end: must be > 0"),
    "negative pump rate": ("[fluid]\ncolumn_pump_rate = -0.01\n", r"^column_pump_rate: must be >= 0"),
    # Scales whose products (mass, inertia, stiffness) would leave floating-point range.
    "tiny cell": ("cell = 1e-300\n", r"^cell: must be >= 1e-30, got 1e-300 \(allowed: finite number >= 1e-30 and <= 1e\+30\)$"),
    "huge density": ("density = 1e300\n", r"^density: must be <= 1e\+30"),
    "tiny thickness": ("thickness = 1e-300\n", r"^thickness: must be >= 1e-30"),
}


@pytest.mark.parametrize("kind", sorted(BAD_TOML))
def test_bad_toml_gives_one_line_error_naming_the_field(tmp_path, kind):
    text, pattern = BAD_TOML[kind]
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(f)
    message = str(info.value)
    assert "\n" not in message
    if pattern.startswith("^") and kind != "malformed":
        assert re.search(pattern, message), message
    else:
        assert re.search(pattern, message) and str(f) in message, message


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match="is a directory"):
        load_config(tmp_path)


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


# ------------------------------------------------------------------ scenarios
EXPECTED = {"fig4", "fig7", "fig8", "fig8a", "fig8b", "fig8c", "fig9", "fig11", "quick"}


def test_all_scenarios_load_and_describe_themselves():
    listed = hf.list_scenarios()
    assert EXPECTED <= set(listed)
    for name, description in listed.items():
        assert description and "\n" not in description, name
        assert hf.scenario(name).name == name


def test_scenarios_follow_the_paper():
    fig4, fig7, fig11 = hf.scenario("fig4"), hf.scenario("fig7"), hf.scenario("fig11")
    assert (fig4.nx, fig4.ny, fig4.sigma_x, fig4.sigma_y, fig4.fluid_model, fig4.p0) == (
        20, 20, 0.0, 0.0, "column", 47e6)
    assert fig4.target_volume is not None and fig4.target_volume > 0
    assert fig4.stop_at_equilibrium  # an arrest below the stop volume ends the run
    assert fig7.stop_at_equilibrium and fig7.t_end == 1800.0 and fig7.nx == 20
    for name, sx in (("fig8a", 34.5e6), ("fig8b", 69e6), ("fig8c", 103.5e6)):
        c = hf.scenario(name)
        assert (c.nx, c.sigma_x, c.sigma_y, c.fluid_model, c.p0) == (25, sx, 34.5e6, "column", 103.5e6)
        assert c.stop_at_equilibrium
    assert hf.scenario("fig8").model_dump(exclude={"name", "description"}) == \
        hf.scenario("fig8c").model_dump(exclude={"name", "description"})
    assert hf.scenario("fig9").record_every == 1.0 and hf.scenario("fig9").sigma_x == 103.5e6
    assert (fig11.fluid_model, fig11.injection_rate, fig11.leakoff, fig11.t_end, fig11.nx) == (
        "injection", 0.0069, True, 2600.0, 25)
    quick = hf.scenario("quick")
    assert (quick.nx, quick.ny, quick.t_end, quick.fluid_model) == (8, 8, 0.2, "column")


def test_unknown_scenario_lists_the_names():
    with pytest.raises(ValueError, match=r"fig99: unknown scenario \(allowed: .*fig11.*quick"):
        hf.scenario("fig99")


def test_config_follows_the_core_schema():
    """The core exports its parameter schema; every core field of Config has its kind, choices,
    optionality, range and unit (a field the core adds or changes shows here)."""
    import typing

    from hydrofrac import _core

    spec = {s["name"]: s for s in _core.param_spec()}
    assert set(spec) == set(_core.default_params())
    for name, s in spec.items():
        info = Config.model_fields[name]
        annotation = info.annotation
        optional = type(None) in typing.get_args(annotation)
        assert optional == s["optional"], name
        base = [a for a in typing.get_args(annotation) if a is not type(None)][0] if optional else annotation
        if s["kind"] == "choice":
            assert typing.get_origin(base) is Literal and list(typing.get_args(base)) == s["choices"], name
        else:
            expected = {"real": float, "integer": int, "flag": bool, "point": tuple[float, float]}[s["kind"]]
            assert base == expected, (name, base)
        if s["kind"] in ("real", "integer"):
            assert f"({s['unit']})" in info.description, name
            bounds = {type(m).__name__.lower(): getattr(m, type(m).__name__.lower()) for m in info.metadata}
            low = "ge" if s["min_inclusive"] else "gt"
            assert bounds.get(low) == (s["min"] if math.isfinite(s["min"]) else None), name
            high = "le" if s["max_inclusive"] else "lt"
            assert bounds.get(high) == (s["max"] if math.isfinite(s["max"]) else None), name


@pytest.mark.parametrize("field, value", [("dt", -1.0), ("threshold_tensile", 1.5), ("loading", "fast"),
                                          ("nx", 0), ("quasi_static_max_speedup", 0)])
def test_the_core_names_a_bad_parameter_in_field(field, value):
    """Passed straight to the core (past Config's checks), a bad value raises the core's
    ParameterError, a ValueError whose ``.field`` names the parameter."""
    from hydrofrac import _core

    params = Config().core_params()
    params[field] = value
    with pytest.raises(_core.ParameterError) as err:
        _core.Simulation(params)
    assert err.value.field == field and str(err.value).startswith(f"{field}:")
    assert "\n" not in str(err.value)


def test_column_pump_rate_is_refused_for_a_law_it_cannot_pump():
    """The pump raises the column of Eq. (9) only, and starts when the equilibrium rule fires:
    with any other pressure law, or without the rule, it is an error naming the field, not
    silently ignored."""
    import hydrofrac as hf

    for law in ("injection", "constant", "none"):
        cfg = Config(nx=6, ny=6, fluid_model=law, column_pump_rate=0.0069)
        with pytest.raises(ConfigError, match=rf"^column_pump_rate: pumps the column law only: must be 0 with fluid_model = {law}"):
            hf.Simulation(cfg)
    with pytest.raises(ConfigError, match=r"^column_pump_rate: starts when the equilibrium rule fires: needs stop_at_equilibrium = true"):
        hf.Simulation(Config(nx=6, ny=6, fluid_model="column", column_pump_rate=0.0069))
    hf.Simulation(Config(nx=6, ny=6, fluid_model="column", column_pump_rate=0.0069, stop_at_equilibrium=True))
