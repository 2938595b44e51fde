"""What the command line and the API do with a user's files and mistakes: a bundled name is not
shadowed by a file, nothing written is taken for something else or overwritten without being
asked, and a bad value is refused with one line naming its field."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import hydrofrac as hf
from hydrofrac.cli import RUN_FILES, resolve_config
from hydrofrac.config import ConfigError

TINY = ("--set", "nx=6", "--set", "ny=6", "--quiet")


def _usage_error(cli, *args) -> str:
    code, out, err = cli(*args)
    assert code == 2, (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hydrofrac: error: "), err
    return lines[0]


def test_a_bundled_name_means_the_scenario_beside_a_file_of_that_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "quick").write_text("")  # e.g. left by `hydrofrac run quick > quick`
    (tmp_path / "fig7").mkdir()
    assert resolve_config("quick") == hf.scenario("quick")
    assert resolve_config("fig7") == hf.scenario("fig7")
    # the file, when the path says so: an empty TOML is every default, named after the file
    assert resolve_config("./quick") == hf.Config().replace(name="quick")


def test_a_bundled_sweep_or_its_scenario_is_not_shadowed_by_a_file_of_that_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fig6").mkdir()  # e.g. left by `hydrofrac sweep fig6 --out fig6`
    assert hf.sweep.load_sweep("fig6").name == "fig6"
    # a sweep file whose scenario is bundled, beside a folder of that scenario's name
    (tmp_path / "fig4-cal").mkdir()
    (tmp_path / "mine.toml").write_text('name = "mine"\nscenario = "fig4-cal"\nseeds = [1]\n'
                                        '[grid]\nnx = [6]\n')
    assert hf.sweep.load_sweep("mine.toml").scenario == "fig4-cal"
    # a bare name nothing bundled has is still found as a file
    (tmp_path / "other").write_text('name = "other"\nscenario = "fig4-cal"\nseeds = [1]\n[grid]\nnx = [6]\n')
    assert hf.sweep.load_sweep("other").name == "other"


def test_every_file_a_run_writes_marks_it_as_a_run_directory(real_core, cli, tmp_path):
    out = tmp_path / "r"
    assert cli("run", "quick", *TINY, "--set", "t_end=0.05", "--out", out)[0] == 0
    written = {p.name for p in out.iterdir()}
    assert {"histories.png", "fracture_map.png", "checkpoint.h5"} <= written
    assert written <= RUN_FILES, written - RUN_FILES
    # so a second run there is told about --resume, not that the directory is someone else's
    line = _usage_error(cli, "run", "quick", *TINY, "--out", out)
    assert "already holds a run" in line and f"--resume {out}" in line


def test_force_removes_the_previous_runs_checkpoint_so_resume_cannot_take_it(real_core, cli, tmp_path):
    out = tmp_path / "r"
    assert cli("run", "quick", *TINY, "--set", "t_end=0.05", "--out", out)[0] == 0
    assert (out / "checkpoint.h5").is_file()
    assert cli("run", "quick", *TINY, "--set", "t_end=0.01", "--set", "checkpoint_every=inf",
               "--out", out, "--force")[0] == 0
    assert not (out / "checkpoint.h5").exists()
    assert hf.load_result(out).history["t"].iloc[-1] == pytest.approx(0.01)
    assert "has no checkpoint.h5" in _usage_error(cli, "run", "--resume", out)


def test_a_run_never_overwrites_the_config_file_it_runs(real_core, cli, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    text = "# my notes\n" + hf.scenario("quick").replace(nx=6, ny=6, t_end=0.02).to_toml()
    (mine / "config.toml").write_text(text)
    for extra in ((), ("--force",)):
        line = _usage_error(cli, "run", mine / "config.toml", "--set", "nx=7", "--out", mine, *extra)
        assert line.startswith("hydrofrac: error: --out:") and "would overwrite" in line
    assert (mine / "config.toml").read_text() == text


def test_resume_refuses_another_directory_and_an_end_before_now(real_core, cli, tmp_path):
    out = tmp_path / "r"
    assert cli("run", "quick", *TINY, "--set", "t_end=0.05", "--out", out)[0] == 0
    before = (out / "history.csv").read_bytes()
    assert "--out and --force belong to a new run" in _usage_error(
        cli, "run", "--resume", out, "--out", tmp_path / "elsewhere")
    line = _usage_error(cli, "run", "--resume", out, "--set", "t_end=0.02")
    assert "t_end: 0.02 s is before the run's present time 0.05 s" in line
    assert (out / "history.csv").read_bytes() == before
    assert not (tmp_path / "elsewhere").exists()


def test_update_config_refuses_an_end_before_now(real_core):
    sim = hf.Simulation(hf.scenario("quick").replace(nx=6, ny=6, t_end=0.02))
    sim.run(snapshot_every=None, checkpoint_every=None)
    with pytest.raises(ConfigError, match=r"^t_end: 0.01 s is before"):
        sim.update_config(t_end=0.01)
    sim.update_config(t_end=0.03)  # later is fine
    assert sim.config.t_end == 0.03


def test_plot_of_a_damaged_history_names_the_file(real_core, cli, tmp_path):
    out = tmp_path / "r"
    assert cli("run", "quick", *TINY, "--set", "t_end=0.02", "--out", out)[0] == 0
    history = pd.read_csv(out / "history.csv")
    history.drop(columns=["area"]).to_csv(out / "history.csv", index=False)
    line = _usage_error(cli, "plot", out)
    assert "history.csv" in line and "area" in line


def test_api_mistakes_get_one_line_naming_the_field(real_core):
    quick = hf.scenario("quick")
    for name in ("", "a/b", "..", "x\\y"):
        with pytest.raises(ConfigError, match=r"^name: must be a non-empty file name"):
            quick.replace(name=name)
    with pytest.raises(TypeError, match=r"^cfg: expected a hydrofrac.Config, got str.*scenario\('quick'\)"):
        hf.Simulation("quick")
    # a loop over np.arange passes NumPy scalars: taken as the numbers they are
    cfg = quick.replace(nx=np.int64(6), cell=np.float64(3.5), leakoff=np.bool_(True))
    assert (cfg.nx, cfg.cell, cfg.leakoff) == (6, 3.5, True) and type(cfg.nx) is int
    with pytest.raises(ConfigError, match=r"^nx: "):
        quick.replace(nx=np.int64(1))
    with pytest.raises(ConfigError, match=r"^nX: unknown field \(did you mean 'nx'\?\)"):
        quick.replace(nX=6)
    with pytest.raises(ConfigError, match=r"^nx: must be >= 2, got 1 \(allowed"):
        hf.Config(nx=1)  # built directly: the same one line as replace()
    assert hf.Config(nx=np.int64(4)).nx == 4
    with pytest.raises(hf.sweep.SweepError, match=r"^workers: must be an integer >= 1"):
        hf.sweep("fig6", out="never-written", workers=-1)


def test_the_memory_check_names_the_leakoff_grid_when_it_is_what_does_not_fit(cli):
    # 1 mm over the 8 x 4.8 m domain: ~1.5e9 nodes, far beyond any machine's memory
    line = _usage_error(cli, "validate", "quick", "--set", "leakoff=true", "--set", "leakoff_spacing=1e-3")
    assert line.startswith("hydrofrac: error: leakoff_spacing:") and "larger leakoff_spacing" in line


def test_reproduce_only_with_no_row_runs_nothing_and_writes_nothing(cli, tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text("unchanged\n")
    line = _usage_error(cli, "reproduce", "--only", ",", "--doc", doc, "--out", tmp_path / "o")
    assert "--only: no row named" in line
    assert doc.read_text() == "unchanged\n" and not (tmp_path / "o").exists()


def test_a_sweep_writes_only_into_a_sweep_directory(cli, tmp_path):
    text = 'scenario = "quick"\nseeds = [1]\n[grid]\nnx = [6]\n'
    study = tmp_path / "study"
    study.mkdir()
    (study / "sweep.toml").write_text("# my notes\n" + text)
    line = _usage_error(cli, "sweep", study / "sweep.toml", "--out", study)
    assert line.startswith("hydrofrac: error: out:") and "would rewrite" in line
    assert (study / "sweep.toml").read_text() == "# my notes\n" + text
    run_dir = tmp_path / "a-run"
    run_dir.mkdir()
    (run_dir / "history.csv").write_text("t,p\n")
    (tmp_path / "s.toml").write_text(text)
    line = _usage_error(cli, "sweep", tmp_path / "s.toml", "--out", run_dir)
    assert "not a sweep directory (holds history.csv)" in line
    assert sorted(p.name for p in run_dir.iterdir()) == ["history.csv"]
    with pytest.raises(hf.sweep.SweepError, match=r"^out: .* not a sweep directory"):
        hf.sweep(tmp_path / "s.toml", out=run_dir)


def test_run_until_a_time_already_passed_is_refused(real_core):
    sim = hf.Simulation(hf.scenario("quick").replace(nx=6, ny=6, t_end=None))
    sim.run(until=0.02, snapshot_every=None, checkpoint_every=None)
    with pytest.raises(ConfigError, match=r"^until: -1 s is before the run's present time"):
        sim.run(until=-1)
    with pytest.raises(ConfigError, match=r"^until: 0.01 s is before"):
        sim.run(until=0.01)
    assert sim.run(until=0.03, snapshot_every=None, checkpoint_every=None).history["t"].iloc[-1] == pytest.approx(0.03)


def test_threads_the_system_refuses_give_one_line_not_a_panic(real_core, tmp_path):
    """3000 worker threads under a 3 GB address-space limit (their stacks alone need ~6 GB):
    the core's pool cannot start, and the user gets the field, not rayon's panic."""
    import resource
    import subprocess
    import sys

    from conftest import cli_env

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))

    env = {**cli_env(), "RUST_BACKTRACE": "1"}
    proc = subprocess.run([sys.executable, "-m", "hydrofrac.cli", "run", "quick", *TINY, "--set", "t_end=0.02",
                           "--out", str(tmp_path / "r"), "--threads", "3000"], env=env, preexec_fn=limit,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "panicked" not in proc.stderr and "Traceback" not in proc.stderr
    line, = proc.stderr.strip().splitlines()
    assert line.startswith("hydrofrac: error: threads: cannot start 3000 worker threads"), line
