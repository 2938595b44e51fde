"""Shared fixtures: source-tree import path, a pure-Python stand-in for the compiled core
(exercises the run loop, checkpoints and the CLI without Rust), CLI runners."""
from __future__ import annotations

import os
import pickle
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PYTHON_SRC = ROOT / "python"
try:
    import hydrofrac  # noqa: F401  (installed, e.g. by maturin develop)
except ImportError:  # running from the source tree
    sys.path.insert(0, str(PYTHON_SRC))
    import hydrofrac  # noqa: F401

os.environ.setdefault("MPLBACKEND", "Agg")

try:
    from hypothesis import settings as _hypothesis_settings
except ImportError:  # the property tests skip themselves
    pass
else:
    # The suite is the gate of every change: the same property examples on every run (derived
    # from each test, not from the clock), so a CI result can be reproduced. HYPOTHESIS_PROFILE=
    # explore draws fresh random examples, for looking for new counterexamples by hand.
    _hypothesis_settings.register_profile("gate", derandomize=True)
    _hypothesis_settings.register_profile("explore", derandomize=False)
    _hypothesis_settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "gate"))


def _has_core() -> bool:
    try:
        import hydrofrac._core  # noqa: F401
    except ImportError:
        return False
    return True


HAS_CORE = _has_core()


@pytest.fixture
def real_core():
    """The compiled core, or skip the test (until the lead's core lands)."""
    return pytest.importorskip("hydrofrac._core")


# ------------------------------------------------------------------ fake core
class FakeParameterError(ValueError):
    """Like the core's ParameterError: the message starts with the field, ``.field`` names it."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field


class FakeSimulationError(RuntimeError):
    pass


class FakeSimulation:
    """Deterministic toy dynamics with the `_core.Simulation` surface the run loop uses.
    ``FakeSimulation.controls`` (the ``fake_core`` fixture's value) steers it: ``fail_at``
    (step raising SimulationError), ``interrupt_at`` (step raising KeyboardInterrupt, once),
    ``settle_steps`` (length of the settling phase, default 3)."""

    controls: dict = {}

    def __init__(self, params: dict, polygons=None):
        if params.get("dt", 1.0) <= 0:
            raise FakeParameterError("dt", f"must be a finite number > 0, got {params['dt']}")
        self._p = dict(params)
        n = int(params["nx"]) * int(params["ny"])
        rng = np.random.default_rng(int(params["seed"]))
        self._pos = np.c_[rng.random((n, 2)) * params["cell"], np.zeros(n)]
        self._vel = np.zeros((n, 3))
        self._steps = 0
        self._fluid_steps = 0
        self._settle = int(FakeSimulation.controls.get("settle_steps", 3))
        self._broken: list[int] = []
        self._stop = None

    # -- state
    dt = property(lambda s: s._p["dt"])
    critical_dt = property(lambda s: 10 * s._p["dt"])
    time = property(lambda s: s._fluid_steps * s._p["dt"])
    step_count = property(lambda s: s._steps)
    phase = property(lambda s: "stopped" if s._stop else ("settling" if s._steps < s._settle else "running"))
    stop_reason = property(lambda s: s._stop)
    n_polygons = property(lambda s: len(s._pos))
    active = property(lambda s: np.arange(len(s._pos)) != len(s._pos) // 2)
    n_broken = property(lambda s: len(s._broken))
    kinetic_energy = property(lambda s: float(0.5 * np.sum(s._vel ** 2)))
    elastic_energy = property(lambda s: float(np.sum(s._pos[:, 2] ** 2)))
    pressure = property(lambda s: s._p["p0"] / (1.0 + s.time))
    fracture_area = property(lambda s: 1.0 + s.time)
    fracture_perimeter = property(lambda s: 4.0 + len(s._broken))
    fracture_volume = property(lambda s: s._p["thickness"] * s.time)
    lost_volume = property(lambda s: 0.0)
    q_lost = property(lambda s: 0.0)
    injected_volume = property(lambda s: 0.0)
    breakdown = property(lambda s: None)
    pump_start_time = property(lambda s: None)
    n_wet_sides = property(lambda s: 4)

    @property
    def positions(self):
        return self._pos.copy()

    @positions.setter
    def positions(self, v):
        self._pos = np.array(v, dtype=float).reshape(self._pos.shape)

    @property
    def velocities(self):
        return self._vel.copy()

    @velocities.setter
    def velocities(self, v):
        self._vel = np.array(v, dtype=float).reshape(self._vel.shape)

    def step(self, n: int, until=None) -> int:
        done = 0
        t_end = self._p["t_end"]
        for _ in range(n):
            if self._stop:
                break
            settling = self._steps < self._settle
            if until is not None and not settling and self.time >= until - 0.5 * self._p["dt"]:
                break
            if self._steps == FakeSimulation.controls.get("interrupt_at"):
                FakeSimulation.controls.pop("interrupt_at")
                raise KeyboardInterrupt
            if self._steps == FakeSimulation.controls.get("fail_at"):
                raise FakeSimulationError(f"simulation diverged at step {self._steps} (polygon 3): "
                                          "non-finite position; likely cause: dt too large")
            k = self._steps
            self._vel[:, 0] = np.sin(0.1 * k + self._pos[:, 1])
            self._pos += self._p["dt"] * self._vel
            self._pos[:, 2] = np.cos(self._pos[:, 0] * 1e3)
            self._steps += 1
            if self._steps > self._settle:
                self._fluid_steps += 1
                if self._fluid_steps % 7 == 0:
                    self._broken.append(len(self._broken))
            done += 1
            if self.time >= t_end - 1e-12:
                self._stop = "t_end"
            if until is not None and settling and self._steps >= self._settle:
                break  # the phase changed: the real core returns here too
        return done

    # -- geometry and records
    def polygons(self):
        return [self.polygon(i) for i in np.flatnonzero(self.active)]

    def polygon(self, i):
        x, y = self._pos[i, :2]
        return np.array([[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1]], dtype=float)

    def beams(self):
        n = len(self._pos)
        i = np.arange(n - 1)
        intact = np.ones(n - 1, bool)
        intact[np.array(self._broken, dtype=int) % (n - 1)] = False
        x, y = self._pos[:-1, 0] + 0.5, self._pos[:-1, 1]
        side = np.c_[x, y - 0.5, x, y + 0.5]  # the unit side between neighbours along x
        return {"i": i, "j": i + 1, "intact": intact, "side_length": np.ones(n - 1), "x": x, "y": y, "side": side}

    def events(self):
        b = np.array(self._broken, dtype=np.int64)
        m = len(b)
        return {"time": b * 1.0, "step": b, "beam": b, "i": b, "j": b + 1,
                "mode": np.array(["tension"] * m, dtype=str), "x": np.zeros(m), "y": np.zeros(m),
                "energy": np.ones(m)}

    def fracture_boundary(self):
        return np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0 + self.time]])

    def wet_sides(self):
        return np.array([[0.0, 0.0, 1.0, 0.0]])

    def pore_pressure(self):
        return np.full((3, 4), self.pressure), (0.0, 0.0, 4.0, 3.0)

    def checkpoint_bytes(self) -> bytes:
        return pickle.dumps(self.__dict__)

    def update_stop_rules(self, changes: dict) -> None:
        allowed = {"t_end", "stop_at_equilibrium", "equilibrium_window", "equilibrium_tolerance",
                   "target_volume", "stop_at_breakthrough"}
        for key in changes:
            if key not in allowed:
                raise ValueError(f"{key}: cannot change in a running simulation")
        self._p.update(changes)
        if self._stop == "t_end" and "t_end" in changes:
            self._stop = None

    open_fluid_loops = property(lambda s: 0)

    @staticmethod
    def from_checkpoint_bytes(data: bytes) -> "FakeSimulation":
        sim = FakeSimulation.__new__(FakeSimulation)
        sim.__dict__.update(pickle.loads(data))
        return sim


def _fake_module() -> types.ModuleType:
    mod = types.ModuleType("hydrofrac._core")
    mod.Simulation = FakeSimulation
    mod.SimulationError = FakeSimulationError
    mod.ParameterError = FakeParameterError
    mod.critical_dt = lambda params: 10 * params["dt"]
    return mod


@pytest.fixture
def fake_core(monkeypatch):
    """Replace ``hydrofrac._core`` by the fake for this test; returns its control dict."""
    import hydrofrac

    mod = _fake_module()
    FakeSimulation.controls = {}
    monkeypatch.setitem(sys.modules, "hydrofrac._core", mod)
    monkeypatch.setattr(hydrofrac, "_core", mod, raising=False)
    yield FakeSimulation.controls
    FakeSimulation.controls = {}


# ------------------------------------------------------------------ CLI runners
@pytest.fixture
def cli(capsys):
    """Run ``hydrofrac ARGS`` in-process: returns (exit code, stdout, stderr)."""
    from hydrofrac.cli import main

    def run(*args: str):
        code = main([str(a) for a in args])
        out = capsys.readouterr()
        return code, out.out, out.err

    return run


def cli_env() -> dict:
    env = dict(os.environ)
    package_root = str(Path(hydrofrac.__file__).absolute().parent.parent)  # the hydrofrac under test
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    env["MPLBACKEND"] = "Agg"
    return env


def run_cli_subprocess(*args: str, cwd=None, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run ``python -m hydrofrac.cli ARGS`` in a subprocess with the source tree on the path."""
    return subprocess.run([sys.executable, "-m", "hydrofrac.cli", *map(str, args)], cwd=cwd,
                          env=cli_env(), capture_output=True, text=True, timeout=timeout)


TABLE_I_ROCK = ("young_modulus", "shear_modulus", "granular_modulus", "damping", "threshold_tensile",
                "threshold_shear", "threshold_angle", "bond_rest_state", "loading")


def table_i(cfg):
    """``cfg`` with the rock and loading of Table I (the Config defaults): the bundled ``quick``
    scenario uses the calibrated rock, some tests need the paper's."""
    from hydrofrac import Config

    defaults = Config()
    return cfg.replace(**{k: getattr(defaults, k) for k in TABLE_I_ROCK})


def faster_injection(factor: float, **over):
    """fig11-cal with the injection `factor` x faster and its static fatigue as much faster
    (tau0 / factor): the same ramp and creep, in time divided by `factor`."""
    import hydrofrac as hf

    cfg = hf.scenario("fig11-cal")
    return cfg.replace(injection_rate=cfg.injection_rate * factor, fatigue_time=cfg.fatigue_time / factor, **over)
