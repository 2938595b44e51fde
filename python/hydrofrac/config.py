"""Run configuration: one validated, immutable pydantic model with the paper's Table I defaults.

Field names are those of docs/PYTHON_API_CONTRACT.md; the core keys are passed
as they are to ``hydrofrac._core.Simulation``. A TOML file may group fields in the tables
``[rock] [stress] [fluid] [leakoff] [run]``; a key in a table must be in its own table (or at
the top level).
"""
from __future__ import annotations

import difflib
import math
import os
import sys
import typing
from pathlib import Path
from typing import Any, Literal, Optional, Union

import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from . import _core

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Config", "ConfigError", "load_config", "save_config", "parse_config_text", "TABLES"]


class ConfigError(ValueError):
    """Bad configuration. ``str(err)`` is one line: ``field: message (allowed: ...)``."""

    def __init__(self, message: str, field: Optional[str] = None):
        super().__init__(message)
        self.field = field


def _f(default: Any, description: str, **constraints: Any) -> Any:
    """A Python-only field (the run loop's, the tessellation's)."""
    return Field(default, description=description, **constraints)


#: The core's parameter schema (``_core.param_spec()``, crates/dem-core/src/model/spec.rs): the
#: one source of every core parameter's default, range, unit and description.
CORE_SPEC: dict[str, dict[str, Any]] = {s["name"]: s for s in _core.param_spec()}


def _core(name: str, **python: Any) -> Any:
    """The field of core parameter ``name``, built from the core's schema: its default (``None``
    where the core's is "no limit"), range (ge/gt/le/lt) and description with the unit.
    ``python`` adds Python-side settings (``default=None`` for a value derived in Python)."""
    spec = CORE_SPEC[name]
    constraints: dict[str, Any] = {}
    if spec["kind"] in ("real", "integer"):
        if math.isfinite(spec["min"]):
            constraints["ge" if spec["min_inclusive"] else "gt"] = spec["min"]
        if math.isfinite(spec["max"]):
            constraints["le" if spec["max_inclusive"] else "lt"] = spec["max"]
    default = spec["default"]
    if spec["optional"] and isinstance(default, float) and math.isinf(default):
        default = None
    # The unit after the quantity's name, before any "; none = ..." note.
    head, sep, note = spec["description"].partition("; ")
    unit = f" ({spec['unit']})" if spec["kind"] in ("real", "integer", "point") else ""
    fields = {"default": default, "description": head + unit + sep + note, **constraints, **python}
    return Field(fields.pop("default"), **fields)


class Config(BaseModel):
    """Every parameter of a run (SI units). The core parameters' defaults (the paper's Table I),
    ranges, units and descriptions come from the core's schema (``CORE_SPEC``)."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False,
                              validate_default=True)

    # --- meta (Python only)
    name: str = _f("custom", "Short name of the run (used for the run directory)")
    description: str = _f("", "One-line description of the run")
    # --- tessellation
    nx: int = _f(25, "Number of lattice cells (polygons) along x (-)", ge=2, le=2000)
    ny: int = _f(25, "Number of lattice cells (polygons) along y (-)", ge=2, le=2000)
    cell: float = _f(4.8, "Side of a lattice cell (m); 25 x 4.8 m = 120 m domain",
                     ge=CORE_SPEC["thickness"]["min"], le=CORE_SPEC["thickness"]["max"])  # the core's scale range
    seed: int = _f(1, "Seed of the Voronoi sites (-)", ge=0, le=2**63 - 1)
    jitter: float = _f(1.0, "Fraction of the cell over which the Voronoi site is random (-)", ge=0, le=1)
    # --- rock (Table I); the core parameters' defaults, ranges and descriptions are the core's
    thickness: float = _core("thickness")
    density: float = _core("density")
    young_modulus: float = _core("young_modulus")
    shear_modulus: float = _core("shear_modulus")
    granular_modulus: float = _core("granular_modulus")
    contact_law: Literal["energy_conserving", "paper"] = _core("contact_law")
    contact_chord: Literal["farthest_pair", "area_gradient"] = _core("contact_chord")
    contact_friction: float = _core("contact_friction")
    contact_shear_ratio: float = _core("contact_shear_ratio")
    damping: float = _core("damping")
    threshold_tensile: float = _core("threshold_tensile")
    threshold_shear: float = _core("threshold_shear")
    threshold_angle: float = _core("threshold_angle")
    threshold_distribution: Literal["uniform", "power_law", "weibull"] = _core("threshold_distribution")
    threshold_exponent: float = _core("threshold_exponent")
    threshold_weibull_modulus: float = _core("threshold_weibull_modulus")
    fatigue_time: float = _core("fatigue_time")
    fatigue_exponent: float = _core("fatigue_exponent")
    fatigue_onset: float = _core("fatigue_onset")
    threshold_seed: Optional[int] = _core("threshold_seed", default=None)
    bond_rest_state: Literal["tessellation", "settled", "mean_stress"] = _core("bond_rest_state")
    # --- tectonic stress
    sigma_x: float = _core("sigma_x")
    sigma_y: float = _core("sigma_y")
    border_width: float = _core("border_width")
    boundary: Literal["free", "walls", "elastic"] = _core("boundary")
    far_field_shear_modulus: Optional[float] = _core("far_field_shear_modulus")
    stress_ramp_time: float = _core("stress_ramp_time")
    settle_tolerance: float = _core("settle_tolerance")
    settle_max_time: float = _core("settle_max_time")
    settle_remap: bool = _core("settle_remap")
    # --- fluid
    fluid_model: Literal["none", "constant", "column", "injection"] = _core("fluid_model")
    p0: float = _core("p0")
    injection_rate: float = _core("injection_rate")
    column_pump_rate: float = _core("column_pump_rate")
    column_section: float = _core("column_section")
    fluid_density: float = _core("fluid_density")
    gravity: float = _core("gravity")
    fluid_outline: Literal["side_starts", "whole_sides"] = _core("fluid_outline")
    hole: Optional[tuple[float, float]] = _core("hole", strict=False)
    # --- leak-off
    leakoff: bool = _core("leakoff")
    permeability: float = _core("permeability")
    viscosity: float = _core("viscosity")
    reservoir_pressure: float = _core("reservoir_pressure")
    leakoff_spacing: float = _core("leakoff_spacing")
    leakoff_every: int = _core("leakoff_every")
    pore_storage: float = _core("pore_storage")
    pore_time_step: float = _core("pore_time_step")
    well_wall: Literal["open", "sealed"] = _core("well_wall")
    # --- numerics and stopping
    dt: float = _core("dt")
    force_dt: bool = _core("force_dt")
    neighbor_skin: Optional[float] = _core("neighbor_skin")
    t_end: Optional[float] = _core("t_end")
    stop_at_equilibrium: bool = _core("stop_at_equilibrium")
    equilibrium_window: float = _core("equilibrium_window")
    equilibrium_tolerance: float = _core("equilibrium_tolerance")
    target_volume: Optional[float] = _core("target_volume")
    stop_at_breakthrough: bool = _core("stop_at_breakthrough")
    loading: Literal["dynamic", "quasi_static"] = _core("loading")
    quasi_static_max_speedup: int = _core("quasi_static_max_speedup")
    quasi_static_force_tolerance: float = _core("quasi_static_force_tolerance")
    quasi_static_quiet_steps: int = _core("quasi_static_quiet_steps")
    quasi_static_sync_every: float = _core("quasi_static_sync_every")
    quasi_static_local_lag: bool = _core("quasi_static_local_lag")
    quasi_static_damping_factor: float = _core("quasi_static_damping_factor")
    # --- run loop and outputs (Python only)
    record_every: float = _f(1.0, "Interval between history rows (s of fluid time)", gt=0)
    snapshot_every: Optional[float] = _f(10.0, "Interval between snapshots (s); None = only the last", gt=0)
    checkpoint_every: Optional[float] = _f(60.0, "Interval between checkpoints (s); None = never", gt=0)
    vtk: bool = _f(True, "Write VTK files and a .pvd series with the run directory")

    def __init__(self, **data: Any) -> None:
        """``Config(nx=...)`` validates as ``replace`` does: a bad field raises a one-line
        ConfigError naming it (``validate_config`` builds through here too)."""
        try:
            super().__init__(**_plain_scalars(data))
        except ValidationError as err:
            raise _error_from_pydantic(err) from None

    @field_validator("name")
    @classmethod
    def _name_is_a_file_name(cls, v: str) -> str:
        """The run directory is named after it (``runs/<name>-<stamp>``): one plain path
        component, so a run never lands outside ``runs/``."""
        if not v.strip() or v in (".", "..") or any(c in v for c in "/\\\0"):
            raise ValueError("must be a non-empty file name without / or \\ (not '.' or '..')")
        return v

    @field_validator("t_end", "target_volume", "neighbor_skin", "snapshot_every",
                     "checkpoint_every", mode="before")
    @classmethod
    def _inf_means_none(cls, v: Any) -> Any:
        """``inf`` (as the core spells 'no limit') is accepted and stored as None."""
        if isinstance(v, float) and math.isinf(v) and v > 0:
            return None
        return v

    # ---------------------------------------------------------------- API
    def replace(self, **changes: Any) -> "Config":
        """A validated copy with ``changes`` applied; an unknown name raises ConfigError."""
        for key in changes:
            if key not in type(self).model_fields:
                raise ConfigError(_unknown_message(key), key)
        return validate_config({**self.model_dump(), **changes})

    def core_params(self) -> dict[str, Any]:
        """The flat dict for ``hydrofrac._core.Simulation`` (core keys only; None -> inf for
        ``t_end`` and ``target_volume``; ``hole`` as an (x, y) tuple)."""
        out = {k: getattr(self, k) for k in CORE_KEYS}
        for key in ("t_end", "target_volume"):
            if out[key] is None:
                out[key] = math.inf
        if out["threshold_seed"] is None:
            del out["threshold_seed"]  # the core then uses the rock's seed
        if out["hole"] is not None:
            out["hole"] = tuple(float(v) for v in out["hole"])
        return out

    def to_toml(self) -> str:
        """TOML text grouped in tables; None fields are omitted. ``parse_config_text`` of it
        gives back an equal Config."""
        top: dict[str, Any] = {}
        tables: dict[str, dict[str, Any]] = {t: {} for t in TABLES}
        for key, value in self.model_dump().items():
            if value is None:
                if type(self).model_fields[key].default is None:
                    continue
                value = math.inf  # "never" for a field whose default is not None
            if isinstance(value, tuple):
                value = list(value)
            table = TABLE_OF.get(key)
            (tables[table] if table else top)[key] = value
        top.update({t: d for t, d in tables.items() if d})
        return tomli_w.dumps(top)

    @property
    def domain(self) -> tuple[float, float, float, float]:
        """The domain rectangle (x0, y0, x1, y1) in m."""
        return (0.0, 0.0, self.nx * self.cell, self.ny * self.cell)


PYTHON_ONLY_KEYS = ("name", "description", "record_every", "snapshot_every", "checkpoint_every", "vtk")
CORE_KEYS = tuple(k for k in Config.model_fields if k not in PYTHON_ONLY_KEYS)

TABLES: dict[str, tuple[str, ...]] = {
    "rock": ("nx", "ny", "cell", "seed", "jitter", "thickness", "density", "young_modulus",
             "shear_modulus", "granular_modulus", "contact_law", "contact_chord", "contact_friction",
             "contact_shear_ratio", "damping", "threshold_tensile",
             "threshold_shear", "threshold_angle", "threshold_distribution", "threshold_exponent",
             "threshold_weibull_modulus", "threshold_seed", "fatigue_time", "fatigue_exponent", "fatigue_onset", "bond_rest_state"),
    "stress": ("sigma_x", "sigma_y", "border_width", "boundary", "far_field_shear_modulus",
               "stress_ramp_time", "settle_tolerance", "settle_max_time", "settle_remap"),
    "fluid": ("fluid_model", "p0", "injection_rate", "column_pump_rate", "column_section", "fluid_density", "gravity",
              "fluid_outline", "hole"),
    "leakoff": ("leakoff", "permeability", "viscosity", "reservoir_pressure", "leakoff_spacing",
                "leakoff_every", "pore_storage", "pore_time_step", "well_wall"),
    "run": ("dt", "force_dt", "neighbor_skin", "t_end", "stop_at_equilibrium",
            "equilibrium_window", "equilibrium_tolerance", "target_volume",
            "stop_at_breakthrough", "loading", "quasi_static_max_speedup",
            "quasi_static_force_tolerance", "quasi_static_quiet_steps", "quasi_static_sync_every",
            "quasi_static_local_lag", "quasi_static_damping_factor", "record_every",
            "snapshot_every", "checkpoint_every", "vtk"),
}
TABLE_OF = {key: table for table, keys in TABLES.items() for key in keys}
# Fields that may change when a run is resumed or extended: where it stops and what it writes.
RESUMABLE_KEYS = ("t_end", "stop_at_equilibrium", "equilibrium_window", "equilibrium_tolerance",
                  "target_volume", "stop_at_breakthrough", "record_every", "snapshot_every",
                  "checkpoint_every", "vtk", "description")


# ------------------------------------------------------------------ errors
def _unknown_message(key: str) -> str:
    by_lower = {k.lower(): k for k in Config.model_fields}  # "nX" and "Young_Modulus" too
    close = [by_lower[m] for m in difflib.get_close_matches(key.lower(), list(by_lower), n=1)]
    hint = f"did you mean {close[0]!r}?" if close else "`hydrofrac params` lists every key"
    return f"{key}: unknown field ({hint})"


def _allowed(name: str) -> str:
    """Human description of what the field accepts, from its annotation and constraints."""
    info = Config.model_fields.get(name)
    if info is None:
        return ""
    choices = typing.get_args(info.annotation) if typing.get_origin(info.annotation) is Literal else ()
    if choices:
        return "one of " + ", ".join(repr(c) for c in choices)
    if name == "hole":
        return "[x, y] pair of finite numbers, or omit for the domain centre"
    ann = info.annotation
    optional = info.default is None
    base = ann.__args__[0] if optional else ann  # Optional[X] -> X
    kind = {int: "integer", float: "finite number", bool: "true or false", str: "string"}.get(base, "value")
    bounds = []
    for m in info.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            val = getattr(m, attr, None)
            if val is not None:
                bounds.append(f"{sym} {val:g}")
    out = kind + (" " + " and ".join(bounds) if bounds else "")
    return out + (", or omit for none" if optional else "")


_BOUND_ERRORS = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", ">="),
                 "less_than": ("lt", "<"), "less_than_equal": ("le", "<=")}


def _error_from_pydantic(err: ValidationError) -> ConfigError:
    first = err.errors()[0]
    loc = first.get("loc") or ("config",)
    field = str(loc[0])
    where = field + "".join(f"[{p}]" for p in loc[1:])
    if first["type"] == "extra_forbidden":
        msg = _unknown_message(field)
    else:
        value = first.get("input")
        text = first["msg"].removeprefix("Value error, ")  # a validator's own message
        text = text[0].lower() + text[1:] if text else text
        bound = _BOUND_ERRORS.get(first["type"])
        if bound is not None:  # pydantic prints 1e-30 as 0.000...001
            text = f"must be {bound[1]} {first['ctx'][bound[0]]:g}"
        allowed = _allowed(field)
        msg = f"{where}: {text}, got {value!r}" + (f" (allowed: {allowed})" if allowed else "")
    more = len(err.errors()) - 1
    if more:
        msg += f" [+{more} more error{'s' if more > 1 else ''}]"
    return ConfigError(msg.replace("\n", " "), field)


def _plain_scalars(data: dict[str, Any]) -> dict[str, Any]:
    """NumPy scalars (``np.int64(6)`` from a loop over ``np.arange``) as the Python numbers the
    strict fields accept; anything else unchanged."""
    return {k: (v.item() if type(v).__module__ == "numpy" and hasattr(v, "item") and getattr(v, "ndim", 1) == 0
                else v) for k, v in data.items()}


def validate_config(data: dict[str, Any]) -> Config:
    """A Config from a plain dict, raising a one-line ConfigError instead of ValidationError
    (built by ``Config(**data)``: ``model_validate`` would wrap the error of ``__init__``)."""
    if not isinstance(data, dict):
        raise ConfigError(f"config: expected a table of keys, got {type(data).__name__}", "config")
    return Config(**data)


# ------------------------------------------------------------------ TOML
def flatten_tables(doc: dict[str, Any], source: str = "config") -> dict[str, Any]:
    """Merge the ``[rock] [stress] [fluid] [leakoff] [run]`` tables into one flat dict.
    A key given twice (in two tables, or at top level and in a table) is an error."""
    flat: dict[str, Any] = {}
    where: dict[str, str] = {}

    def put(key: str, value: Any, place: str) -> None:
        if key in flat:
            raise ConfigError(f"{key}: given twice (in {where[key]} and in {place})", key)
        flat[key] = value
        where[key] = place

    for key, value in doc.items():
        if isinstance(value, dict):
            if key not in TABLES:
                raise ConfigError(f"{key}: unknown table (allowed: {', '.join(TABLES)})", key)
            for sub, subval in value.items():
                if isinstance(subval, dict):
                    raise ConfigError(f"{key}.{sub}: nested tables are not allowed", sub)
                home = TABLE_OF.get(sub)
                if home is not None and home != key:
                    raise ConfigError(f"{sub}: belongs in [{home}], not in [{key}]", sub)
                put(sub, subval, f"[{key}]")
        else:
            put(key, value, "the top level")
    return flat


def parse_config_text(text: str, source: str = "config") -> Config:
    """Parse TOML text (tables allowed) into a validated Config."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{source}: invalid TOML: {err}".replace("\n", " "), source) from None
    return validate_config(flatten_tables(doc, source))


def load_config(path: Union[str, os.PathLike]) -> Config:
    """Read a TOML config file; every field is validated (ConfigError names the bad one)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file", str(p)) from None
    except IsADirectoryError:
        raise ConfigError(f"{p}: is a directory, expected a TOML file", str(p)) from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{p}: cannot read ({err})", str(p)) from None
    return parse_config_text(text, str(p))


def save_config(cfg: Config, path: Union[str, os.PathLike]) -> Path:
    """Write ``cfg.to_toml()`` to ``path`` atomically (temporary name, then rename)."""
    from .io import atomic_write_text

    return atomic_write_text(Path(path), cfg.to_toml())
