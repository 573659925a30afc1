"""``import``: turn a foreign log (any CSV with a header row) into the course's data format.

A real rig logs what its firmware likes: its own column names, time in milliseconds, a motor sign
opposite to the course's, angles from another zero, samples a little irregular. ``import`` maps each
course column onto an expression of one log column::

    python -m pendcon_course import log.csv -o exp.csv --map t=time_ms/1000 \\
        --map phi=pos1+3.14159 --map delta=pos2 --map u=-tau1 --map u2=tau2 --start measured

Each ``--map NAME=EXPR`` takes one column of the log and an optional sign, scale and offset: EXPR is an
arithmetic expression (``+ - * /``, parentheses, numbers, ``pi``) in exactly one column name; a column
whose name is not a Python identifier is written in braces (``{pos 1}``). The result must be affine in
the column (``-tau1*2.5`` yes, ``tau1*tau1`` no). ``t``, ``u`` and ``phi`` are required, and ``delta`` or
``psi`` (then ``delta = psi - phi``).

The time column may be non-uniform. The uniform grid starts at the first time stamp (shifted to 0) with
step ``--sample-time`` (default: the median step of the log). Measured signals (phi, delta, psi, z, i)
are interpolated linearly; inputs (u, u2, d) are zero-order held, as the rig held them: a grid row
takes the logged command in force at the middle of its sample interval (the one that covers most of
it), so jittered stamps do not delay the inputs. The jitter found (the largest and the rms relative
deviation of the log's steps from the grid step) and the mapping are written into the metadata.

Refused, with one line naming the file, the log line and what is wrong (exit status 2): a map naming a
column the log does not have, a time column that does not increase, a gap longer than ten sample
times, a non-numeric or non-finite value in a mapped column.
"""
from __future__ import annotations

import ast
import csv
import io
import math
import os

import numpy as np

from . import dataio
from .dataio import DataError

__all__ = ["ColumnMap", "parse_map", "read_log", "import_log", "add_arguments", "run", "MAX_GAP",
           "INPUTS", "MEASURED"]

MAX_GAP = 10
"""Largest gap in the log, in sample times, that is still interpolated across."""
INPUTS = ("u", "u2", "d")
"""Course columns that are inputs: zero-order held onto the grid."""
MEASURED = ("phi", "delta", "psi", "z", "i")
"""Course columns that are measurements: linearly interpolated."""


class ColumnMap:
    """``NAME = a * COLUMN + b``: one course column as an affine function of one log column."""

    def __init__(self, name: str, column: str, scale: float, offset: float, text: str):
        self.name, self.column, self.scale, self.offset, self.text = name, column, scale, offset, text

    def apply(self, values: np.ndarray) -> np.ndarray:
        return self.scale * values + self.offset

    def __repr__(self):
        return f"ColumnMap({self.name}={self.text!r}: {self.scale:g}*{self.column}{self.offset:+g})"


def _bad_map(text, why):
    raise DataError(f"--map {text!r}: {why}")


def _affine(node, text, names):
    """(column or None, scale, offset) of an expression node; refuses anything not affine in one column."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return None, 0.0, float(node.value)
    if isinstance(node, ast.Name):
        if node.id in names:
            return names[node.id], 1.0, 0.0
        if node.id == "pi":
            return None, 0.0, math.pi
        _bad_map(text, f"'{node.id}' is not a number")  # (column names were replaced by placeholders)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        col, a, b = _affine(node.operand, text, names)
        return (col, -a, -b) if isinstance(node.op, ast.USub) else (col, a, b)
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div)):
        c1, a1, b1 = _affine(node.left, text, names)
        c2, a2, b2 = _affine(node.right, text, names)
        if isinstance(node.op, (ast.Add, ast.Sub)):
            if c1 is not None and c2 is not None:
                _bad_map(text, "uses two columns; a map takes one column with a sign, scale and offset")
            s = 1.0 if isinstance(node.op, ast.Add) else -1.0
            return c1 if c1 is not None else c2, a1 + s * a2, b1 + s * b2
        if isinstance(node.op, ast.Mult):
            if c1 is not None and c2 is not None:
                _bad_map(text, "multiplies a column by a column; only numbers may scale it")
            if c1 is None:
                return c2, b1 * a2, b1 * b2
            return c1, a1 * b2, b1 * b2
        if c2 is not None:  # division by a column
            _bad_map(text, "divides by a column; only numbers may scale it")
        if b2 == 0.0:
            _bad_map(text, "divides by zero")
        return c1, a1 / b2, b1 / b2
    _bad_map(text, "is not an expression of one column with + - * / and numbers")


def parse_map(text: str, columns) -> ColumnMap:
    """Parse ``NAME=EXPR`` against the log's column names (see the module docstring)."""
    if "=" not in text:
        _bad_map(text, "must read NAME=EXPR, e.g. phi=pos1+3.14159")
    name, expr = (part.strip() for part in text.split("=", 1))
    allowed = dataio.REQUIRED_COLUMNS + tuple(c for c in dataio.OPTIONAL_COLUMNS)
    if name not in allowed:
        _bad_map(text, f"unknown course column '{name}' (use one of {', '.join(allowed)})")
    names, placeholder = {}, expr
    # braces name any column: {pos 1}; bare identifiers must be columns (or pi)
    out, i = [], 0
    while i < len(placeholder):
        ch = placeholder[i]
        if ch == "{":
            j = placeholder.find("}", i)
            if j < 0:
                _bad_map(text, "'{' is not closed by '}'")
            col = placeholder[i + 1:j]
            if col not in columns:
                _bad_map(text, f"the log has no column '{col}' (it has: {', '.join(columns)})")
            key = f"_c{len(names)}"
            names[key] = col
            out.append(key)
            i = j + 1
        else:
            out.append(ch)
            i += 1
    source = "".join(out)
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError:
        _bad_map(text, "is not a valid expression")
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id not in names and node.id != "pi":
            if node.id not in columns:
                _bad_map(text, f"the log has no column '{node.id}' (it has: {', '.join(columns)})")
            names[node.id] = node.id
    col, a, b = _affine(tree.body, text, names)
    if col is None:
        _bad_map(text, "names no column of the log")
    if a == 0.0:
        _bad_map(text, "scales the column by zero")
    return ColumnMap(name, col, a, b, expr)


def read_log(path) -> tuple[list[str], dict, list[int]]:
    """The log's header, its columns as text lists, and the file line number of every data row.

    Leading lines starting with ``#`` are skipped; the delimiter (comma, semicolon, tab) is taken from
    the header line.
    """
    path = os.fspath(path)
    try:
        text = dataio.read_bytes(path, "log").decode("utf-8-sig")
    except UnicodeDecodeError:
        raise DataError(f"{path}: not UTF-8 text (a log must be a CSV text file)") from None
    lines = text.splitlines()
    n = 0
    while n < len(lines) and (not lines[n].strip() or lines[n].lstrip().startswith("#")):
        n += 1
    if n >= len(lines):
        raise DataError(f"{path}: no header row (a log needs a first row of column names)")
    head = lines[n]
    delim = max((",", ";", "\t"), key=head.count)
    if head.count(delim) == 0:
        delim = ","
    header = [h.strip() for h in next(csv.reader([head], delimiter=delim))]
    if len(set(header)) != len(header):
        raise DataError(f"{path}:{n + 1}: duplicate column names in the header")
    cols = {h: [] for h in header}
    linenos = []
    reader = csv.reader(io.StringIO("\n".join(lines[n + 1:])), delimiter=delim)
    for k, row in enumerate(reader, start=n + 2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise DataError(f"{path}:{k}: row has {len(row)} values, the header has {len(header)} columns")
        for h, c in zip(header, row):
            cols[h].append(c.strip())
        linenos.append(k)
    if len(linenos) < 2:
        raise DataError(f"{path}: needs at least 2 data rows, found {len(linenos)}")
    return header, cols, linenos


def _numbers(path, cols, column, linenos):
    out = np.empty(len(linenos))
    for j, c in enumerate(cols[column]):
        try:
            v = float(c)
        except ValueError:
            raise DataError(f"{path}:{linenos[j]}: non-numeric value {c!r} in column '{column}'") from None
        if not math.isfinite(v):
            raise DataError(f"{path}:{linenos[j]}: column '{column}' is {c} (NaN and inf are not data)")
        out[j] = v
    return out


def _zoh(t_log, values, grid, ts):
    """The input the rig applied over each grid interval [g, g + ts): the command held at its middle.

    The rig held each logged command from its time stamp until the next one. A grid row's value is
    held for one sample in the course's format, so it takes the command in force at the middle of its
    interval, g + ts/2: the one that covers most of it. (The command at g itself would delay every
    input by half a sample on average when the log's stamps are jittered.)
    """
    mid = grid + 0.5 * ts
    idx = np.searchsorted(t_log, mid + 1e-12 * max(1.0, abs(t_log[-1])), side="right") - 1
    return values[np.clip(idx, 0, None)]


def import_log(path, maps: list[str], sample_time: float | None = None, experiment: str = "free",
               equilibrium: str = "down-down", start: str = "rest", extra_meta: dict | None = None
               ) -> dataio.Record:
    """Read a foreign log and return it as a course :class:`~pendcon_course.dataio.Record` (see module)."""
    path = os.fspath(path)
    header, cols, linenos = read_log(path)
    parsed = {}
    for text in maps:
        m = parse_map(text, header)
        if m.name in parsed:
            _bad_map(text, f"'{m.name}' is mapped twice")
        parsed[m.name] = m
    for need in ("t", "u", "phi"):
        if need not in parsed:
            raise DataError(f"{path}: no --map for '{need}' (needed: t, u, phi and delta or psi)")
    if "delta" not in parsed and "psi" not in parsed:
        raise DataError(f"{path}: no --map for 'delta' or 'psi' (delta = psi - phi)")
    if experiment not in dataio.EXPERIMENTS:
        raise DataError(f"--experiment {experiment!r}: use one of {', '.join(dataio.EXPERIMENTS)}")
    if equilibrium not in dataio.EQUILIBRIA:
        raise DataError(f"--equilibrium {equilibrium!r}: use one of {', '.join(dataio.EQUILIBRIA)}")
    if start not in ("rest", "measured"):
        raise DataError(f"--start {start!r}: use rest or measured")
    values = {name: m.apply(_numbers(path, cols, m.column, linenos)) for name, m in parsed.items()}
    t = values.pop("t")
    dt = np.diff(t)
    bad = np.nonzero(dt <= 0)[0]
    if bad.size:
        j = int(bad[0])
        raise DataError(f"{path}:{linenos[j + 1]}: time does not increase ({t[j + 1]:.9g} s after {t[j]:.9g} s "
                        f"in '{parsed['t'].column}')")
    ts = float(np.median(dt)) if sample_time is None else float(sample_time)
    if not (math.isfinite(ts) and ts > 0):
        raise DataError(f"--sample-time {sample_time!r}: must be a positive number of seconds")
    gaps = np.nonzero(dt > MAX_GAP * ts)[0]
    if gaps.size:
        j = int(gaps[0])
        raise DataError(f"{path}:{linenos[j + 1]}: gap of {dt[j]:.6g} s in the time column, more than "
                        f"{MAX_GAP} sample times ({MAX_GAP * ts:.6g} s)")
    t0 = t[0]
    n = int(math.floor((t[-1] - t0) / ts * (1 + 1e-12))) + 1
    grid = np.arange(n) * ts
    rel = (t - t0)
    columns = {"t": grid}
    if "delta" not in values:
        values["delta"] = values["psi"] - values["phi"]
    for name, v in values.items():
        columns[name] = _zoh(rel, v, grid, ts) if name in INPUTS else np.interp(grid, rel, v)
    jitter = (dt - ts) / ts
    meta = {"pendcon-data": dataio.FORMAT_VERSION, "experiment": experiment, "equilibrium": equilibrium,
            "sample_time": ts, "start": start,
            "description": f"imported from {os.path.basename(path)} by python -m pendcon_course import",
            "import_source": os.path.basename(path),
            "import_map": "; ".join(f"{k}={m.text}" for k, m in parsed.items()),
            "import_rows": len(t),
            "import_jitter_max": float(np.max(np.abs(jitter))),
            "import_jitter_rms": float(np.sqrt(np.mean(jitter ** 2)))}
    if extra_meta:
        meta.update(extra_meta)
    return dataio.Record(meta, columns, path)


def add_arguments(p) -> None:
    """The ``import`` subcommand's arguments (CONTRACT)."""
    p.add_argument("log", metavar="LOG", help="foreign log: CSV with a header row")
    p.add_argument("-o", "--output", metavar="OUT.csv", required=True)
    p.add_argument("--map", dest="maps", action="append", default=[], metavar="NAME=EXPR",
                   help="course column NAME (t, u, phi, delta, psi, z, i, d, u2) as a sign, scale and offset "
                        "of one log column, e.g. phi=pos1+3.14159, u=-tau1*2.5, t=time_ms/1000; repeat it")
    p.add_argument("--sample-time", type=float, default=None, metavar="S",
                   help="grid step [s] (default: the median step of the log)")
    p.add_argument("--experiment", default="free", help="experiment kind (default: free)")
    p.add_argument("--equilibrium", default="down-down", help="where the rig sat (default: down-down)")
    p.add_argument("--start", default="rest", choices=("rest", "measured"),
                   help="rest: begins at rest in the equilibrium; measured: begins wherever its first "
                        "samples are (default: rest)")
    p.add_argument("--amplitude", type=float, default=None, help="[V] step height or sine amplitude")
    p.add_argument("--frequency", type=float, default=None, help="[rad/s] sine frequency")
    p.add_argument("--controller", default=None, help="controller name (closed_loop)")


def run(args) -> int:
    """The ``import`` command: write the converted record and check it loads."""
    extra = {k: v for k, v in (("amplitude", args.amplitude), ("frequency", args.frequency),
                               ("controller", args.controller)) if v is not None}
    rec = import_log(args.log, args.maps, args.sample_time, args.experiment, args.equilibrium, args.start,
                     extra)
    try:
        dataio.save(args.output, rec)
    except OSError as exc:
        raise DataError(f"{args.output}: cannot write ({exc.strerror or exc})") from None
    out = dataio.load(args.output)  # the converted file must satisfy the format it claims
    print(f"{args.output}: {len(out)} samples at {out.sample_time:.6g} s from {rec.meta['import_rows']} log rows; "
          f"time-step jitter max {rec.meta['import_jitter_max']:.3g}, rms {rec.meta['import_jitter_rms']:.3g} "
          f"of the step")
    return 0
