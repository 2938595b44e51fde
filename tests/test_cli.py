"""The `hydrofrac` command line: bad input (exit 2, one line, no traceback), scenarios,
validate, run/resume (fake core in-process; compiled core in a subprocess), Ctrl-C."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest

import hydrofrac as hf
from hydrofrac.cli import parse_set, UsageError
from conftest import cli_env, run_cli_subprocess

BAD_FILES = {
    "malformed": ("nx = = 3\n", "bad.toml"),
    "unknown_key": ("[rock]\nyoung = 1e9\n", "young"),
    "key_twice": ("[rock]\nnx = 3\n[run]\nnx = 4\n", "nx"),
    "wrong_type": ('[run]\ndt = "fast"\n', "dt"),
    "negative_modulus": ("young_modulus = -34.5e9\n", "young_modulus"),
    "dt_nan": ("dt = nan\n", "dt"),
    "fluid_model_typo": ('fluid_model = "injektion"\n', "fluid_model"),
    "nx_zero": ("nx = 0\n", "nx"),
    "threshold_above_one": ("threshold_shear = 1.5\n", "threshold_shear"),
}

BAD_ARGS = {
    "set_syntax": (["run", "quick", "--set", "nx"], "--set"),
    "set_empty_name": (["run", "quick", "--set", "=3"], "--set"),
    "set_out_of_range": (["run", "quick", "--set", "nx=-1"], "nx"),
    "set_unknown_field": (["run", "quick", "--set", "sigma_z=1e6"], "sigma_z"),
    "set_wrong_type": (["run", "quick", "--set", "leakoff=maybe"], "leakoff"),
    "unknown_scenario": (["run", "fig99"], "fig99"),
    "missing_file": (["run", "nope/none.toml"], "none.toml"),
    "bad_threads": (["run", "quick", "--threads", "zero"], "--threads"),
    "zero_threads": (["run", "quick", "--threads", "0"], "--threads"),
    "resume_without_checkpoint": (["run", "--resume", "{tmp}"], "--resume"),
    "validate_missing": (["validate", "missing.toml"], "missing.toml"),
    "plot_not_a_run": (["plot", "{tmp}"], "not a run directory"),
    "unknown_command": (["frobnicate"], "frobnicate"),
    "unknown_option": (["run", "quick", "--fast"], "--fast"),
}


def _assert_usage_error(proc: subprocess.CompletedProcess, needle: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("hydrofrac: error: ") and needle in lines[0], lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout


@pytest.mark.parametrize("kind", sorted(BAD_FILES))
def test_bad_config_file(tmp_path, kind):
    text, needle = BAD_FILES[kind]
    (tmp_path / "bad.toml").write_text(text)
    _assert_usage_error(run_cli_subprocess("run", tmp_path / "bad.toml", "--out", tmp_path / "o"), needle)


@pytest.mark.parametrize("kind", sorted(BAD_ARGS))
def test_bad_arguments(tmp_path, kind):
    args, needle = BAD_ARGS[kind]
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    _assert_usage_error(run_cli_subprocess(*args, cwd=tmp_path), needle)


def test_error_names_the_allowed_range(cli, tmp_path):
    (tmp_path / "c.toml").write_text("[rock]\nthreshold_tensile = -0.1\n")
    code, out, err = cli("validate", tmp_path / "c.toml")
    assert code == 2 and "threshold_tensile:" in err and "allowed: finite number > 0 and <= 1" in err


def test_parse_set_takes_toml_literals_with_string_fallback():
    assert parse_set("sigma_x=69e6") == ("sigma_x", 69e6)
    assert parse_set("nx = 40") == ("nx", 40)
    assert parse_set("leakoff=true") == ("leakoff", True)
    assert parse_set("hole=[1.0, 2.5]") == ("hole", [1.0, 2.5])
    assert parse_set("fluid_model=column") == ("fluid_model", "column")
    assert parse_set('name="a b"') == ("name", "a b")
    with pytest.raises(UsageError):
        parse_set("novalue=")


def test_scenarios_lists_one_line_each(cli):
    code, out, err = cli("scenarios")
    assert code == 0 and not err
    lines = out.strip().splitlines()
    assert len(lines) == len(hf.list_scenarios())
    assert any(line.startswith("fig11 ") for line in lines)


def test_params_prints_a_config_of_every_default(cli, tmp_path):
    """`hydrofrac params` lists every key of every table once, as TOML that loads back as the
    default config (keys without a default as comments), each with its description."""
    code, out, err = cli("params")
    assert code == 0 and not err
    path = tmp_path / "all.toml"
    path.write_text(out)
    assert hf.load_config(path) == hf.Config()
    entries = [line for line in out.splitlines() if line and not line.startswith("[")]
    named = [line.split()[1] if line.startswith("# ") else line.split()[0] for line in entries]
    assert sorted(named) == sorted(k for k in hf.Config.model_fields if k not in ("name", "description"))
    assert all("  # " in line for line in entries)
    code, out, _ = cli("params", "leakoff", "fatigue_time")
    assert code == 0 and "[leakoff]" in out and "fatigue_time = 0.0" in out and "[stress]" not in out
    code, _, err = cli("params", "no_such_key")
    assert code == 2 and "no_such_key" in err and len(err.strip().splitlines()) == 1


def test_validate_ok(cli, tmp_path):
    path = hf.save_config(hf.scenario("fig9"), tmp_path / "fig9.toml")
    code, out, _ = cli("validate", path)
    assert code == 0 and "ok" in out and "fig9" in out
    assert cli("validate", "quick", "--set", "nx=12")[0] == 0


# ------------------------------------------------------------------ run (fake core)
def _fake_plotting(monkeypatch, fail: bool = False) -> list:
    calls: list = []
    mod = types.ModuleType("hydrofrac.plotting")

    def plot_run(run, out_dir):
        calls.append((run, Path(out_dir)))
        if fail:
            raise RuntimeError("no figure today")
        (Path(out_dir) / "fig.png").write_bytes(b"png")
        return [Path(out_dir) / "fig.png"]

    mod.plot_run = plot_run
    monkeypatch.setitem(sys.modules, "hydrofrac.plotting", mod)
    return calls


def test_run_writes_the_run_directory_and_plots(fake_core, cli, tmp_path, monkeypatch):
    calls = _fake_plotting(monkeypatch)
    out = tmp_path / "run"
    code, stdout, err = cli("run", "quick", "--out", out, "--quiet", "--set", "dt=0.001")
    assert code == 0, err
    assert str(out) in stdout and "t_end" in stdout
    for name in ("config.toml", "history.csv", "events.csv", "snapshots.h5", "checkpoint.h5", "fracture.pvd"):
        assert (out / name).is_file(), name
    assert hf.load_config(out / "config.toml").dt == 0.001
    assert len(hf.load_result(out).history) == 21
    assert calls and calls[0][1] == out and (out / "fig.png").is_file()


def test_plot_failure_keeps_the_run(fake_core, cli, tmp_path, monkeypatch):
    _fake_plotting(monkeypatch, fail=True)
    code, _, err = cli("run", "quick", "--out", tmp_path, "--quiet", "--set", "dt=0.001")
    assert code == 0 and "plotting failed" in err and "Traceback" not in err
    assert len(hf.load_result(tmp_path).history) == 21


def test_default_scenario_and_out_dir(fake_core, cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _fake_plotting(monkeypatch)
    code, stdout, err = cli("run", "--quiet", "--set", "dt=0.01", "--set", "t_end=0.05",
                            "--set", "nx=4", "--set", "ny=4")
    assert code == 0, err
    (run_dir,) = (tmp_path / "runs").iterdir()
    assert run_dir.name.startswith("fig11-")
    assert hf.load_config(run_dir / "config.toml").fluid_model == "injection"


def test_interrupt_then_resume(fake_core, cli, tmp_path, monkeypatch):
    _fake_plotting(monkeypatch)
    fake_core["interrupt_at"] = 120
    code, _, err = cli("run", "quick", "--out", tmp_path, "--quiet", "--set", "dt=0.001")
    assert code == 130 and len(err.strip().splitlines()) == 1 and "--resume" in err
    assert (tmp_path / "checkpoint.h5").is_file()
    assert cli("run", "quick", "--out", tmp_path, "--quiet")[0] == 2  # refuses to overwrite
    code, stdout, err = cli("run", "--resume", tmp_path, "--quiet")
    assert code == 0, err and "resuming" in stdout
    assert len(hf.load_result(tmp_path).history) == 21


def test_threads_sets_rayon_before_the_core_loads(fake_core, cli, tmp_path, monkeypatch):
    monkeypatch.delenv("RAYON_NUM_THREADS", raising=False)
    _fake_plotting(monkeypatch)
    assert cli("run", "quick", "--out", tmp_path, "--quiet", "--threads", "3", "--set", "dt=0.001")[0] == 0
    assert os.environ["RAYON_NUM_THREADS"] == "3"
    monkeypatch.delenv("RAYON_NUM_THREADS")


# ------------------------------------------------------------------ compiled core
_THREADS_PROBE = """
import os, sys
from hydrofrac.cli import main
code = main(sys.argv[1:])
print("THREADS", len(os.listdir("/proc/self/task")), code)
"""


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="counts threads in /proc")
def test_threads_flag_sizes_the_worker_pool_although_the_core_is_loaded(real_core, tmp_path):
    # The config loads the core's module (its schema) before --threads is read; the worker pool
    # is built at the first step, so the flag must still decide its size.
    counts = {}
    for n in (1, 3):
        args = ["run", "quick", "--out", tmp_path / f"t{n}", "--quiet", "--threads", str(n),
                "--set", "t_end=0.002"]
        proc = subprocess.run([sys.executable, "-c", _THREADS_PROBE, *map(str, args)], env=cli_env(),
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        assert "no effect" not in proc.stderr
        line = [ln for ln in proc.stdout.splitlines() if ln.startswith("THREADS")][-1].split()
        assert line[2] == "0"
        counts[n] = int(line[1])
    # Without effect both runs would have the same threads; each worker adds at least one.
    assert counts[3] >= counts[1] + 2, counts


def test_cli_run_quick_produces_loadable_files(real_core, tmp_path):
    out = tmp_path / "run"
    proc = run_cli_subprocess("run", "quick", "--out", out, "--quiet", "--threads", "2", timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    res = hf.load_result(out)
    assert len(res.history) > 0 and res.stop_reason is not None
    assert (out / "checkpoint.h5").is_file() and (out / "fracture.pvd").is_file()
    # The first look the README promises: a fracture grows from the hole.
    assert len(res.events) >= 5 and res.history["n_broken"].iloc[-1] == len(res.events)
    assert res.history["area"].iloc[-1] > res.history["area"].iloc[0]
    # The breakdown (docs/MODEL.md §9a) is reported and kept in the saved summary.
    assert 0 < res.info["breakdown_time"] <= res.info["t"] and res.info["breakdown_pressure"] == 47e6
    assert f"breakdown at t = {res.info['breakdown_time']:g} s, 47 MPa" in proc.stdout
    assert "pumped" not in proc.stdout


def test_sigint_leaves_a_loadable_checkpoint(real_core, tmp_path):
    out = tmp_path / "run"
    # Dynamic loading: quasi-static, the quiet fragmented rock would race through fluid time and
    # pile up a snapshot every 0.05 s to write on the way out.
    proc = subprocess.Popen([sys.executable, "-m", "hydrofrac.cli", "run", "quick", "--out", str(out),
                             "--quiet", "--set", "t_end=1e6", "--set", "stop_at_breakthrough=false", "--set", "loading=\"dynamic\""],
                            env=cli_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            # As in a terminal: a suite started in the background inherits an
                            # ignored SIGINT, and Python then installs no KeyboardInterrupt.
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while not (out / "config.toml").is_file() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    time.sleep(1.5)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, (stdout, stderr)
    assert "Traceback" not in stderr and len(stderr.strip().splitlines()) == 1, stderr
    sim = hf.Simulation.restore(out / "checkpoint.h5")
    assert sim.step_count > 0
    assert len(hf.load_result(out).history) > 0
