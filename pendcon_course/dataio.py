"""Reading and writing recorded experiments in the CONTRACT's CSV format: the one loader of the course.

Every command and notebook reads data through :func:`load`; anything it cannot use is refused with a
:class:`DataError` whose message is one line naming the file, the line number where known, and what is
wrong. Nothing is guessed silently.

Optional columns: ``psi``, ``z``, ``i``, ``d`` and ``u2`` (a known torque at D2 [N m]). The key
``# start: rest|measured`` says where a record begins (``rest``, the default: at rest in its
equilibrium; ``measured``: wherever its first samples are; :func:`pendcon_course.simulate.start_state`
turns that into a state).

Examples
--------
>>> import numpy as np, tempfile, os
>>> from pendcon_course.dataio import Record, load, save
>>> rec = Record({"experiment": "step", "equilibrium": "down-down", "sample_time": 0.001,
...               "amplitude": 1.0}, {"t": np.arange(3) * 1e-3, "u": np.ones(3),
...               "phi": np.zeros(3), "delta": np.zeros(3)})
>>> path = os.path.join(tempfile.mkdtemp(), "x.csv")
>>> save(path, rec); load(path).sample_time
0.001
"""
from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass, field

import numpy as np

__all__ = ["DataError", "Record", "load", "save", "EXPERIMENTS", "EQUILIBRIA", "REQUIRED_COLUMNS",
           "OPTIONAL_COLUMNS", "FORMAT_VERSION", "STARTS"]

FORMAT_VERSION = "1"
EXPERIMENTS = ("step", "sine", "chirp", "closed_loop", "free")
EQUILIBRIA = ("down-down", "up-up", "down-up", "up-down")
REQUIRED_COLUMNS = ("t", "u", "phi", "delta")
OPTIONAL_COLUMNS = ("psi", "z", "i", "d", "u2")
"""``u2``: a known torque at D2 [N m] (a motor at the elbow), acting on delta = psi - phi."""
STARTS = ("rest", "measured")
"""``# start:``: ``rest`` (default) begins at rest in ``equilibrium``; ``measured`` begins wherever the
first samples are, possibly moving (every simulation starts from the state estimated from them)."""
JITTER = 1e-6
"""Largest relative deviation of a time step from sample_time (CONTRACT)."""


class DataError(ValueError):
    """An unusable data file; the message is one line: ``FILE[:LINE]: what is wrong``."""


@dataclass
class Record:
    """One experiment: metadata (``key: value`` pairs, typed for the known keys) and columns (SI)."""

    meta: dict
    columns: dict
    path: str = field(default="<memory>")

    @property
    def t(self) -> np.ndarray:
        """Time [s]."""
        return self.columns["t"]

    @property
    def u(self) -> np.ndarray:
        """Commanded amplifier input [V] (the torque at D1 [N m] on a torque-input rig)."""
        return self.columns["u"]

    @property
    def phi(self) -> np.ndarray:
        """Lower link angle [rad] (0 hanging, pi upright)."""
        return self.columns["phi"]

    @property
    def delta(self) -> np.ndarray:
        """Relative angle psi - phi [rad]."""
        return self.columns["delta"]

    @property
    def u2(self) -> np.ndarray:
        """Known torque at D2 [N m]: the ``u2`` column, zeros without one."""
        return self.columns["u2"] if "u2" in self.columns else np.zeros_like(self.t)

    @property
    def start(self) -> str:
        """``rest`` (the default) or ``measured`` (``# start:``)."""
        return self.meta.get("start", "rest")

    @property
    def sample_time(self) -> float:
        """[s]."""
        return float(self.meta["sample_time"])

    @property
    def experiment(self) -> str:
        return self.meta["experiment"]

    @property
    def equilibrium(self) -> str:
        return self.meta["equilibrium"]

    @property
    def name(self) -> str:
        """The file's base name (how the diagnosis and report refer to it)."""
        return os.path.basename(self.path)

    def __len__(self) -> int:
        return int(self.t.size)


def _fail(path, msg, line=None):
    where = f"{path}:{line}" if line is not None else f"{path}"
    raise DataError(f"{where}: {msg}")


def _number(path, line, key, text, positive=False):
    tok = text.split()[0] if text.split() else ""
    try:
        v = float(tok)
    except ValueError:
        _fail(path, f"metadata '{key}' must be a number, got {text!r}", line)
    if not math.isfinite(v) or (positive and v <= 0):
        _fail(path, f"metadata '{key}' must be a {'positive ' if positive else ''}finite number, "
                    f"got {text!r}", line)
    return v


def _parse_meta(path, lines):
    meta, metaline = {}, {}
    n = 0
    for n, raw in enumerate(lines, start=1):
        s = raw.strip()
        if not s.startswith("#"):
            break
        body = s[1:].strip()
        if not body:
            continue
        if ":" not in body:
            _fail(path, f"metadata line must read '# key: value', got {s!r}", n)
        key, value = (part.strip() for part in body.split(":", 1))
        if not key:
            _fail(path, "metadata line has an empty key", n)
        if key in meta:
            _fail(path, f"metadata '{key}' given twice", n)
        meta[key], metaline[key] = value, n
    else:
        n += 1
    return meta, metaline, n


def _typed_meta(path, meta, metaline):
    def need(key):
        if key not in meta:
            _fail(path, f"missing metadata '# {key}: ...'")
        return meta[key]

    version = need("pendcon-data").split()[0] if need("pendcon-data").split() else ""
    if version != FORMAT_VERSION:
        _fail(path, f"unsupported format version pendcon-data: {meta['pendcon-data']!r} "
                    f"(this course reads version {FORMAT_VERSION})", metaline["pendcon-data"])
    exp = need("experiment").split()[0] if need("experiment").split() else ""
    if exp not in EXPERIMENTS:
        _fail(path, f"unknown experiment {meta['experiment']!r}: use one of {', '.join(EXPERIMENTS)}",
              metaline["experiment"])
    eq = need("equilibrium").split()[0] if need("equilibrium").split() else ""
    if eq not in EQUILIBRIA:
        _fail(path, f"unknown equilibrium {meta['equilibrium']!r}: use one of {', '.join(EQUILIBRIA)}",
              metaline["equilibrium"])
    typed = dict(meta)
    typed["pendcon-data"], typed["experiment"], typed["equilibrium"] = version, exp, eq
    typed["sample_time"] = _number(path, metaline.get("sample_time"), "sample_time",
                                   need("sample_time"), positive=True)
    if exp in ("step", "sine", "chirp"):
        typed["amplitude"] = _number(path, metaline.get("amplitude"), "amplitude", need("amplitude"))
    elif "amplitude" in meta:
        typed["amplitude"] = _number(path, metaline["amplitude"], "amplitude", meta["amplitude"])
    if exp == "sine":
        typed["frequency"] = _number(path, metaline.get("frequency"), "frequency", need("frequency"),
                                     positive=True)
    elif "frequency" in meta:
        typed["frequency"] = _number(path, metaline["frequency"], "frequency", meta["frequency"],
                                     positive=True)
    if "start" in meta:
        start = meta["start"].split()[0] if meta["start"].split() else ""
        if start not in STARTS:
            _fail(path, f"unknown start {meta['start']!r}: use one of {', '.join(STARTS)}",
                  metaline["start"])
        typed["start"] = start
    if exp == "closed_loop":
        ctrl = need("controller").strip()
        if not ctrl:
            _fail(path, "metadata 'controller' is empty", metaline["controller"])
        typed["controller"] = ctrl.split()[0]
    return typed


def read_bytes(path, what: str = "data file", error=None, missing: str = "no such file") -> bytes:
    """A file's bytes, or one line naming it and why it cannot be read (``error``, default DataError).

    ``what`` names the kind of file ("is a directory, not a data file"); ``missing`` is the message
    for a file that does not exist.
    """
    error = DataError if error is None else error
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except FileNotFoundError:
        raise error(f"{path}: {missing}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, not a {what}") from None
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror or exc})") from None


def load(path) -> Record:
    """Read and validate one CONTRACT CSV file; raise :class:`DataError` (one line) if unusable."""
    path = os.fspath(path)
    raw = read_bytes(path)
    if not raw.strip():
        _fail(path, "empty file")
    if b"\x00" in raw:
        _fail(path, "binary file (NUL bytes), not a CSV text file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        _fail(path, "not UTF-8 text (binary data?)", line)
    lines = text.splitlines()
    meta, metaline, hline = _parse_meta(path, lines)
    typed = _typed_meta(path, meta, metaline)
    if hline > len(lines):
        _fail(path, "no header line 't,u,phi,delta' after the metadata")
    header = [h.strip() for h in lines[hline - 1].split(",")]
    seen = set()
    for h in header:
        if h in seen:
            _fail(path, f"duplicate column '{h}'", hline)
        if h not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS:
            if not h:
                _fail(path, "empty column name in the header", hline)
            if _isfloat(h):  # (DataError is a ValueError: test first, then fail outside any try)
                _fail(path, "no header line: expected column names like 't,u,phi,delta', got numbers",
                      hline)
            _fail(path, f"unknown column '{h}' (allowed: {', '.join(REQUIRED_COLUMNS + OPTIONAL_COLUMNS)})",
                  hline)
        seen.add(h)
    missing = [c for c in REQUIRED_COLUMNS if c not in seen]
    if missing:
        _fail(path, f"missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)}", hline)
    ncol = len(header)
    # a recording the rig marked incomplete (a fault right after the start) may hold a single row
    min_rows = 1 if str(meta.get("complete", "")).strip().lower() == "false" else 2
    arr, lineno = _parse_rows(path, lines, hline, ncol, header, min_rows)
    cols = {h: arr[:, j].copy() for j, h in enumerate(header)}
    _check_time(path, cols["t"], typed["sample_time"], lineno)
    return Record(typed, cols, path)


def _parse_rows(path, lines, hline, ncol, header, min_rows: int = 2):
    """The data rows as an array (fast path: numpy; on any problem, a line-by-line scan that names it)."""
    body = [(n, lines[n - 1].strip()) for n in range(hline + 1, len(lines) + 1)]
    body = [(n, s) for n, s in body if s]
    if len(body) < min_rows:
        extra = "" if min_rows == 1 else " (1 is enough in a file marked '# complete: false')"
        _fail(path, f"needs at least {min_rows} data row{'s' if min_rows > 1 else ''}, found {len(body)}{extra}")
    lineno = [n for n, _ in body]
    try:
        arr = np.loadtxt(io.StringIO("\n".join(s for _, s in body)), delimiter=",", comments=None,
                         ndmin=2, dtype=float)
        ok = arr.shape == (len(body), ncol) and bool(np.all(np.isfinite(arr)))
    except ValueError:
        ok = False
    if ok:
        return arr, lineno
    for n, s in body:  # slow path: find the first bad row and say what is wrong with it
        if s.startswith("#"):
            _fail(path, "metadata line after the header (all '# key: value' lines come first)", n)
        cells = s.split(",")
        if len(cells) != ncol:
            _fail(path, f"row has {len(cells)} values, the header has {ncol} columns", n)
        for name, c in zip(header, cells):
            if not _isfloat(c):
                _fail(path, f"non-numeric value {c.strip()!r} in column '{name}'", n)
            if not math.isfinite(float(c)):
                _fail(path, f"column '{name}' is {c.strip()} (NaN and inf are not data)", n)
    _fail(path, "data rows could not be read")  # pragma: no cover - the scan above names the problem


def _isfloat(c):
    try:
        float(c)
        return True
    except ValueError:
        return False


def _check_time(path, t, ts, lineno):
    if abs(t[0]) > JITTER * ts:
        _fail(path, f"time must start at 0, starts at {t[0]!r}", lineno[0])
    dt = np.diff(t)
    slack = JITTER * ts + 4 * np.finfo(float).eps * np.abs(t[1:])
    bad = np.nonzero(np.abs(dt - ts) > slack)[0]
    if bad.size:
        j = int(bad[0])
        if np.all(np.abs(dt - dt[0]) <= slack):
            _fail(path, f"sample_time {ts!r} s disagrees with t (its step is {dt[0]!r} s)", lineno[1])
        _fail(path, f"time is not uniform: step {dt[j]!r} s between rows, sample_time is {ts!r} s",
              lineno[j + 1])


def _fmt(v: float) -> str:
    return repr(float(v))


def save(path, rec: Record, extra_meta: dict | None = None) -> None:
    """Write a Record in the CONTRACT format (metadata first, then t,u,phi,delta and extras)."""
    meta = {"pendcon-data": FORMAT_VERSION}
    meta.update({k: v for k, v in rec.meta.items() if k != "pendcon-data"})
    if extra_meta:
        meta.update(extra_meta)
    order = [c for c in REQUIRED_COLUMNS + OPTIONAL_COLUMNS if c in rec.columns]
    n = rec.columns["t"].size
    ts = float(meta["sample_time"])
    t = np.arange(n) * ts  # exactly uniform
    data = np.column_stack([t if c == "t" else np.asarray(rec.columns[c], float) for c in order])
    with open(path, "w", encoding="utf-8") as fh:
        for k, v in meta.items():
            fh.write(f"# {k}: {_fmt(v) if isinstance(v, float) else v}\n")
        fh.write(",".join(order) + "\n")
        np.savetxt(fh, data, fmt="%.12g", delimiter=",")
