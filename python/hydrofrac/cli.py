"""The ``hydrofrac`` command line: run, scenarios, plot, validate, sweep.

Bad input ends with one line ``hydrofrac: error: <field>: <message>`` on stderr and exit
code 2; Ctrl-C during a run writes a checkpoint and exits with 130.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import os
import sys
from pathlib import Path
from typing import Any, NoReturn, Optional, Sequence

from .config import Config, ConfigError, load_config

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_SCENARIO = "fig11"


class UsageError(Exception):
    """Bad input on the command line; the message is the one line shown to the user."""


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
    if path.suffix == ".toml" or path.exists() or os.sep in target:
        cfg = load_config(path)
        if cfg.name == Config.model_fields["name"].default:  # unnamed file: name the run after it
            cfg = cfg.replace(name=path.stem)
    elif target in scenario_names():
        cfg = scenario(target)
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
    if "hydrofrac._core" in sys.modules:  # pragma: no cover - only when embedded
        print("hydrofrac: warning: the core is already loaded; --threads has no effect", file=sys.stderr)
    os.environ["RAYON_NUM_THREADS"] = str(n)


# ------------------------------------------------------------------ commands
def cmd_run(args: argparse.Namespace) -> int:
    _set_threads(args.threads)
    if args.resume is not None:
        if args.target is not None or args.set:
            raise UsageError("--resume: give either a run directory to resume or a scenario/--set, not both")
        out = Path(args.resume)
        if not (out / "checkpoint.h5").is_file():
            raise UsageError(f"--resume: {out} has no checkpoint.h5")
    else:
        cfg = resolve_config(args.target, args.set or [])
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        out = Path(args.out) if args.out else Path("runs") / f"{cfg.name}-{stamp}"
        if (out / "checkpoint.h5").exists():
            raise UsageError(f"--out: {out} already holds a run (use --resume {out} to continue it)")

    from .simulation import RunInterrupted, Simulation, core_module

    try:
        core_error = core_module().SimulationError
    except ImportError as err:
        _err(f"the compiled core hydrofrac._core is not available ({err}); build it with `maturin develop --release`")
        return EXIT_FAILURE
    if args.resume is not None:
        sim = Simulation.restore(out / "checkpoint.h5")
        print(f"hydrofrac: resuming {sim.config.name} at t = {sim.time:g} s in {out}")
    else:
        sim = Simulation(cfg)
        print(f"hydrofrac: running {cfg.name} -> {out}")
    sys.stdout.flush()
    try:
        result = sim.run(progress=not args.quiet, out_dir=out)
    except RunInterrupted as stop:
        where = f"; checkpoint {stop.checkpoint} (continue with: hydrofrac run --resume {out})" \
            if stop.checkpoint else ""
        print(f"hydrofrac: interrupted at t = {sim.time:g} s{where}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except core_error as err:
        _err(str(err))
        return EXIT_FAILURE
    print(f"hydrofrac: stopped at t = {sim.time:g} s ({result.stop_reason or 'end of run'}); "
          f"{sim.n_broken} broken beams; results in {out}")
    _plot(result, out, quiet=args.quiet)
    return EXIT_OK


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
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        from .plotting import plot_run
    except ImportError as err:
        _err(f"plotting unavailable: {err}")
        return EXIT_FAILURE
    out = Path(args.out) if args.out else run_dir
    for path in plot_run(run_dir, out):
        print(path)
    return EXIT_OK


def cmd_scenarios(args: argparse.Namespace) -> int:
    from .scenarios import list_scenarios

    items = list_scenarios()
    width = max(map(len, items))
    for name, description in items.items():
        print(f"{name:<{width}}  {description}")
    return EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    cfg = resolve_config(args.file, args.set or [])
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
    from .sweep import load_sweep, sweep

    spec = load_sweep(args.sweep)
    try:
        import distributed  # noqa: F401
    except ImportError as err:
        _err(f"dask.distributed is not available ({err}); install it with pip install 'hydrofrac[sweep]'")
        return EXIT_FAILURE
    out = Path(args.out) if args.out else Path("sweeps") / spec.name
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
    failed = result.summary[result.summary["status"] != "ok"]
    print(f"hydrofrac: {len(result.summary) - len(failed)} ok, {len(failed)} failed "
          f"({result.n_skipped} done earlier); summary in {out / 'summary.csv'}")
    for _, row in failed.head(5).iterrows():
        print(f"hydrofrac: failed {row['point_id']}: {row['error']}", file=sys.stderr)
    return EXIT_FAILURE if len(failed) else EXIT_OK


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce

    only = args.only.split(",") if args.only else None
    report = reproduce(args.out, quick=args.quick, only=only, cells=args.cells, t_end=args.t_end,
                       doc=args.doc, log=lambda line: print(line, flush=True))
    return EXIT_FAILURE if report.failed else EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of ``hydrofrac``."""
    p = _Parser(prog="hydrofrac", description="2D DEM simulator of hydraulic fracturing")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run a scenario or a TOML config")
    r.add_argument("target", nargs="?", help=f"scenario name or config file (default {DEFAULT_SCENARIO})")
    r.add_argument("--out", help="run directory (default runs/<name>-<timestamp>)")
    r.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a field (TOML literal)")
    r.add_argument("--threads", help="worker threads of the core (sets RAYON_NUM_THREADS)")
    r.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its checkpoint.h5")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_run)
    s = sub.add_parser("scenarios", help="list the bundled scenarios")
    s.set_defaults(func=cmd_scenarios)
    pl = sub.add_parser("plot", help="write the figures of a run directory")
    pl.add_argument("run_dir")
    pl.add_argument("--out", help="figure directory (default: the run directory)")
    pl.set_defaults(func=cmd_plot)
    v = sub.add_parser("validate", help="check a config file or scenario")
    v.add_argument("file")
    v.add_argument("--set", action="append", metavar="NAME=VALUE")
    v.set_defaults(func=cmd_validate)
    sw = sub.add_parser("sweep", help="run an ensemble of runs on Dask (docs/SWEEPS.md)")
    sw.add_argument("sweep", help="sweep TOML file or bundled sweep name (fig6, fig8)")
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
        _err(f"{err.filename or ''}: {err.strerror or err}")
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("hydrofrac: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
