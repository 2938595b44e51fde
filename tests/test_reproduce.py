"""``hydrofrac reproduce``: run directories, figures, the generated table and its markers."""
from __future__ import annotations

import re

import pytest

import hydrofrac as hf
from hydrofrac import reproduce as rp

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
HEAD = "# Results\n\nHand-written intro, kept.\r\nSecond line with trailing spaces   \n\n"
TAIL = "\n\n## Commands\n\nHand-written tail | with a pipe, kept.\n"
OLD_BLOCK = "\nold generated table that must go\n"


def table_rows(text: str) -> dict[str, list[str]]:
    """{row id: cells} of the generated table."""
    rows = {}
    for line in text.splitlines():
        m = re.match(r"^\| [^|]*\(`([\w-]+)`\) \|", line)
        if m:
            rows[m.group(1)] = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
    return rows


def assert_png(path):
    assert path.is_file(), path
    data = path.read_bytes()
    assert len(data) > 1000 and data.startswith(PNG_MAGIC), path


def test_cli_quick_subset_writes_runs_figures_and_keeps_the_rest_of_the_doc(real_core, cli, tmp_path):
    doc = tmp_path / "REPRODUCTION.md"
    doc.write_bytes((HEAD + rp.BEGIN + OLD_BLOCK + rp.END + TAIL).encode())
    out = tmp_path / "out"
    code, stdout, stderr = cli("reproduce", "--quick", "--only", "fig4,fig7", "--cells", "6",
                               "--t-end", "0.2", "--out", out, "--doc", doc)
    assert code == 0, stderr
    for name in ("fig4", "fig7"):
        assert (out / name / "history.csv").is_file() and (out / name / "config.toml").is_file()
        assert hf.load_result(out / name).config.nx == 6
        for figure in ("histories.png", "fracture_map.png"):
            assert_png(out / name / figure)
        assert f"] {name}: done" in stdout  # a progress line per scenario
    text = doc.read_bytes().decode()
    assert text.startswith(HEAD + rp.BEGIN) and text.endswith(rp.END + TAIL)
    assert "old generated table" not in text
    rows = table_rows(text)
    assert sorted(rows) == ["fig4", "fig7"]
    assert rows["fig7"][1] == "13 MPa after about 20 min"
    assert "47" in rows["fig4"][1]
    assert all(len(cells) == 6 for cells in rows.values())
    assert re.match(r"\d+\.\d MPa, within 5 % of it from t = [\d.]+ s; stopped at 0\.2 s", rows["fig7"][2]), rows["fig7"]


def test_a_rerun_reuses_finished_runs_resumes_an_interrupted_one_and_reruns_the_rest(
        real_core, cli, tmp_path, monkeypatch):
    import pandas as pd

    from hydrofrac import reproduce_reuse as reuse

    doc = tmp_path / "R.md"

    def reproduce(out, cells=6, **kw):
        lines = []
        rp.reproduce(out, quick=True, only=["fig7"], cells=cells, t_end=0.2, doc=doc,
                     log=lines.append, **kw)
        return lines, table_rows(doc.read_text())["fig7"]

    out = tmp_path / "out"
    lines, first = reproduce(out)
    assert not any("reusing" in line or "resuming" in line for line in lines)
    history = (out / "fig7" / "history.csv").read_bytes()
    lines, again = reproduce(out)
    assert sum("reusing the finished run" in line for line in lines) == 2  # fig7 and fig7-cal
    assert again == first and (out / "fig7" / "history.csv").read_bytes() == history
    assert "Of its 2 runs, 2 were reused finished and 0 resumed" in doc.read_text()

    # Stopped half way with a checkpoint (as Ctrl-C leaves it): resumed, ending as the whole run.
    cfg = rp.shrink(hf.scenario("fig7"), rp.scale_for(True, cells=6, t_end=0.2))
    part = tmp_path / "part" / "fig7"
    reuse.mark(part, reuse.build_fingerprint())
    sim = hf.Simulation(cfg)
    sim.run(until=0.1, out_dir=part)
    sim.checkpoint(part / "checkpoint.h5")
    lines, resumed = reproduce(part.parent)
    assert any("fig7: resuming at t = 0.1 s" in line for line in lines), lines
    assert resumed == first
    whole, cont = hf.load_result(out / "fig7"), hf.load_result(part)
    pd.testing.assert_frame_equal(cont.history, whole.history)
    pd.testing.assert_frame_equal(cont.events, whole.events)

    # Another build, another config (5x5), a damaged directory, --fresh: each runs again.
    monkeypatch.setattr(rp, "build_fingerprint", lambda: "another build")
    lines, _ = reproduce(out)
    assert not any("reusing" in line for line in lines)
    monkeypatch.undo()
    lines, _ = reproduce(out, cells=5)
    assert not any("reusing" in line for line in lines) and hf.load_result(out / "fig7").config.nx == 5
    (out / "fig7" / "config.toml").write_text("not [[ toml")
    lines, _ = reproduce(out, cells=5)
    assert any(" fig7-cal: reusing" in line for line in lines)
    assert not any(" fig7: reusing" in line for line in lines)
    assert hf.load_result(out / "fig7").config.nx == 5
    code, stdout, stderr = cli("reproduce", "--quick", "--only", "fig7", "--cells", "5", "--t-end",
                               "0.2", "--out", out, "--doc", doc, "--fresh")
    assert code == 0, stderr
    assert "fig7: done" in stdout and "reusing" not in stdout


def test_a_summary_that_does_not_match_its_files_is_not_a_finished_run(real_core, tmp_path):
    """A run killed outright leaves the files of its own start beside whatever summary was
    there (a Ctrl-C while the last records are written, too): only a summary whose counts match
    the history, events and snapshots marks a finished run."""
    import json

    from hydrofrac import reproduce_reuse as reuse

    cfg = rp.shrink(hf.scenario("fig7"), rp.scale_for(True, cells=6, t_end=0.2))
    run, build = tmp_path / "fig7", reuse.build_fingerprint()
    reuse.mark(run, build)
    hf.Simulation(cfg).run(out_dir=run)
    assert reuse.previous_run(run, cfg, build)[0] is reuse.Previous.FINISHED
    assert reuse.previous_run(run, cfg, "another build")[0] is reuse.Previous.NONE
    finished = json.loads((run / "summary.json").read_text())
    # A new run of the same config starts (removing the summary) and is killed half way.
    hf.Simulation(cfg).run(until=0.1, out_dir=run)
    assert reuse.previous_run(run, cfg, build)[0] is reuse.Previous.NONE  # its summary: no stop rule
    (run / "summary.json").write_text(json.dumps(finished))  # the old run's summary, stale
    assert reuse.previous_run(run, cfg, build)[0] is reuse.Previous.NONE
    # The run loop removes a summary when a run starts.
    sim = hf.Simulation(cfg)
    sim.run(until=0.0, out_dir=tmp_path / "empty")
    (tmp_path / "empty" / "summary.json").write_text(json.dumps(finished))
    sim.run(until=0.05, out_dir=tmp_path / "empty")
    assert json.loads((tmp_path / "empty" / "summary.json").read_text())["t"] < finished["t"]


def fracturing(name: str):
    """A loader: 'fig4' made to fracture (low thresholds, 12x12), 'fig7' misconfigured,
    every '-cal' scenario missing."""
    if name.endswith("-cal"):
        return None
    if name == "fig7":
        raise hf.ConfigError("threshold_tensile: must be > 0 (test)", "threshold_tensile")
    return hf.scenario(name).replace(nx=12, ny=12, threshold_tensile=1.5e-3,
                                     threshold_shear=1.5e-3, threshold_angle=1.5e-3, t_end=0.05)


def test_fractured_rows_missing_and_failed_scenarios(real_core, tmp_path):
    lines = []
    report = rp.reproduce(tmp_path / "out", quick=True, only=["fig5", "fig6", "fig7"], cells=8,
                          doc=tmp_path / "R.md", loader=fracturing, log=lines.append)
    rows = table_rows((tmp_path / "R.md").read_text())
    assert sorted(rows) == ["fig5", "fig6", "fig7"]
    faithful = rows["fig5"][2]
    d = float(re.search(r"d = ([\d.]+)", faithful).group(1))
    assert 1.0 <= d <= 2.0 and "r² = " in faithful
    assert rows["fig5"][3] == "not bundled (fig4-cal)"
    assert rows["fig6"][3] == "not bundled (fig4-cal)"
    assert re.search(r"N = 6: [\d.]+ ± [\d.]+ \(2 runs\)", rows["fig6"][2]), rows["fig6"][2]
    assert_png(tmp_path / "out" / "fig6" / "dimension_vs_size.png")
    assert rows["fig7"][2].startswith("failed: fig7: threshold_tensile")
    assert report.failed == ["fig7"] and report.doc == tmp_path / "R.md"
    assert any("fig7: failed" in line for line in lines)


def test_doc_without_markers_gets_the_block_appended(tmp_path):
    doc = tmp_path / "R.md"
    doc.write_text("hand-written only\n")
    rows = rp.load_rows()
    cells = {"fig9": ("a | b", "c")}
    rp.update_doc(doc, lambda old: rp.render_table(rows, cells, "header", old))
    text = doc.read_text()
    assert text.startswith("hand-written only\n\n" + rp.BEGIN + "\nheader\n")
    assert text.endswith(rp.END + "\n")
    assert table_rows(text)["fig9"][2] == "a \\| b"
    # a later partial run keeps the rows it did not regenerate
    rp.update_doc(doc, lambda old: rp.render_table(rows, {"fig4": ("x", "y")}, "again", old))
    assert sorted(table_rows(doc.read_text())) == ["fig4", "fig9"]


def test_every_notes_row_names_a_known_metric_and_the_paper_value():
    rows = {r.id: r for r in rp.load_rows()}
    assert [r.split("-")[0] for r in rows] == ["fig4", "fig5", "fig6", "fig7", "fig8", "fig9",
                                               "fig10", "fig11", "fig12", "fig12"]
    assert "1.223(40)" in rows["fig5"].paper and "1.052" in rows["fig6"].paper
    assert "44.5 MPa" in rows["fig9"].paper and "0.587(6)" in rows["fig12-n"].paper
    assert rows["fig8"].calibrated == ("fig8a-cal", "fig8b-cal", "fig8c-cal")
    assert [r.id for r in rp.select_rows(list(rows.values()), ["fig12"])] == ["fig12-n", "fig12-eta"]


@pytest.mark.parametrize("args, needle", [(["--only", "fig99"], "--only: unknown row fig99"),
                                          (["--cells", "2"], "--cells"),
                                          (["--t-end", "-1"], "--t-end")])
def test_bad_options_are_one_line_usage_errors(cli, tmp_path, args, needle):
    code, _, stderr = cli("reproduce", "--quick", "--out", tmp_path / "o", "--doc", tmp_path / "R.md", *args)
    assert code == 2
    assert needle in stderr and len(stderr.strip().splitlines()) == 1
    assert not (tmp_path / "R.md").exists() and not (tmp_path / "o").exists()


def test_quick_scale_lands_the_clock_on_its_shrunk_records():
    """``--quick`` spreads the records over the short run; the quasi-static clock must land on
    them as it lands on the full run's (docs/MODEL.md §11), not on the full run's 5 s."""
    cfg = hf.scenario("fig11-cal")
    quick = rp.shrink(cfg, rp.Scale("quick", 10, 2.0, (8,), (1,)))
    assert quick.t_end == 2.0 and quick.record_every == pytest.approx(0.02)
    assert quick.quasi_static_sync_every == quick.record_every
    assert cfg.quasi_static_sync_every == cfg.record_every == 5.0


def test_quick_scale_runs_the_quasi_static_scenarios_to_their_bundled_end():
    """The quasi-static clock crosses the injection's 2600 s in seconds, so ``--quick`` keeps
    that end (and the records) for the quasi-static scenarios and caps only the dynamic ones;
    an explicit ``--t-end`` caps every run."""
    quick = rp.scale_for(True)
    cal, dynamic = hf.scenario("fig11-cal"), hf.scenario("fig7")
    assert cal.loading == "quasi_static" and dynamic.loading == "dynamic"
    shrunk = rp.shrink(cal, quick)
    assert (shrunk.nx, shrunk.ny, shrunk.t_end) == (10, 10, cal.t_end)
    assert shrunk.record_every == cal.record_every and shrunk.quasi_static_sync_every == cal.quasi_static_sync_every
    assert rp.shrink(dynamic, quick).t_end == 2.0
    assert rp.shrink(cal, rp.scale_for(True, cells=6)).t_end == cal.t_end
    assert rp.shrink(cal, rp.scale_for(True, t_end=0.2)).t_end == 0.2
    assert rp.shrink(cal, rp.scale_for(False)) == cal


def _injection_result(volume):
    """A synthetic injection run: a ramp to the break at 20 s, then p = 15 MPa from 21 s, and
    V(t) from ``volume``; 80 % of the injection lost, the lost rate 0.9 q at the end."""
    import numpy as np
    import pandas as pd
    from types import SimpleNamespace

    t = np.arange(0.0, 101.0)
    p = np.where(t <= 20, t * 1e6, 15e6)
    q = 0.01
    history = pd.DataFrame(dict(t=t, step=np.arange(t.size) * 10, p=p, V=volume(t),
                                V_injected=q * t, V_lost=0.8 * q * t, q_lost=np.full(t.size, 0.9 * q)))
    events = pd.DataFrame(dict(time=[20.0], step=[200]))
    return SimpleNamespace(history=history, events=events, info={"n_broken": 1}, snapshots=[],
                           config=SimpleNamespace(fluid_model="injection", injection_rate=q))


def test_injection_metrics_read_stage_three_growth_its_absence_and_the_lost_rate():
    import numpy as np

    from hydrofrac.reproduce_metrics import METRICS

    growing = _injection_result(lambda t: 1.0 + 0.1 * np.clip(t - 21.0, 0.0, None) ** 0.6)
    text = METRICS["volume_power_law"]([growing])
    n = float(re.match(r"n = ([\d.]+) ± ", text).group(1))
    assert abs(n - 0.6) < 0.005 and "t0 = 21 s" in text, text
    falling = _injection_result(lambda t: 2.0 - 0.01 * t)
    text = METRICS["volume_power_law"]([falling])
    assert text.startswith("no growth to fit: V falls in stage 3, 1.79 m³ at t0 = 21 s -> 1 m³ at 100 s"), text
    assert METRICS["efficiency"]([growing]) == "20.0 % at t = 100 s (lost rate 0.90 q)"
    assert "breakdown 20 s (peak 20.0 MPa at 20 s), pressure stable from 21 s" in METRICS["stages"]([growing])


def test_fig6_common_box_sizes_lower_d_of_curves_whose_sides_are_long():
    """The Fig. 6 cell's second series. One curve (a Koch curve of 64 segments, as a closed
    out-and-back walk) scaled so that its segment is the polygon side of an N x N array of a
    96 m rock: each array's own window scales with the segment, so d is the same at every N;
    the finest array's box sizes, used for every N, reach below the coarse arrays' segments,
    where a curve is a line, so their d comes out lower."""
    import numpy as np
    from types import SimpleNamespace

    from hydrofrac.reproduce_metrics import METRICS, common_box_sizes
    from test_analysis import koch_curve

    def run(n: int):
        curve = 27 * 0.55 * (96.0 / n) * koch_curve(3)  # segment 0.55 x the cell
        loop = np.vstack([curve, curve[-2:0:-1] + [0.0, -1e-3]])  # out and back, 1 mm apart
        return SimpleNamespace(history=None, info={"n_broken": 10}, events=[],
                               config=SimpleNamespace(nx=n, cell=96.0 / n),
                               snapshots=[SimpleNamespace(boundary=loop)])

    runs = {(n, 1): run(n) for n in (10, 20, 30)}
    text = METRICS["fractal_ensemble"](runs)
    own_text, common_text = text.split("over the finest array's box sizes")
    own = [float(x) for x in re.findall(r"N = \d+: ([\d.]+)", own_text)]
    common = [float(x) for x in re.findall(r"N = \d+: ([\d.]+)", common_text)]
    sizes = common_box_sizes(runs)
    assert f"s = {sizes[0]:.3g}-{sizes[-1]:.3g} m" in common_text
    assert sizes[0] < 0.55 * 96 / 10, sizes  # below the coarsest segment
    assert len(own) == len(common) == 3 and max(own) - min(own) < 0.01, own
    assert "no clear trend" in own_text
    assert common[2] == own[2] and common[0] < common[2] - 0.02, (own, common)


def test_an_interrupted_reproduce_says_that_the_same_command_continues_it(cli, monkeypatch, tmp_path):
    from hydrofrac.cli import EXIT_INTERRUPTED

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(rp, "reproduce", interrupted)
    code, _, stderr = cli("reproduce", "--out", tmp_path / "out", "--doc", tmp_path / "R.md")
    assert code == EXIT_INTERRUPTED
    assert stderr.strip().count("\n") == 0 and "the same command continues it" in stderr


def test_sigterm_during_a_reproduce_leaves_a_checkpoint_that_the_rerun_resumes(real_core, tmp_path):
    import signal
    import subprocess
    import sys
    import time

    import pandas as pd
    from conftest import cli_env

    out = tmp_path / "out"
    # Full scale capped to 6x6 and 1000 s: the faithful fig7 runs to its 60 s equilibrium window.
    args = [sys.executable, "-m", "hydrofrac.cli", "reproduce", "--only", "fig7", "--cells", "6",
            "--t-end", "1000", "--out", str(out), "--doc", str(tmp_path / "R.md")]
    proc = subprocess.Popen(args, env=cli_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    history = out / "fig7" / "history.csv"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and (
            not history.is_file() or len(history.read_text().splitlines()) < 4):
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 143, (stdout, stderr)
    assert "Traceback" not in stderr and "terminated (SIGTERM)" in stderr, stderr
    assert len(stderr.strip().splitlines()) == 1, stderr

    again = subprocess.run(args, env=cli_env(), capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert "fig7: resuming at t = " in again.stdout, again.stdout
    cfg = rp.shrink(hf.scenario("fig7"), rp.scale_for(False, cells=6, t_end=1000.0))
    hf.Simulation(cfg).run(out_dir=tmp_path / "whole")
    whole, resumed = hf.load_result(tmp_path / "whole"), hf.load_result(out / "fig7")
    assert resumed.stop_reason == whole.stop_reason == "equilibrium"
    pd.testing.assert_frame_equal(resumed.history, whole.history)
