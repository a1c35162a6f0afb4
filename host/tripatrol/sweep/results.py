"""The RESULTS table of a sweep: one row per cell, Parquet or CSV by extension.

A sweep appends each finished cell to a journal beside the table,
RESULTS.journal: one JSON line per cell, written with a single write(2)
on an O_APPEND descriptor, so a kill leaves at most one torn last line,
which readers skip.  Every FOLD_SECONDS, and at the end, the table and the
journal are folded into a new RESULTS written beside it and renamed over
it (atomic), and only then is the journal emptied; a kill between the two
leaves rows in both, which the cell id makes the same row.  So whatever
moment a sweep is killed at, RESULTS and its journal together hold every
cell that had finished, and ``read`` (and ``--resume``) see them all.
"""
from __future__ import annotations

import json
import math
import os
import time

from .._json import numpy_default
from ..errors import TripatrolError

#: the parameter columns, in order (docs/SWEEPS.md); NA where not applicable
PARAMETERS = ("mode", "env", "policy", "robots", "steps", "rounds", "window", "seed", "move_rounds",
              "speed", "loss", "burst", "async", "add")
#: the metric columns (NA when the cell failed or its run has no such figure)
METRICS = ("n", "mapping_robots", "lower_bound", "max_refresh", "mean_refresh", "refresh_count", "ratio",
           "rounds_per_move", "max_refresh_moves", "mean_refresh_moves", "moves", "sent_ir",
           "sent_radio", "heard", "lost", "inbox_full")
COLUMNS = ("cell",) + PARAMETERS + METRICS + ("error", "seconds")
_STRING = ("cell", "mode", "env", "policy", "window", "burst", "add", "error")
_FLOAT = ("speed", "loss", "mean_refresh", "ratio", "rounds_per_move", "max_refresh_moves",
          "mean_refresh_moves", "seconds")
#: pandas dtypes of the columns (nullable, so that NA is NA in every column)
DTYPES = {c: ("string" if c in _STRING else "Float64" if c in _FLOAT else "boolean" if c == "async"
              else "UInt64" if c == "seed" else "Int64") for c in COLUMNS}
FORMATS = {".parquet": "parquet", ".csv": "csv"}
#: seconds between folds of the journal into RESULTS while a sweep runs
FOLD_SECONDS = 30.0


def parameter_columns(df) -> list[str]:
    """The parameter columns (PARAMETERS, in order) that `df` has."""
    return [c for c in PARAMETERS if c in df.columns]


def journal_path(path: str) -> str:
    return str(path) + ".journal"


def format_of(path: str) -> str:
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in FORMATS:
        raise TripatrolError(f"{path}: a results table is .parquet or .csv (by its extension), "
                             f"not {ext or 'a name without one'}")
    return FORMATS[ext]


def frame(rows):
    """A DataFrame of row dicts with the RESULTS columns and dtypes."""
    import pandas as pd
    df = pd.DataFrame.from_records(list(rows), columns=list(COLUMNS))
    for c in COLUMNS:
        col = df[c].astype(object).where(df[c].notna(), None)
        df[c] = col.map(_nan_to_none).astype(DTYPES[c])
    return df


def _nan_to_none(v):
    return None if isinstance(v, float) and math.isnan(v) else v


def read(path: str, journal: bool = True):
    """The RESULTS table at `path` (with the rows of a leftover journal, of
    a sweep killed or still running); bad file: one-line TripatrolError."""
    fmt = format_of(path)
    jpath = journal_path(path)
    have_table = os.path.exists(path)
    if not have_table and not (journal and os.path.exists(jpath)):
        raise TripatrolError(f"{path}: no such file")
    df = _read_table(path, fmt) if have_table else frame([])
    if journal:
        extra = read_journal(jpath)
        if extra:
            df = merge(df, extra)
    return df


def _read_table(path: str, fmt: str):
    import pandas as pd
    try:
        if fmt == "parquet":
            df = pd.read_parquet(path)
        else:
            df = pd.read_csv(path, dtype={c: ("object" if DTYPES[c] == "boolean" else DTYPES[c])
                                          for c in COLUMNS},
                             keep_default_na=False, na_values=[""])
    except Exception as e:  # OSError, ValueError, and pyarrow's and the CSV parser's own
        text = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise TripatrolError(f"{path}: not a readable {fmt} results table ({text})") from None
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise TripatrolError(f"{path}: not a tripatrol sweep results table (no column "
                             f"{', '.join(missing[:3])}{', ...' if len(missing) > 3 else ''})")
    try:
        if fmt == "csv":
            df["async"] = df["async"].map({"True": True, "False": False, None: None}, na_action="ignore")
        return df[list(COLUMNS)].astype(DTYPES)
    except (TypeError, ValueError) as e:
        raise TripatrolError(f"{path}: a column has values of the wrong type ({e})") from None


def read_journal(path: str) -> list[dict]:
    """The rows of a journal; a torn last line (a kill mid-write) is skipped."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except FileNotFoundError:
        return []
    except OSError as e:
        raise TripatrolError(f"cannot read {path}: {e.strerror}") from None
    rows = []
    lines = data.split(b"\n")
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except ValueError:
            if i == len(lines) - 1:
                continue  # the torn last line of a kill
            raise TripatrolError(f"{path}: line {i + 1} is not a JSON row") from None
        if not isinstance(row, dict) or "cell" not in row:
            raise TripatrolError(f"{path}: line {i + 1} is not a results row")
        rows.append(row)
    return rows


def merge(df, rows: list[dict], order=None):
    """`df` with `rows` (dicts) added, the later row of a cell winning,
    in grid `order` (cell ids) and then the order they came in."""
    import pandas as pd
    parts = [f for f in (df, frame(rows) if rows else None) if f is not None and len(f)]
    both = pd.concat(parts, ignore_index=True) if len(parts) > 1 else parts[0] if parts else frame([])
    both = both.drop_duplicates("cell", keep="last")
    if order is not None:
        rank = {c: i for i, c in enumerate(order)}
        key = both["cell"].map(lambda c: rank.get(c, len(rank))).astype("int64")
        both = both.iloc[key.argsort(kind="stable").to_numpy()]
    return both.reset_index(drop=True)


def failed(df):
    """True for the rows of cells that failed."""
    return df["error"].notna() & (df["error"].str.strip() != "")


class Writer:
    """Keeps a sweep's rows: RESULTS plus its journal (see the module docstring).

    resume=False refuses an existing RESULTS (or journal); resume=True
    starts from their rows.  `order` is the grid's cell ids (the rows'
    order in RESULTS)."""

    def __init__(self, path: str, resume: bool = False, order=None, fold_seconds: float | None = None):
        self.path, self.fmt = str(path), format_of(path)
        self.jpath = journal_path(path)
        self.order = order
        self.fold_seconds = FOLD_SECONDS if fold_seconds is None else fold_seconds
        found = [p for p in (self.path, self.jpath) if os.path.exists(p)]
        if found and not resume:
            raise TripatrolError(f"{found[0]} exists: add --resume to run only the cells it lacks, "
                                 "or remove it")
        here = os.path.dirname(os.path.abspath(self.path))
        try:
            os.makedirs(here, exist_ok=True)
        except OSError as e:
            raise TripatrolError(f"cannot write {self.path}: {e.strerror or e}") from None
        if not os.access(here, os.W_OK):  # found now, not after the first cells ran
            raise TripatrolError(f"cannot write {self.path}: {here} is not writable")
        self.df = read(self.path) if found else frame([])
        self.pending: list[dict] = []
        self.fd = None  # the journal is opened by the first row: a sweep that never ran writes nothing
        self._last = time.monotonic()
        if os.path.exists(self.jpath):
            self._open()  # a killed sweep's journal (or a running one's: refused now, not later)

    def _open(self) -> None:
        try:
            self.fd = os.open(self.jpath, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        except OSError as e:
            raise TripatrolError(f"cannot write {self.jpath}: {e.strerror}") from None
        try:  # one sweep at a time into a table (the lock goes with the process, even killed)
            import fcntl
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # pragma: no cover - not POSIX
            pass
        except OSError:
            os.close(self.fd)
            self.fd = None
            raise TripatrolError(f"another sweep is writing {self.path} (it holds {self.jpath})") from None
        if os.fstat(self.fd).st_size:
            self.fold()  # a torn line of a killed sweep's journal must not prefix the next row

    @property
    def done(self) -> set:
        """Ids of the cells that succeeded (a failed cell is run again)."""
        ok = self.table()
        return set(ok.loc[~failed(ok), "cell"])

    def table(self):
        if self.pending:
            self.df, self.pending = merge(self.df, self.pending, self.order), []
        return self.df

    def add(self, row: dict) -> None:
        if self.fd is None:
            self._open()
        line = json.dumps({c: row.get(c) for c in COLUMNS}, default=numpy_default) + "\n"
        os.write(self.fd, line.encode())  # one write: all of the line or none of it survives a kill
        self.pending.append(row)
        if time.monotonic() - self._last >= self.fold_seconds:
            self.fold()

    def fold(self) -> None:
        """Write RESULTS from everything so far, atomically, then empty the journal."""
        t0 = time.monotonic()
        df = merge(self.table(), [], self.order)
        self.df = df
        tmp = os.path.join(os.path.dirname(os.path.abspath(self.path)),
                           f".{os.path.basename(self.path)}.tmp")
        try:
            if self.fmt == "parquet":
                df.to_parquet(tmp, index=False)
            else:
                df.to_csv(tmp, index=False)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
        except OSError as e:
            raise TripatrolError(f"cannot write {self.path}: {e.strerror or e}") from None
        if self.fd is not None:
            os.ftruncate(self.fd, 0)
        took = time.monotonic() - t0
        self._last = time.monotonic()
        # a large table folds less often, so that folding stays a small part of the time
        self.fold_seconds = max(self.fold_seconds, 20 * took)

    def close(self) -> None:
        if self.fd is None:
            if not os.path.exists(self.jpath):
                return  # nothing added, nothing to fold
            self._open()  # a killed sweep's journal, folded in
        self.fold()
        os.close(self.fd)
        self.fd = None
        os.remove(self.jpath)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
