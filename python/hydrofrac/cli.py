"""The ``hydrofrac`` command line: run, scenarios, plot, validate, sweep.

Bad input ends with one line ``hydrofrac: error: <field>: <message>`` on stderr and exit
code 2; Ctrl-C during a run writes a checkpoint and exits with 130, SIGTERM likewise with 143.
"""
from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import os
import sys
from pathlib import Path
from typing import Any, Iterator, NoReturn, Optional, Sequence

from .config import RESUMABLE_KEYS, Config, ConfigError, load_config
from .io import RUN_FIGURES, foreign_entries, is_same_file, names_a_file

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 130, 143
DEFAULT_SCENARIO = "fig11-cal"
# Files a run directory holds, its data and its figures (hydrofrac.plotting.plot_run); anything
# else in --out means it is someone else's directory.
RUN_DATA_FILES = {"config.toml", "history.csv", "events.csv", "snapshots.h5", "summary.json",
                  "checkpoint.h5", "fracture.pvd", "vtk"}
RUN_FILES = RUN_DATA_FILES | set(RUN_FIGURES.values())


class UsageError(Exception):
    """Bad input on the command line; the message is the one line shown to the user."""


class Terminated(KeyboardInterrupt):
    """SIGTERM (batch schedulers, ``timeout``) during a run: handled like Ctrl-C."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise Terminated()


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` inside the block, so a run writes its checkpoint as on
    Ctrl-C; outside the main thread (embedded) SIGTERM is left alone."""
    import signal

    try:
        previous, installed = signal.signal(signal.SIGTERM, _on_sigterm), True
    except ValueError:  # not the main thread
        previous, installed = None, False
    try:
        yield
    finally:
        if installed:  # previous is None when a handler was set outside Python: SIG_DFL then
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


def _interruption(stop: BaseException) -> tuple[str, int]:
    """("terminated (SIGTERM)", 143) or ("interrupted", 130) for a KeyboardInterrupt, which
    may be a RunInterrupted raised while handling the Terminated of :func:`_on_sigterm`."""
    if isinstance(stop, Terminated) or isinstance(stop.__context__, Terminated):
        return "terminated (SIGTERM)", EXIT_TERMINATED
    return "interrupted", EXIT_INTERRUPTED


def _writable_dir(path: Path, option: str) -> None:
    """Create ``path`` (and parents) and check a file can be written there; UsageError if not."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".hydrofrac-write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise UsageError(f"{option}: cannot write to {path} ({err.strerror or err})") from None


def _check_out_dir(out: Path, force: bool) -> None:
    """Refuse a non-empty directory that is not a run directory (unless --force). With
    --force the previous run's files are removed first, so that its checkpoint, frames or
    figures are not taken later for the new run's (``--resume`` would continue the old run)."""
    if not out.is_dir():
        return
    if force:
        import shutil

        for name in sorted(RUN_FILES):
            path = out / name
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            elif path.exists() or path.is_symlink():
                path.unlink()
        return
    shown = foreign_entries(out, RUN_FILES)
    if shown:
        raise UsageError(f"--out: {out} is not empty and not a run directory (holds {shown}); "
                         "choose another directory or pass --force")
    if (out / "checkpoint.h5").exists() or (out / "history.csv").exists():
        raise UsageError(f"--out: {out} already holds a run (use --resume {out} to continue it, "
                         "or --force to overwrite)")


def _refuse_own_config(target: Optional[str], out: Path) -> None:
    """The run writes ``out/config.toml``: refuse when that is the config file being run,
    which the run would overwrite (with --force too: it is the user's input, not a run's)."""
    if target and is_same_file(out / "config.toml", target):
        raise UsageError(f"--out: {out} holds the config file {target} the run would overwrite "
                         "with its own; choose another --out")


def _resume_config(out: Path, saved: Config, sets: Sequence[str]) -> tuple[Config, dict[str, Any]]:
    """The config to continue with: the checkpoint's, with ``--set`` changes and any edit of
    ``DIR/config.toml`` applied when they touch only RESUMABLE_KEYS; else UsageError naming
    the keys. Returns (config, changed fields)."""
    changes: dict[str, Any] = {}
    edited = out / "config.toml"
    if edited.is_file():
        on_disk = load_config(edited)
        changes.update({k: v for k, v in on_disk.model_dump().items() if v != getattr(saved, k)})
    cli_changes = dict(parse_set(item) for item in sets)
    changes.update(cli_changes)
    fixed = sorted(k for k in changes if k not in RESUMABLE_KEYS and k in Config.model_fields)
    if fixed:
        source = "--set" if set(fixed) <= set(cli_changes) else f"{edited} differs from the checkpoint in"
        raise UsageError(f"--resume: {source} {', '.join(fixed)}: cannot change when resuming "
                         f"(allowed: {', '.join(RESUMABLE_KEYS)}); start a new run instead")
    cfg = saved.replace(**changes) if changes else saved
    return cfg, {k: getattr(cfg, k) for k in changes if getattr(cfg, k) != getattr(saved, k)}


def _warn_endless(cfg: Config) -> None:
    if cfg.t_end is None and cfg.target_volume is None and not cfg.stop_at_equilibrium:
        print("hydrofrac: warning: t_end: not set and no stop rule but breakthrough; the run may not "
              "end (set t_end, target_volume or stop_at_equilibrium)", file=sys.stderr)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage block
        raise UsageError(message)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _err(message: str) -> None:
    print(f"hydrofrac: error: {_one_line(message)}", file=sys.stderr)


# ------------------------------------------------------------------ config resolution
def parse_set(item: str) -> tuple[str, Any]:
    """``name=value`` with value a TOML literal (``1e6``, ``true``, ``"x"``, ``[1, 2]``);
    anything that is not a TOML literal is taken as a string."""
    from .config import tomllib

    name, sep, raw = item.partition("=")
    name, raw = name.strip(), raw.strip()
    if not sep or not name or not name.isidentifier() or not raw:
        raise UsageError(f"--set: expected name=value, got {item!r}")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return name, value


def resolve_config(target: Optional[str], sets: Sequence[str] = ()) -> Config:
    """A scenario name or a TOML file, with ``--set`` overrides applied and validated."""
    from .scenarios import scenario, scenario_names

    target = target or DEFAULT_SCENARIO
    path = Path(target)
    as_file = names_a_file(target)  # a bundled name means the scenario, ./quick the file
    if target in scenario_names() and not as_file:
        cfg = scenario(target)
    elif as_file or path.exists():
        cfg = load_config(path)
        if cfg.name == Config.model_fields["name"].default:  # unnamed file: name the run after it
            cfg = cfg.replace(name=path.stem)
    else:
        raise UsageError(f"{target}: unknown scenario and no such file "
                         f"(scenarios: {', '.join(scenario_names())})")
    changes = dict(parse_set(s) for s in sets)
    return cfg.replace(**changes) if changes else cfg


def _set_threads(value: Optional[str]) -> None:
    if value is None:
        return
    try:
        n = int(value)
    except ValueError:
        n = 0
    if n < 1:
        raise UsageError(f"--threads: must be an integer >= 1, got {value!r}")
    # The core's module is loaded by now (the config reads its schema), but its worker pool is
    # built at the first step and reads RAYON_NUM_THREADS then: setting it here takes effect.
    os.environ["RAYON_NUM_THREADS"] = str(n)


# ------------------------------------------------------------------ commands
def cmd_run(args: argparse.Namespace) -> int:
    _set_threads(args.threads)
    if args.resume is not None:
        if args.target is not None:
            raise UsageError("--resume: give either a run directory to resume or a scenario, not both")
        if args.out is not None or args.force:
            raise UsageError(f"--resume: continues in its own directory {args.resume}; "
                             "--out and --force belong to a new run")
        out = Path(args.resume)
        if not (out / "checkpoint.h5").is_file():
            raise UsageError(f"--resume: {out} has no checkpoint.h5")
        _writable_dir(out, "--resume")
    else:
        cfg = resolve_config(args.target, args.set or [])
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        out = Path(args.out) if args.out else Path("runs") / f"{cfg.name}-{stamp}"
        _refuse_own_config(args.target, out)
        _check_out_dir(out, args.force)
        _writable_dir(out, "--out")
        _warn_endless(cfg)

    from .simulation import RunInterrupted, Simulation, check_memory, core_module

    try:
        core_error = core_module().SimulationError
    except ImportError as err:
        _err(f"the compiled core hydrofrac._core is not available ({err}); build it with `maturin develop --release`")
        return EXIT_FAILURE
    if args.resume is not None:
        sim = Simulation.restore(out / "checkpoint.h5")
        cfg, changed = _resume_config(out, sim.config, args.set or [])
        if changed:
            sim.update_config(**changed)
            print(f"hydrofrac: resuming with {', '.join(f'{k} = {v!r}' for k, v in changed.items())}")
        print(f"hydrofrac: resuming {sim.config.name} at t = {sim.time:g} s in {out}")
    else:
        check_memory(cfg)
        sim = Simulation(cfg)
        print(f"hydrofrac: running {cfg.name} -> {out}")
    sys.stdout.flush()
    try:
        with _sigterm_as_interrupt():
            result = sim.run(progress=not args.quiet, out_dir=out)
    except RunInterrupted as stop:
        where = f"; checkpoint {stop.checkpoint} (continue with: hydrofrac run --resume {out})" \
            if stop.checkpoint else ""
        what, code = _interruption(stop)
        print(f"hydrofrac: {what} at t = {sim.time:g} s{where}", file=sys.stderr)
        return code
    except core_error as err:
        _err(str(err))
        return EXIT_FAILURE
    print(f"hydrofrac: stopped at t = {sim.time:g} s ({result.stop_reason or 'end of run'}); "
          f"{sim.n_broken} broken beams; results in {out}")
    if sim.pump_start_time is not None:  # docs/MODEL.md §9a
        print(f"hydrofrac: the rock came to rest before breaking down: column pumped from t = "
              f"{sim.pump_start_time:g} s ({sim.injected_volume:.3g} m^3)")
    if sim.breakdown is not None:
        print(f"hydrofrac: breakdown at t = {sim.breakdown[0]:g} s, {sim.breakdown[1] / 1e6:.4g} MPa")
    if args.profile:
        print(profile_table(sim))
    _plot(result, out, quiet=args.quiet)
    return EXIT_OK


def profile_table(sim: Any) -> str:
    """The per-stage wall time of everything the core stepped so far: seconds, share, and
    microseconds per polygon-step (the stages are those of docs/ARCHITECTURE.md, in order)."""
    core = sim._sim
    times = dict(core.stage_times())
    total = sum(times.values())
    steps, polygons = max(core.step_count, 1), max(core.n_polygons, 1)
    lines = [f"stage times: {core.step_count} steps x {core.n_polygons} polygons, "
             f"{total:.3f} s in the stages",
             f"  {'stage':<18} {'s':>9} {'share':>7} {'us/polygon-step':>16}"]
    for name, seconds in times.items():
        share = seconds / total if total > 0 else 0.0
        lines.append(f"  {name:<18} {seconds:9.3f} {share:7.1%} {1e6 * seconds / (steps * polygons):16.4f}")
    lines.append(f"  {'total':<18} {total:9.3f} {1:7.0%} {1e6 * total / (steps * polygons):16.4f}")
    factorizations = getattr(core, "leakoff_factorizations", 0)
    if factorizations:
        # Each change of the fluid's grid nodes refactorizes the leak-off problem (inside the
        # leak-off stage): what that stage's time is made of on a large grid.
        lines.append(f"  leak-off factorizations: {factorizations}")
    return "\n".join(lines)


def _plot(result_or_dir: Any, out: Path, quiet: bool = False) -> list[Path]:
    """Figures via hydrofrac.plotting, if available; a failure there only warns."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        from .plotting import plot_run
    except ImportError as err:
        if not quiet:
            print(f"hydrofrac: note: plotting unavailable ({err}); data are in {out}", file=sys.stderr)
        return []
    try:
        paths = list(plot_run(result_or_dir, out))
    except Exception as err:  # never lose a run to a figure
        print(f"hydrofrac: warning: plotting failed ({type(err).__name__}: {_one_line(err)}); "
              f"the run data in {out} are intact", file=sys.stderr)
        return []
    if not quiet:
        print(f"hydrofrac: {len(paths)} figures in {out}")
    return paths


def cmd_plot(args: argparse.Namespace) -> int:
    run_dir = Path(args.run_dir)
    if not (run_dir / "config.toml").is_file():
        raise UsageError(f"{run_dir}: not a run directory (no config.toml)")
    if not (run_dir / "history.csv").is_file():
        raise UsageError(f"{run_dir}: no history.csv to plot (the run recorded nothing yet)")
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        from .plotting import plot_run
    except ImportError as err:
        _err(f"plotting unavailable: {err}")
        return EXIT_FAILURE
    out = Path(args.out) if args.out else run_dir
    _writable_dir(out, "--out")
    try:
        paths = list(plot_run(run_dir, out))
    except (KeyError, ValueError, OSError) as err:  # a damaged or hand-edited history / snapshots
        detail = f"missing column {err}" if isinstance(err, KeyError) else _one_line(err)
        raise UsageError(f"{run_dir}: cannot plot its history.csv / snapshots.h5 ({detail}); "
                         "they must be as a run writes them") from None
    if not paths:
        raise UsageError(f"{run_dir}: nothing to plot (no history rows and no snapshots)")
    for path in paths:
        print(path)
    return EXIT_OK


def cmd_scenarios(args: argparse.Namespace) -> int:
    from .scenarios import list_scenarios

    items = list_scenarios()
    width = max(map(len, items))
    for name, description in items.items():
        print(f"{name:<{width}}  {description}")
    return EXIT_OK


def cmd_params(args: argparse.Namespace) -> int:
    """Every config key by table, as TOML with its default and description (a key or table
    name narrows the list)."""
    import tomli_w

    from .config import TABLES, Config

    fields = Config.model_fields
    wanted = set(args.names or [])
    unknown = wanted - set(TABLES) - set(fields)
    if unknown:
        raise UsageError(f"params: unknown key or table {', '.join(sorted(unknown))} "
                         f"(tables: {', '.join(TABLES)}; keys: see `hydrofrac params`)")
    for table, keys in TABLES.items():
        shown = [k for k in keys if not wanted or table in wanted or k in wanted]
        if not shown:
            continue
        print(f"[{table}]")
        for key in shown:
            field = fields[key]
            default = field.default
            line = (f"# {key} = (none)" if default is None
                    else tomli_w.dumps({key: default}).strip())
            print(f"{line:<40}  # {field.description or ''}")
        print()
    return EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    cfg = resolve_config(args.file, args.set or [])
    from .simulation import check_memory

    check_memory(cfg)
    _warn_endless(cfg)
    try:
        from . import _core
    except ImportError:
        _core = None  # type: ignore[assignment]
    if _core is not None and hasattr(_core, "critical_dt") and not cfg.force_dt:
        crit = float(_core.critical_dt(cfg.core_params()))
        if cfg.dt > crit:
            raise ConfigError(f"dt: {cfg.dt:g} s is above the critical time step {crit:.3g} s "
                              "(allowed: dt <= critical, or force_dt = true)", "dt")
    print(f"{args.file}: ok ({cfg.name}: {cfg.nx}x{cfg.ny} polygons, fluid {cfg.fluid_model}, "
          f"sigma_x {cfg.sigma_x / 1e6:g} MPa, sigma_y {cfg.sigma_y / 1e6:g} MPa)")
    return EXIT_OK


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run an ensemble (docs/SWEEPS.md): exit 0 when every point is ok, 1 when some failed."""
    workers = None
    if args.workers is not None:
        workers = int(args.workers) if args.workers.isdigit() else 0
        if workers < 1:
            raise UsageError(f"--workers: must be an integer >= 1, got {args.workers!r}")
        if args.scheduler:
            raise UsageError("--workers: only without --scheduler (the cluster there has its own workers)")
    from .sweep import check_out_dir, load_sweep, sweep

    spec = load_sweep(args.sweep)
    try:
        import distributed  # noqa: F401
    except ImportError as err:
        _err(f"dask.distributed is not available ({err}); install it with pip install 'hydrofrac[sweep]'")
        return EXIT_FAILURE
    out = Path(args.out) if args.out else Path("sweeps") / spec.name
    check_out_dir(out, args.sweep)
    n_points = len(spec.points())
    print(f"hydrofrac: sweep {spec.name}: {n_points} points -> {out}")
    sys.stdout.flush()
    try:
        result = sweep(spec, out, workers=workers, scheduler=args.scheduler, progress=not args.quiet)
    except ConnectionError as err:  # no scheduler at that address
        raise UsageError(f"--scheduler: {err}") from None
    if spec.plot:
        try:
            figure = result.plot()
            if figure is not None and not args.quiet:
                print(f"hydrofrac: figure {figure}")
        except Exception as err:  # never lose a sweep to a figure
            print(f"hydrofrac: warning: plotting failed ({type(err).__name__}: {_one_line(err)})",
                  file=sys.stderr)
    if spec.plot:
        from .sweep_plots import statistics_lines

        for line in statistics_lines(result.summary, spec.plot["x"], spec.plot["y"], spec.plot.get("series", ())):
            print(f"hydrofrac: {line}")
    failed = result.summary[result.summary["status"] != "ok"]
    print(f"hydrofrac: {len(result.summary) - len(failed)} ok, {len(failed)} failed "
          f"({result.n_skipped} done earlier); summary in {out / 'summary.csv'}")
    for _, row in failed.head(5).iterrows():
        print(f"hydrofrac: failed {row['point_id']}: {row['error']}", file=sys.stderr)
    return EXIT_FAILURE if len(failed) else EXIT_OK


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce

    only = args.only.split(",") if args.only else None
    try:
        with _sigterm_as_interrupt():
            report = reproduce(args.out, quick=args.quick, only=only, cells=args.cells, t_end=args.t_end,
                               doc=args.doc, log=lambda line: print(line, flush=True), fresh=args.fresh)
    except KeyboardInterrupt as stop:
        what, code = _interruption(stop)
        print(f"hydrofrac: reproduce {what}; the same command continues it (finished runs are "
              "reused, the interrupted one resumes from its checkpoint)", file=sys.stderr)
        return code
    return EXIT_FAILURE if report.failed else EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of ``hydrofrac``."""
    p = _Parser(prog="hydrofrac", description="2D DEM simulator of hydraulic fracturing")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run a scenario or a TOML config")
    r.add_argument("target", nargs="?", help=f"scenario name or config file (default {DEFAULT_SCENARIO}; "
                   "a bundled name means the scenario: write ./NAME for a file of that name)")
    r.add_argument("--out", help="run directory (default runs/<name>-<timestamp>)")
    r.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a field (TOML literal)")
    r.add_argument("--threads", help="worker threads of the core (sets RAYON_NUM_THREADS)")
    r.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its checkpoint.h5")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--profile", action="store_true",
                   help="print the time per stage of the step (and per polygon-step) at the end")
    r.add_argument("--force", action="store_true",
                   help="write into a non-empty --out directory (a previous run's files there are removed first)")
    r.set_defaults(func=cmd_run)
    s = sub.add_parser("scenarios", help="list the bundled scenarios")
    s.set_defaults(func=cmd_scenarios)
    pl = sub.add_parser("plot", help="write the figures of a run directory")
    pl.add_argument("run_dir")
    pl.add_argument("--out", help="figure directory (default: the run directory)")
    pl.set_defaults(func=cmd_plot)
    pa = sub.add_parser("params", help="every config key with its default, unit and meaning, by table")
    pa.add_argument("names", nargs="*", metavar="KEY_OR_TABLE", help="only these keys or tables")
    pa.set_defaults(func=cmd_params)
    v = sub.add_parser("validate", help="check a config file or scenario")
    v.add_argument("file")
    v.add_argument("--set", action="append", metavar="NAME=VALUE")
    v.set_defaults(func=cmd_validate)
    sw = sub.add_parser("sweep", help="run an ensemble of runs on Dask (docs/SWEEPS.md)")
    from .sweep import sweep_names
    sw.add_argument("sweep", help=f"sweep TOML file or bundled sweep name ({', '.join(sweep_names())})")
    sw.add_argument("--out", help="sweep directory (default sweeps/<name>; a rerun skips finished points)")
    sw.add_argument("--workers", help="worker processes of the local cluster (default: the cores)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="submit to this Dask scheduler instead")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sw.set_defaults(func=cmd_sweep)
    from .reproduce import add_arguments as reproduce_arguments
    reproduce_arguments(sub.add_parser("reproduce", help="run the paper's figures and regenerate the "
                                       "table of docs/REPRODUCTION.md")).set_defaults(func=cmd_reproduce)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``hydrofrac`` console script; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except (UsageError, ConfigError) as err:
        _err(str(err))
        return EXIT_USAGE
    except ValueError as err:  # the core's parameter checks name the field first
        _err(str(err))
        return EXIT_USAGE
    except FileNotFoundError as err:
        _err(f"{err.filename or ''}: {err.strerror or err}" if err.filename else str(err))
        return EXIT_USAGE
    except OSError as err:  # an unwritable or vanished output path
        _err(f"{err.filename or ''}: {err.strerror or err}" if err.filename else str(err))
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("hydrofrac: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
