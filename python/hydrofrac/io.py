"""Results and run directories (docs/ARCHITECTURE.md): ``Result.save(dir)`` / ``load_result(dir)``.

A run directory holds ``config.toml``, ``history.csv``, ``events.csv``, ``snapshots.h5``,
``summary.json``, VTK files (``vtk/fracture_NNNN.vtu``) with the series ``fracture.pvd``, and
(written by the run loop) ``checkpoint.h5``. Every file is written under a temporary name
and renamed into place, so a killed run leaves each finished file readable.
"""
from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator, Optional, Union
from xml.sax.saxutils import quoteattr

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

from .config import Config, parse_config_text

__all__ = ["Result", "Snapshot", "load_result", "atomic_path", "atomic_write_text", "HistoryFile",
           "HISTORY_COLUMNS", "EVENT_COLUMNS"]

#: The figures ``hydrofrac.plotting.plot_run`` may write into a run directory, by the key
#: plot_run uses (one source: the CLI counts them as run files; plot_run looks its names up
#: here). Kept free of matplotlib so the CLI can read it without importing the plotting.
RUN_FIGURES: dict[str, str] = {
    "histories": "histories.png", "growth": "growth.png",
    "injection_pressure": "injection_pressure.png", "leakoff": "leakoff.png",
    "fracture_map": "fracture_map.png", "fracture_alone": "fracture_alone.png",
    "box_counting": "box_counting.png", "pore_pressure": "pore_pressure.png",
    "fracture_gif": "fracture.gif",
}

HISTORY_COLUMNS = ["t", "step", "p", "area", "perimeter", "V", "V_lost", "q_lost", "V_injected",
                   "n_broken", "kinetic_energy", "elastic_energy", "phase"]
EVENT_COLUMNS = ["time", "step", "beam", "i", "j", "mode", "x", "y", "energy"]

PathLike = Union[str, os.PathLike]


# ------------------------------------------------------------------ atomic writes
@contextmanager
def atomic_path(path: PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``
    (``os.replace``, atomic on POSIX); on failure remove it and leave ``path`` untouched."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; a result file honours the umask
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def _umask() -> int:
    """The process umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class HistoryFile:
    """``history.csv`` written as the run goes: the rows so far at once (atomically), then
    each new row appended and flushed, so that a killed run leaves its history on disk."""

    def __init__(self, path: PathLike, rows: list[dict]):
        import pandas as pd

        self.path = Path(path)
        frame = pd.DataFrame(rows, columns=HISTORY_COLUMNS) if rows else empty_history()
        with atomic_path(self.path) as tmp:
            frame.to_csv(tmp, index=False)
        self._file = open(self.path, "a", encoding="utf-8", newline="")

    def append(self, row: dict) -> None:
        import csv

        csv.writer(self._file, lineterminator="\n").writerow([row.get(c, "") for c in HISTORY_COLUMNS])
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def atomic_write_text(path: PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


# ------------------------------------------------------------------ output directories
def is_same_file(a: PathLike, b: PathLike) -> bool:
    """True when both paths exist and are one file (the input a run or sweep would rewrite)."""
    try:
        return Path(a).is_file() and Path(b).is_file() and Path(a).samefile(b)
    except OSError:
        return False


def names_a_file(target: str) -> bool:
    """Whether a command-line target is written as a file (``x.toml``, ``./x``, ``dir/x``). A bare
    name means the bundled scenario or sweep of that name even where a file or folder of that
    name sits in the working directory; only a bare name nothing bundled has is looked up as a file."""
    return target.endswith(".toml") or any(sep in target for sep in (os.sep, os.altsep) if sep)


def foreign_entries(directory: Path, own: set[str], own_suffix: Optional[str] = None) -> str:
    """The first names in ``directory`` that its owner (a run, a sweep) did not write, ``own``
    and names ending in ``own_suffix``; dot-files are ignored. '' when there are none."""
    foreign = sorted(p.name for p in directory.iterdir()
                     if p.name not in own and not p.name.startswith(".")
                     and not (own_suffix and p.name.endswith(own_suffix)))
    return ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")


# ------------------------------------------------------------------ data classes
@dataclass
class Snapshot:
    """The state of the rock and the fluid at fluid time ``t`` (contract fields, SI units).

    ``polygon_ids`` and ``broken_count`` (per polygon in ``polygons``) are extras used by
    the VTK output; either may be None."""

    t: float
    polygons: list[np.ndarray]
    boundary: np.ndarray
    wet_sides: np.ndarray
    broken: np.ndarray
    pore_pressure: Optional[np.ndarray] = None
    pore_extent: Optional[tuple[float, float, float, float]] = None
    polygon_ids: Optional[np.ndarray] = None
    broken_count: Optional[np.ndarray] = None


@dataclass
class Result:
    """What a run produced: config, history (DataFrame), events (DataFrame), snapshots."""

    config: Config
    history: pd.DataFrame
    events: pd.DataFrame
    snapshots: list[Snapshot] = field(default_factory=list)
    stop_reason: Optional[str] = None
    info: dict[str, Any] = field(default_factory=dict)

    def save(self, directory: PathLike, vtk: Optional[bool] = None) -> Path:
        """Write the run directory (atomically, file by file); returns its path.
        ``vtk`` defaults to ``config.vtk``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "config.toml", self.config.to_toml())
        with atomic_path(out / "history.csv") as tmp:
            self.history.to_csv(tmp, index=False)
        with atomic_path(out / "events.csv") as tmp:
            self.events.to_csv(tmp, index=False)
        with atomic_path(out / "snapshots.h5") as tmp:
            import h5py

            with h5py.File(tmp, "w") as f:
                write_snapshots(f, self.snapshots)
        if self.config.vtk if vtk is None else vtk:
            write_vtk_series(out, self.snapshots)
        summary = {"stop_reason": self.stop_reason, "n_records": len(self.history),
                   "n_events": len(self.events), "n_snapshots": len(self.snapshots), **self.info}
        atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, default=_jsonable) + "\n")
        return out

    def __repr__(self) -> str:
        t = float(self.history["t"].iloc[-1]) if len(self.history) else 0.0
        return (f"Result({self.config.name!r}, t={t:g} s, {len(self.history)} records, "
                f"{len(self.events)} breaks, {len(self.snapshots)} snapshots, "
                f"stop_reason={self.stop_reason!r})")


def _jsonable(v: Any) -> Any:
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    return str(v)


def empty_history() -> "pd.DataFrame":
    import pandas as pd

    return pd.DataFrame({c: pd.Series(dtype=object if c == "phase" else float) for c in HISTORY_COLUMNS})


def events_frame(events: Optional[dict[str, np.ndarray]]) -> "pd.DataFrame":
    """DataFrame with EVENT_COLUMNS from the core's ``events()`` dict (None -> empty)."""
    import pandas as pd

    if not events:
        return pd.DataFrame({c: pd.Series(dtype=object if c == "mode" else float) for c in EVENT_COLUMNS})
    data = {c: np.asarray(events[c]) for c in EVENT_COLUMNS if c in events}
    frame = pd.DataFrame(data)
    if "mode" in frame:
        frame["mode"] = frame["mode"].astype(str)
    return frame[[c for c in EVENT_COLUMNS if c in frame]]


# ------------------------------------------------------------------ snapshots (HDF5)
def _array(x: Any, cols: int) -> np.ndarray:
    a = np.asarray(x if x is not None else np.zeros((0, cols)), dtype=float)
    return a.reshape(-1, cols)


def write_snapshots(group: Any, snapshots: list[Snapshot]) -> None:
    """Write snapshots into an h5py group: one subgroup ``snap_NNNNN`` per snapshot with
    polygons as flat ``vertices`` (V, 2) + ``offsets`` (N+1,), and the other arrays."""
    group.attrs["count"] = len(snapshots)
    for k, snap in enumerate(snapshots):
        g = group.create_group(f"snap_{k:05d}")
        g.attrs["t"] = float(snap.t)
        polys = [np.asarray(p, dtype=float).reshape(-1, 2) for p in snap.polygons]
        sizes = np.array([len(p) for p in polys], dtype=np.int64)
        g.create_dataset("offsets", data=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64))
        g.create_dataset("vertices", data=np.concatenate(polys) if polys else np.zeros((0, 2)))
        g.create_dataset("boundary", data=_array(snap.boundary, 2))
        g.create_dataset("wet_sides", data=_array(snap.wet_sides, 4))
        g.create_dataset("broken", data=_array(snap.broken, 4))
        if snap.pore_pressure is not None:
            g.create_dataset("pore_pressure", data=np.asarray(snap.pore_pressure, dtype=float))
        if snap.pore_extent is not None:
            g.attrs["pore_extent"] = np.asarray(snap.pore_extent, dtype=float)
        if snap.polygon_ids is not None:
            g.create_dataset("polygon_ids", data=np.asarray(snap.polygon_ids, dtype=np.int64))
        if snap.broken_count is not None:
            g.create_dataset("broken_count", data=np.asarray(snap.broken_count, dtype=np.int64))


def read_snapshots(group: Any) -> list[Snapshot]:
    """Inverse of :func:`write_snapshots`."""
    out = []
    for name in sorted(k for k in group.keys() if k.startswith("snap_")):
        g = group[name]
        offsets = g["offsets"][()]
        vertices = g["vertices"][()].reshape(-1, 2)
        polygons = [vertices[offsets[i]:offsets[i + 1]].copy() for i in range(len(offsets) - 1)]
        extent = g.attrs.get("pore_extent")
        out.append(Snapshot(
            t=float(g.attrs["t"]), polygons=polygons, boundary=g["boundary"][()],
            wet_sides=g["wet_sides"][()], broken=g["broken"][()],
            pore_pressure=g["pore_pressure"][()] if "pore_pressure" in g else None,
            pore_extent=tuple(float(v) for v in extent) if extent is not None else None,
            polygon_ids=g["polygon_ids"][()] if "polygon_ids" in g else None,
            broken_count=g["broken_count"][()] if "broken_count" in g else None,
        ))
    return out


# ------------------------------------------------------------------ VTK
def write_vtk_series(out: Path, snapshots: list[Snapshot]) -> list[Path]:
    """One ``vtk/fracture_NNNN.vtu`` per snapshot (polygon mesh; cell data ``polygon_id``,
    ``broken_beams``) and the ParaView series ``fracture.pvd``."""
    import meshio

    vtk_dir = out / "vtk"
    vtk_dir.mkdir(exist_ok=True)
    files = []
    for k, snap in enumerate(snapshots):
        polys = [np.asarray(p, dtype=float).reshape(-1, 2) for p in snap.polygons]
        n = len(polys)
        ids = np.asarray(snap.polygon_ids if snap.polygon_ids is not None else np.arange(n), dtype=np.int64)
        broken = np.asarray(snap.broken_count if snap.broken_count is not None else np.zeros(n), dtype=np.int64)
        points = np.concatenate(polys) if polys else np.zeros((0, 2))
        starts = np.concatenate([[0], np.cumsum([len(p) for p in polys])])[:-1]
        blocks, id_data, broken_data = [], [], []
        for size in sorted({len(p) for p in polys}):
            members = [i for i, p in enumerate(polys) if len(p) == size]
            conn = np.array([np.arange(starts[i], starts[i] + size) for i in members], dtype=np.int64)
            blocks.append(("triangle" if size == 3 else "quad" if size == 4 else "polygon", conn))
            id_data.append(ids[members])
            broken_data.append(broken[members])
        mesh = meshio.Mesh(np.c_[points, np.zeros(len(points))], blocks,
                           cell_data={"polygon_id": id_data, "broken_beams": broken_data})
        path = vtk_dir / f"fracture_{k:04d}.vtu"
        with atomic_path(path) as tmp:
            meshio.write(tmp, mesh, file_format="vtu")
        files.append(path)
    entries = "\n".join(
        f'    <DataSet timestep="{float(s.t)!r}" group="" part="0" '
        f'file={quoteattr(f.relative_to(out).as_posix())}/>' for s, f in zip(snapshots, files))
    pvd = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
           f"  <Collection>\n{entries}\n  </Collection>\n</VTKFile>\n")
    atomic_write_text(out / "fracture.pvd", pvd)
    return files


# ------------------------------------------------------------------ loading
def load_result(directory: PathLike) -> Result:
    """Read a run directory written by :meth:`Result.save` back into a Result."""
    import pandas as pd

    d = Path(directory)
    if not (d / "config.toml").is_file():
        raise FileNotFoundError(f"{d}: not a run directory (no config.toml)")
    config = parse_config_text((d / "config.toml").read_text(encoding="utf-8"), str(d / "config.toml"))
    history = pd.read_csv(d / "history.csv") if (d / "history.csv").is_file() else empty_history()
    if "phase" in history:
        history["phase"] = history["phase"].astype(object)
    events = pd.read_csv(d / "events.csv", keep_default_na=False) if (d / "events.csv").is_file() \
        else events_frame(None)
    if "mode" in events:
        events["mode"] = events["mode"].astype(str)
    snapshots: list[Snapshot] = []
    if (d / "snapshots.h5").is_file():
        import h5py

        with h5py.File(d / "snapshots.h5", "r") as f:
            snapshots = read_snapshots(f)
    info: dict[str, Any] = {}
    if (d / "summary.json").is_file():
        info = json.loads((d / "summary.json").read_text(encoding="utf-8"))
    stop_reason = info.pop("stop_reason", None)
    for key in ("n_records", "n_events", "n_snapshots"):
        info.pop(key, None)
    return Result(config=config, history=history, events=events, snapshots=snapshots,
                  stop_reason=stop_reason, info=info)


# ------------------------------------------------------------------ checkpoints
CHECKPOINT_FORMAT = "hydrofrac-checkpoint-1"
# The first bytes of a checkpoint are an HDF5 user block (ignored by HDF5) holding a SHA-256 of
# everything after it, so a damaged file is refused before libhdf5 parses it (damaged HDF5
# metadata can make libhdf5 fail slowly or loop).
_USERBLOCK = 512
_USERBLOCK_TAG = b"hydrofrac-checkpoint sha256="


def write_checkpoint(path: PathLike, core_bytes: bytes, config: Config, history_rows: list[dict],
                     snapshots: list[Snapshot], counters: dict[str, Any]) -> Path:
    """Write a checkpoint atomically: the core state (``core``, uint8), the resolved config
    TOML (attribute ``config``), and the run state (group ``run``: history so far, snapshots,
    counters such as the next record index) so that a resumed run continues its history."""
    import h5py

    from . import __version__

    path = Path(path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w", userblock_size=_USERBLOCK) as f:
            f.create_dataset("core", data=np.frombuffer(core_bytes, dtype=np.uint8))
            f.attrs["config"] = config.to_toml()
            f.attrs["format"] = CHECKPOINT_FORMAT
            f.attrs["hydrofrac_version"] = __version__
            run = f.create_group("run")
            for key, value in counters.items():
                run.attrs[key] = value
            hist = run.create_group("history")
            hist.attrs["n_rows"] = len(history_rows)
            for col in HISTORY_COLUMNS:
                values = [row.get(col) for row in history_rows]
                if col == "phase":
                    hist.create_dataset(col, data=np.array([str(v) for v in values], dtype=h5py.string_dtype()))
                else:
                    hist.create_dataset(col, data=np.array(values, dtype=float))
            write_snapshots(run.create_group("snapshots"), snapshots)
        # The seal (a SHA-256 of the whole HDF5 part, hashed in C) covers every byte; it replaces
        # the per-dataset digest of earlier files, which hashed element by element in Python.
        _seal(Path(tmp))
    return path


def _seal(path: Path) -> None:
    """Writes the SHA-256 of the HDF5 part into the file's user block."""
    import hashlib

    with open(path, "r+b") as fh:
        fh.seek(_USERBLOCK)
        digest = hashlib.sha256(fh.read()).hexdigest().encode()
        fh.seek(0)
        fh.write((_USERBLOCK_TAG + digest + b"\n").ljust(_USERBLOCK, b"\0"))


def _check_seal(path: Path) -> None:
    """Refuses a file whose HDF5 part does not match the digest in its user block (files
    without one, from before the user block, are left to the HDF5 checks)."""
    import hashlib

    data = path.read_bytes()
    if not data.startswith(_USERBLOCK_TAG):
        if data[:8] == b"\x89HDF\r\n\x1a\n":
            return  # an older checkpoint: no seal
        raise ValueError(f"{path}: not a hydrofrac checkpoint or damaged header")
    head = data[:_USERBLOCK].split(b"\n", 1)[0][len(_USERBLOCK_TAG):]
    if hashlib.sha256(data[_USERBLOCK:]).hexdigest().encode() != head:
        raise ValueError(f"{path}: damaged or truncated checkpoint (checksum mismatch)")


def _digest(f: Any) -> str:
    """SHA-256 over every dataset and attribute of an open HDF5 file (names, dtypes, values),
    except the ``digest`` attribute itself: the check of files written before the seal."""
    import hashlib

    h = hashlib.sha256()

    def attrs(obj: Any) -> None:
        for key in sorted(obj.attrs.keys()):
            if key != "digest":
                h.update(key.encode())
                h.update(np.asarray(obj.attrs[key]).tobytes() if not isinstance(obj.attrs[key], str)
                         else obj.attrs[key].encode())

    def visit(name: str, obj: Any) -> None:
        h.update(name.encode())
        attrs(obj)
        if hasattr(obj, "dtype"):
            data = obj[()]
            h.update(str(obj.dtype).encode())
            h.update(b"".join(x if isinstance(x, bytes) else str(x).encode() for x in np.ravel(data))
                     if data.dtype == object else np.ascontiguousarray(data).tobytes())

    attrs(f)
    f.visititems(visit)
    return h.hexdigest()


def read_checkpoint(path: PathLike) -> tuple[bytes, Config, list[dict], list[Snapshot], dict[str, Any]]:
    """Inverse of :func:`write_checkpoint`: (core bytes, config, history rows, snapshots, counters).
    A damaged, truncated or foreign file raises one-line ValueError naming the path."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no checkpoint file")
    try:
        return _read_checkpoint(path)
    except Exception as err:  # h5py/HDF5, numpy and shape errors on a damaged file
        text = " ".join(str(err).split()) or type(err).__name__
        if text.startswith(str(path)):  # already ours
            raise ValueError(text) from None
        raise ValueError(f"{path}: damaged or truncated checkpoint ({text[:200]})") from None


def _read_checkpoint(path: Path) -> tuple[bytes, Config, list[dict], list[Snapshot], dict[str, Any]]:
    import h5py

    _check_seal(path)
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(f"{path}: not a hydrofrac checkpoint")
        if "digest" in f.attrs and str(f.attrs["digest"]) != _digest(f):
            raise ValueError(f"{path}: damaged checkpoint (checksum mismatch)")
        core_bytes = f["core"][()].tobytes()
        config = parse_config_text(str(f.attrs["config"]), f"{path} [config]")
        run = f["run"]
        counters = {k: v.item() if hasattr(v, "item") else v for k, v in run.attrs.items()}
        hist = run["history"]
        n = int(hist.attrs["n_rows"])
        cols = {c: hist[c][()] for c in HISTORY_COLUMNS}
        if any(len(v) != n for v in cols.values()):
            raise ValueError(f"{path}: damaged checkpoint (history columns of unequal length)")
        rows = []
        for k in range(n):
            row: dict[str, Any] = {}
            for c in HISTORY_COLUMNS:
                v = cols[c][k]
                row[c] = v.decode() if isinstance(v, bytes) else (int(v) if c in ("step", "n_broken") else float(v))
            rows.append(row)
        snapshots = read_snapshots(run["snapshots"])
    return core_bytes, config, rows, snapshots, counters
