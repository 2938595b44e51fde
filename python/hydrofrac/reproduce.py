"""``hydrofrac reproduce``: run the paper's figure scenarios and regenerate the results table.

Every row of ``reproduction_notes.toml`` (shipped with the package) names a paper figure, the
paper's value, the faithful scenarios it is measured on (Table I; the calibrated column uses
the same names with ``-cal``), the metric that turns the runs into a cell, and a hand-written
reason. :func:`reproduce` runs each needed scenario once, writes its run directory and figures
under ``out_dir/<scenario>/``, and writes the table between the markers
``<!-- reproduce:begin -->`` / ``<!-- reproduce:end -->`` of ``docs/REPRODUCTION.md`` (the rest
of the file is kept byte for byte). A scenario that is not bundled or that fails fills its cells
with "not bundled" / "failed: ..." and the others go on.

The full scale takes hours, so a rerun into the same ``out_dir`` continues instead of starting
over: a run directory that holds a finished run of the very config it would run is reused, one
interrupted (Ctrl-C, SIGTERM, a periodic checkpoint of a killed run) resumes from its checkpoint,
and anything else (another config, a damaged directory) is run again (``fresh`` runs all again).
"""
from __future__ import annotations

import datetime as _dt
import math
import re
import time as _wall
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, Union

from .config import Config, ConfigError, tomllib
from .reproduce_metrics import METRICS, _one_line, ensemble_dimensions
from .reproduce_reuse import Previous, build_fingerprint, mark, previous_run

__all__ = ["Row", "Scale", "Report", "load_rows", "select_rows", "scale_for", "reproduce",
           "render_table", "update_doc", "METRICS", "BEGIN", "END"]

BEGIN, END = "<!-- reproduce:begin -->", "<!-- reproduce:end -->"
CALIBRATED_SUFFIX = "-cal"
NOTES_FILE = "reproduction_notes.toml"
DEFAULT_OUT = Path("runs") / "reproduce"


# ------------------------------------------------------------------ rows and scale
@dataclass(frozen=True)
class Row:
    """One row of the table (see ``reproduction_notes.toml`` for the fields)."""

    id: str
    figure: str
    quantity: str
    paper: str
    scenarios: tuple[str, ...]
    metric: str
    reason: str
    ensemble: bool = False

    @property
    def calibrated(self) -> tuple[str, ...]:
        return tuple(name + CALIBRATED_SUFFIX for name in self.scenarios)


def load_rows(text: Optional[str] = None) -> list[Row]:
    """The rows of the bundled notes file (or of ``text``), validated."""
    if text is None:
        text = resources.files("hydrofrac").joinpath(NOTES_FILE).read_text(encoding="utf-8")
    rows = []
    for k, item in enumerate(tomllib.loads(text).get("row", [])):
        try:
            row = Row(id=item["id"], figure=item["figure"], quantity=item["quantity"],
                      paper=item["paper"], scenarios=tuple(item["scenarios"]),
                      metric=item["metric"], reason=item["reason"],
                      ensemble=bool(item.get("ensemble", False)))
        except KeyError as err:
            raise ConfigError(f"{NOTES_FILE}: row {k + 1} has no {err.args[0]!r}", "row") from None
        if row.metric not in METRICS:
            raise ConfigError(f"{NOTES_FILE}: row {row.id}: unknown metric {row.metric!r} "
                              f"(allowed: {', '.join(sorted(METRICS))})", "metric")
        rows.append(row)
    return rows


def select_rows(rows: Sequence[Row], only: Optional[Sequence[str]]) -> list[Row]:
    """The rows named in ``only`` by id or by figure group ("fig12" = fig12-n, fig12-eta)."""
    if not only:
        return list(rows)
    wanted = {name.strip() for name in only if name.strip()}
    if not wanted:  # "--only ," would rewrite the header over the old rows and run nothing
        raise ConfigError(f"--only: no row named in {','.join(only)!r} (allowed: "
                          f"{', '.join(r.id for r in rows)})", "only")
    known = {r.id for r in rows} | {r.id.split("-")[0] for r in rows}
    unknown = sorted(wanted - known)
    if unknown:
        raise ConfigError(f"--only: unknown row {', '.join(unknown)} (allowed: "
                          f"{', '.join(r.id for r in rows)})", "only")
    return [r for r in rows if r.id in wanted or r.id.split("-")[0] in wanted]


@dataclass(frozen=True)
class Scale:
    """How big the runs are: ``cells`` caps nx and ny, ``t_end`` caps the end time (None =
    as bundled); the Fig. 6 ensemble runs ``ensemble_sizes`` x ``ensemble_seeds``. With
    ``quasi_static_to_end`` the quasi-static scenarios keep their bundled end time: their clock
    crosses a slow injection's minutes in seconds of wall time (docs/MODEL.md §11), so the quick
    scale can show the calibrated injection's stages, which a 2 s cap cuts off before the
    breakdown."""

    label: str
    cells: Optional[int]
    t_end: Optional[float]
    ensemble_sizes: tuple[int, ...]
    ensemble_seeds: tuple[int, ...]
    quasi_static_to_end: bool = False


def scale_for(quick: bool, cells: Optional[int] = None, t_end: Optional[float] = None) -> Scale:
    """Full (paper sizes and end times, hours) or quick (at most 10x10, and 2 s for the dynamic
    scenarios; minutes); ``cells``/``t_end`` shrink further (tests; ``t_end`` caps every run)."""
    if cells is not None and (not isinstance(cells, int) or cells < 3):
        raise ConfigError(f"--cells: must be an integer >= 3, got {cells!r}", "cells")
    if t_end is not None and not (t_end > 0 and math.isfinite(t_end)):
        raise ConfigError(f"--t-end: must be a positive number of seconds, got {t_end!r}", "t_end")
    if quick:
        base = Scale("quick", 10, 2.0, (8, 10, 12), (1, 2, 3), quasi_static_to_end=True)
    else:
        base = Scale("full", None, None, (10, 15, 20, 25), (1, 2, 3))
    if cells is not None:
        base = replace(base, cells=cells, ensemble_sizes=(max(3, cells - 2), cells), ensemble_seeds=(1, 2))
    if t_end is not None:
        base = replace(base, t_end=t_end, quasi_static_to_end=False)
    return base


def shrink(cfg: Config, scale: Scale) -> Config:
    """``cfg`` capped to the scale: fewer cells, an earlier end, records and snapshots spread
    over the shorter run, no periodic checkpoints."""
    if scale.cells is None and scale.t_end is None:
        return cfg
    changes: dict[str, Any] = {"checkpoint_every": None}
    if scale.cells is not None:
        changes.update(nx=min(cfg.nx, scale.cells), ny=min(cfg.ny, scale.cells))
    keeps_end = scale.quasi_static_to_end and cfg.loading == "quasi_static"
    if scale.t_end is not None and not keeps_end:
        t_end = scale.t_end if cfg.t_end is None else min(cfg.t_end, scale.t_end)
        # The quasi-static clock lands on the shrunk records, as it lands on the full run's.
        changes.update(t_end=t_end, record_every=min(cfg.record_every, t_end / 100),
                       quasi_static_sync_every=min(cfg.quasi_static_sync_every, t_end / 100),
                       snapshot_every=t_end / 4, settle_max_time=min(cfg.settle_max_time, t_end))
    return cfg.replace(**changes)


# ------------------------------------------------------------------ running
@dataclass(frozen=True)
class NotBundled:
    name: str


@dataclass(frozen=True)
class RunFailed:
    name: str
    message: str


Outcome = Any  # a hydrofrac Result, NotBundled or RunFailed


def bundled_scenario(name: str) -> Optional[Config]:
    """The bundled scenario ``name``, or None when there is none of that name."""
    from .scenarios import scenario, scenario_names

    return scenario(name) if name in scenario_names() else None


class Runner:
    """Runs each scenario once (cached), writing ``out_dir/<name>/`` with its figures;
    ``previous`` counts the runs by what their directory held (reused, resumed, run anew)."""

    def __init__(self, out_dir: Path, scale: Scale, loader: Callable[[str], Optional[Config]],
                 log: Callable[[str], None], fresh: bool = False):
        self.out_dir, self.scale, self.loader, self.log = out_dir, scale, loader, log
        self.fresh = fresh
        self.previous = {kind: 0 for kind in Previous}
        self.outcomes: dict[str, Outcome] = {}
        self.ensembles: dict[str, Union[NotBundled, RunFailed, dict]] = {}
        self.count = 0

    def run_config(self, label: str, cfg: Config, run_dir: Path, plots: bool = True) -> Outcome:
        """One run of ``cfg`` into ``run_dir`` (reused when the directory holds that run
        finished, resumed when it holds it interrupted, unless ``fresh``); any error becomes a
        RunFailed."""
        from .simulation import Simulation

        self.count += 1
        t_end = "none" if cfg.t_end is None else f"{cfg.t_end:g} s"
        self.log(f"reproduce: [{self.count}] {label}: {cfg.nx}x{cfg.ny}, t_end {t_end} -> {run_dir}")
        start = _wall.perf_counter()
        build = build_fingerprint()
        try:
            kind, previous = (Previous.NONE, None) if self.fresh else previous_run(run_dir, cfg, build)
            self.previous[kind] += 1
            if kind is Previous.FINISHED:
                self.log(f"reproduce: [{self.count}] {label}: reusing the finished run in {run_dir} "
                         "(--fresh runs it again)")
                result = previous
            elif kind is Previous.INTERRUPTED:
                self.log(f"reproduce: [{self.count}] {label}: resuming at t = {previous.time:g} s "
                         "from its checkpoint")
                mark(run_dir, build)
                result = previous.run(out_dir=run_dir)
            else:
                mark(run_dir, build)
                result = Simulation(cfg).run(out_dir=run_dir)
        except KeyboardInterrupt:
            raise
        except Exception as err:  # a diverging or misconfigured run must not stop the others
            message = _one_line(f"{type(err).__name__}: {err}")
            self.log(f"reproduce: [{self.count}] {label}: failed: {message}")
            return RunFailed(label, message)
        n_figures = len(_plot(result, run_dir, self.log)) if plots else 0
        t = float(result.history["t"].iloc[-1]) if len(result.history) else 0.0
        self.log(f"reproduce: [{self.count}] {label}: done in {_wall.perf_counter() - start:.1f} s "
                 f"(stopped at t = {t:.4g} s: {result.stop_reason or 'end of run'}; "
                 f"{result.info.get('n_broken', 0)} broken beams; {n_figures} figures)")
        return result

    def _config(self, name: str, shrunk: bool = True) -> Union[Config, NotBundled, RunFailed]:
        try:
            cfg = self.loader(name)
            if cfg is None:
                return NotBundled(name)
            return shrink(cfg, self.scale) if shrunk else cfg
        except (ConfigError, ValueError) as err:
            self.log(f"reproduce: {name}: failed: {_one_line(err)}")
            return RunFailed(name, _one_line(err))

    def get(self, name: str) -> Outcome:
        if name not in self.outcomes:
            cfg = self._config(name)
            if isinstance(cfg, Config):
                cfg = self.run_config(name, cfg, self.out_dir / name)
            elif isinstance(cfg, NotBundled):
                self.log(f"reproduce: {name}: not bundled, skipped")
            self.outcomes[name] = cfg
        return self.outcomes[name]

    def ensemble(self, base: str) -> Union[NotBundled, RunFailed, dict]:
        """{(N, seed): Outcome} of ``base`` on N x N arrays (Fig. 6), under out_dir/fig6/.

        Every array models the same rock as ``base`` (nx * cell wide, as the bundled sweep
        ``sweeps/fig6.toml``): the cell is side / N and dt shrinks with it below the base
        cell (the critical step scales with the cell). A member stops once its fracture is
        final (pressure and breaks steady), not at the scenario's t_end.
        """
        if base not in self.ensembles:
            raw = self._config(base, shrunk=False)
            if isinstance(raw, Config):
                side, cfg = raw.nx * raw.cell, shrink(raw, self.scale)
                runs: dict = {}
                for n in self.scale.ensemble_sizes:
                    for seed in self.scale.ensemble_seeds:
                        label = f"{cfg.name}-n{n}-s{seed}"
                        try:
                            member = cfg.replace(nx=n, ny=n, cell=side / n, seed=seed, vtk=False,
                                                 dt=raw.dt * min(1.0, side / n / raw.cell),
                                                 name=label, stop_at_equilibrium=True)
                        except ConfigError as err:
                            runs[(n, seed)] = RunFailed(label, _one_line(err))
                            continue
                        runs[(n, seed)] = self.run_config(label, member, self.out_dir / "fig6" / label,
                                                          plots=False)
                raw = runs
            self.ensembles[base] = raw
        return self.ensembles[base]


def _plot(result: Any, run_dir: Path, log: Callable[[str], None]) -> list[Path]:
    """The run's figures via plotting.plot_run; a plotting error only warns."""
    try:
        from .plotting import plot_run

        return list(plot_run(result, run_dir))
    except Exception as err:  # never lose a run (or the table) to a figure
        log(f"reproduce: warning: figures of {run_dir} failed ({type(err).__name__}: {_one_line(err)})")
        return []


def measure(row: Row, runner: Runner, names: tuple[str, ...]) -> tuple[str, bool]:
    """The cell of ``row`` for the scenarios ``names`` and whether it counts as failed."""
    if row.ensemble:
        runs = runner.ensemble(names[0])
        outcomes = [runs] if isinstance(runs, (NotBundled, RunFailed)) else []
    else:
        runs = [runner.get(name) for name in names]
        outcomes = runs
    missing = [o.name for o in outcomes if isinstance(o, NotBundled)]
    if missing:
        return f"not bundled ({', '.join(missing)})", False
    failed = [o for o in outcomes if isinstance(o, RunFailed)]
    if failed:
        return "failed: " + "; ".join(f"{o.name}: {o.message}" for o in failed), True
    try:
        return METRICS[row.metric](runs), False
    except Exception as err:  # a metric bug must not lose the other rows
        return f"failed: metric {row.metric}: {_one_line(f'{type(err).__name__}: {err}')}", True


# ------------------------------------------------------------------ table and document
def _cell(text: str) -> str:
    return _one_line(text).replace("|", "\\|")


_ROW_ID = re.compile(r"^\|[^|]*\(`([\w.-]+)`\)")


def render_table(rows: Sequence[Row], cells: dict[str, tuple[str, str]], header: str,
                 previous: str = "") -> str:
    """The Markdown block: ``header``, then one line per row; a row not in ``cells`` keeps its
    line from ``previous`` (the old block), if it had one."""
    old = {m.group(1): line for line in previous.splitlines() if (m := _ROW_ID.match(line))}
    lines = [header, "",
             "| Paper figure | Paper | Faithful (Table I scenario) | Calibrated (`-cal` scenario) "
             "| Command | Reason |",
             "|---|---|---|---|---|---|"]
    for row in rows:
        if row.id in cells:
            faithful, calibrated = cells[row.id]
            command = (f"`hydrofrac reproduce --only {row.id}` "
                       f"({', '.join(row.scenarios + row.calibrated)})")
            lines.append("| " + " | ".join(_cell(c) for c in (
                f"{row.figure}: {row.quantity} (`{row.id}`)", row.paper, faithful, calibrated,
                command, row.reason)) + " |")
        elif row.id in old:
            lines.append(old[row.id])
    return "\n".join(lines)


def _split(text: str) -> Optional[tuple[str, str, str]]:
    """(before BEGIN incl., old block, END and after) or None when the markers are absent."""
    i = text.find(BEGIN)
    j = text.find(END, i + len(BEGIN)) if i >= 0 else -1
    if i < 0 or j < 0:
        return None
    return text[:i + len(BEGIN)], text[i + len(BEGIN):j], text[j:]


def update_doc(path: Path, make_block: Callable[[str], str]) -> Path:
    """Replace the marker-delimited block of ``path`` by ``make_block(old_block)`` atomically;
    without markers the block is appended; a missing file is created."""
    from .io import atomic_path

    text = path.read_bytes().decode("utf-8") if path.is_file() else ""
    parts = _split(text)
    if parts is None:
        start = text.rstrip("\n") + "\n\n" if text else "# The paper's results next to ours\n\n"
        new = f"{start}{BEGIN}\n{make_block('')}\n{END}\n"
    else:
        head, old, tail = parts
        new = f"{head}\n{make_block(old)}\n{tail}"
    mode = path.stat().st_mode & 0o777 if path.is_file() else 0o644
    with atomic_path(path) as tmp:
        tmp.write_bytes(new.encode("utf-8"))
        tmp.chmod(mode)  # keep the document's permissions (the temporary file is 0600)
    return path


def source_doc() -> Optional[Path]:
    """docs/REPRODUCTION.md of the source tree this package runs from, if there is one."""
    path = Path(__file__).resolve().parents[2] / "docs" / "REPRODUCTION.md"
    return path if path.is_file() else None


# ------------------------------------------------------------------ entry point
@dataclass
class Report:
    """What :func:`reproduce` did: the cells, the failed rows and the document written."""

    cells: dict[str, tuple[str, str]] = field(default_factory=dict)
    failed: list[str] = field(default_factory=list)
    doc: Optional[Path] = None


def reproduce(out_dir: Union[str, Path] = DEFAULT_OUT, quick: bool = False,
              only: Optional[Sequence[str]] = None, cells: Optional[int] = None,
              t_end: Optional[float] = None, doc: Optional[Union[str, Path]] = None,
              loader: Callable[[str], Optional[Config]] = bundled_scenario,
              log: Callable[[str], None] = print, fresh: bool = False) -> Report:
    """Run the rows' scenarios (faithful and calibrated) into ``out_dir`` and write the table.

    ``doc`` is the Markdown file to update (default: the source tree's docs/REPRODUCTION.md,
    else ``out_dir/REPRODUCTION.md``); ``loader`` maps a scenario name to a Config or None
    (not bundled). Finished runs already in ``out_dir`` are reused and interrupted ones
    resumed (:mod:`hydrofrac.reproduce_reuse`), unless ``fresh``. Bad options raise ConfigError before
    anything runs.
    """
    rows_all = load_rows()
    rows = select_rows(rows_all, only)
    scale = scale_for(quick, cells, t_end)
    out = Path(out_dir)
    runner = Runner(out, scale, loader, log, fresh)
    report = Report()
    for row in rows:
        faithful, bad_f = measure(row, runner, row.scenarios)
        calibrated, bad_c = measure(row, runner, row.calibrated)
        report.cells[row.id] = (faithful, calibrated)
        if bad_f or bad_c:
            report.failed.append(row.id)
    if any(row.ensemble for row in rows):
        _plot_ensembles(runner, out / "fig6", log)
    target = Path(doc) if doc is not None else (source_doc() or out / "REPRODUCTION.md")
    header = _header(scale, rows, rows_all, quick, only, cells, t_end, runner.previous)
    report.doc = update_doc(target, lambda old: render_table(rows_all, report.cells, header, old))
    log(f"reproduce: table written to {report.doc}"
        + (f"; failed rows: {', '.join(report.failed)}" if report.failed else ""))
    return report


def _header(scale: Scale, rows: list[Row], rows_all: list[Row], quick: bool,
            only: Optional[Sequence[str]], cells: Optional[int], t_end: Optional[float],
            previous: Optional[dict] = None) -> str:
    command = "hydrofrac reproduce" + (" --quick" if quick else "")
    command += f" --only {','.join(only)}" if only else ""
    command += f" --cells {cells}" if cells is not None else ""
    command += f" --t-end {t_end:g}" if t_end is not None else ""
    date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d")
    text = f"Generated by `{command}` on {date}"
    if scale.cells is not None or scale.t_end is not None:
        end_cap = f"t_end at most {scale.t_end:g} s" if scale.t_end else ""
        if end_cap and scale.quasi_static_to_end:
            end_cap += " for the dynamic scenarios, the quasi-static ones to their bundled end"
        caps = [f"at most {scale.cells}x{scale.cells} polygons" if scale.cells else "", end_cap]
        text += (f" ({scale.label} scale: {', '.join(c for c in caps if c)}; these numbers only "
                 "show that every step runs, they are not comparable with the paper's)")
    text += ". Ensemble (Fig. 6): N = " + ", ".join(map(str, scale.ensemble_sizes))
    text += f" x seeds {', '.join(map(str, scale.ensemble_seeds))}."
    if len(rows) < len(rows_all):
        text += (f" Only rows {', '.join(r.id for r in rows)} were regenerated; other rows, "
                 "if any, are from an earlier run.")
    counts = previous or {}
    reused, resumed = counts.get(Previous.FINISHED, 0), counts.get(Previous.INTERRUPTED, 0)
    if reused or resumed:
        total = sum(counts.values())
        text += (f" Of its {total} runs, {reused} were reused finished and {resumed} resumed from "
                 "an earlier `hydrofrac reproduce` by the same build.")
    return text + " Edit the Paper and Reason columns in `python/hydrofrac/reproduction_notes.toml`."


def _plot_ensembles(runner: Runner, out: Path, log: Callable[[str], None]) -> None:
    """d against N for the faithful and calibrated ensembles (``fig6/dimension_vs_size.png``)."""
    try:
        from matplotlib.figure import Figure

        from .io import atomic_path

        fig = Figure(figsize=(5.6, 4.4), layout="constrained")
        ax = fig.add_subplot()
        for (base, runs), marker in zip(runner.ensembles.items(), "os"):
            if not isinstance(runs, dict):
                continue
            own, common, _sizes, _failed = ensemble_dimensions(runs)
            # Filled: each array's own window; open: the finest array's box sizes for every array.
            for by_size, face, label in ((own, None, base), (common, "none", f"{base}, the finest array's box sizes")):
                points = [(n, d) for n, dims in by_size.items() for d in dims]
                if points:
                    ax.plot(*zip(*points), marker, mfc=face, label=label, alpha=0.8)
        ax.axhspan(1.052, 1.259, color="0.85", label="paper: 1.052-1.259")
        ax.axhline(1.44, color="k", ls=":", label="squares, Ref. [11]: 1.44, 1.39")
        ax.axhline(1.39, color="k", ls=":")
        from matplotlib.ticker import MaxNLocator

        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("array size N (N x N polygons)")
        ax.set_ylabel("box-counting dimension d")
        ax.set_title("Fig. 6: fractal dimension against array size")
        ax.legend(fontsize=8, loc="lower right")
        ax.grid(alpha=0.3)
        with atomic_path(out / "dimension_vs_size.png") as tmp:
            fig.savefig(tmp, format="png", dpi=150)
    except Exception as err:  # a figure never costs the table
        log(f"reproduce: warning: Fig. 6 figure failed ({type(err).__name__}: {_one_line(err)})")


def add_arguments(parser: Any) -> Any:
    """The options of ``hydrofrac reproduce`` on an argparse parser; returns it."""
    parser.add_argument("--quick", action="store_true",
                        help="reduced sizes and end times (minutes on 2 cores; what CI runs)")
    parser.add_argument("--out", default=str(DEFAULT_OUT),
                        help=f"output directory (default {DEFAULT_OUT})")
    parser.add_argument("--only",
                        help="comma-separated row ids (e.g. fig4,fig7; fig12 = both Fig. 12 rows)")
    parser.add_argument("--fresh", action="store_true",
                        help="run every scenario again (by default a rerun into the same --out "
                        "reuses the finished runs of the same config and resumes an interrupted one)")
    parser.add_argument("--cells", type=int, help="cap nx and ny further (tests)")
    parser.add_argument("--t-end", type=float, dest="t_end", help="cap the end time further (s; tests)")
    parser.add_argument("--doc", help="Markdown file whose marked table is rewritten "
                        "(default docs/REPRODUCTION.md of the source tree, else OUT/REPRODUCTION.md)")
    return parser
