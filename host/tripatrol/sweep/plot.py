"""The `tripatrol sweep plot` figure: one metric of a RESULTS table against
one parameter, the mean over seeds with error bars.

``plot(df, x, y, hue=..., facet=..., where=..., out=...)`` draws one line
per `hue` value and one subplot per `facet` value (shared axes, a grid of
at most ceil(sqrt(k)) columns).  A numeric x is a numeric axis (log scale
when its positive values span two decades or more); any other x is a
categorical axis in sorted order, drawn as markers only.  Failed cells (a
non-empty `error`) are left out and counted in the title.

A point of the figure must differ from its neighbours only in x, hue and
facet, and its rows only in seed: if any other parameter varies within a
point the mean would silently mix runs that are not repeats of each other,
so that is an error naming the parameters; `where` (``["window=0:2000",
"loss=0,0.1"]``, the command's --where) keeps only the rows wanted.

``points(...)`` is the table the figure draws, for tests and for anyone who
wants the numbers: one row per (facet, hue, x) with mean, lo, hi and n.
"""
from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable, Optional

import numpy as np

from ..errors import TripatrolError
from ..experiments.plots import COLORS, _save
from ..experiments.stats import spread as seed_spread
from ..figures import pyplot
from .results import failed as failed_mask, parameter_columns

if TYPE_CHECKING:  # pandas is imported by the functions that use it (1.5 s)
    import pandas as pd

FORMATS = ("png", "svg", "pdf")
#: how the error bars are drawn: name -> words in the figure's caption
SPREADS = {"std": "mean \u00b1 standard deviation over seeds",
           "minmax": "mean, bars from min to max over seeds"}
#: the --where value of a parameter that does not apply to a cell
NA = "NA"
LOG_DECADES = 2.0  # a positive numeric x spanning this many decades gets a log axis


@dataclass
class Drawn:
    """What plot() drew: the figure (closed in pyplot, so nothing piles
    up; it can still be saved), its subplots in facet order, the plotted
    table and the rows left out."""
    figure: object
    axes: list
    points: pd.DataFrame
    failed: int      # cells with an error, left out
    missing: int     # cells that succeeded but have no y (or x, hue, facet), left out
    caption: str


def _columns(df: pd.DataFrame, *names) -> None:
    for name in names:
        if name is not None and name not in df.columns:
            near = difflib.get_close_matches(str(name), list(map(str, df.columns)), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise TripatrolError(f"no column {name!r} in the results{hint}; columns: "
                                 f"{', '.join(map(str, df.columns))}")


def _parse_where(df: pd.DataFrame, where) -> list[tuple[str, list]]:
    """["KEY=V1,V2", ...] or {KEY: value or [values]} -> [(KEY, [typed values])]."""
    if not where:
        return []
    if isinstance(where, dict):
        items = [(k, v if isinstance(v, (list, tuple, set)) else [v]) for k, v in where.items()]
    else:
        items = []
        for w in ([where] if isinstance(where, str) else where):
            key, sep, vals = str(w).partition("=")
            key = key.strip()
            if not sep or not key or vals.strip() == "":
                raise TripatrolError(f"--where {w!r} is not KEY=VALUE (or KEY=V1,V2)")
            items.append((key, [v.strip() for v in vals.split(",")]))
    out = []
    for key, vals in items:
        _columns(df, key)
        out.append((key, [_typed(df[key], key, v) for v in vals]))
    return out


def _typed(col: pd.Series, key: str, v):
    """A --where value as the column's type: '10' matches 10 and 10.0;
    NA matches the cells the parameter does not apply to."""
    import pandas as pd
    if v is None or v is pd.NA or v == NA:
        return None
    if not isinstance(v, str):
        return v
    if pd.api.types.is_bool_dtype(col):
        low = v.lower()
        if low in ("true", "1", "yes"):
            return True
        if low in ("false", "0", "no"):
            return False
        raise TripatrolError(f"--where {key}={v}: {key} is true or false")
    if pd.api.types.is_numeric_dtype(col):
        try:
            return float(v)
        except ValueError:
            raise TripatrolError(f"--where {key}={v}: {key} is a number") from None
    return v


def _where_text(where) -> str:
    if isinstance(where, dict):
        return " ".join(f"{k}={v}" for k, v in where.items())
    return where if isinstance(where, str) else " ".join(map(str, where))


def _apply_where(df: pd.DataFrame, conds) -> pd.DataFrame:
    import pandas as pd
    for key, vals in conds:
        col = df[key]
        given = [v for v in vals if v is not None]
        if pd.api.types.is_numeric_dtype(col) and not pd.api.types.is_bool_dtype(col):
            keep = col.astype(float).isin([float(v) for v in given])
        else:
            keep = col.astype(str).isin([str(v) for v in given])
        if len(given) < len(vals):
            keep = keep | col.isna()
        df = df[keep.fillna(False).astype(bool)]
    return df


def _sort_key(values) -> list:
    vals = list(values)
    try:
        return sorted(vals)
    except TypeError:  # mixed types: by their text
        return sorted(vals, key=str)


def _fmt(v) -> str:
    import pandas as pd
    if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
        return "NA"
    if isinstance(v, (float, np.floating)) and float(v).is_integer():
        return str(int(v))
    return str(v)


def _varying(rows: pd.DataFrame, fixed: Iterable[str], params: list[str]) -> dict:
    """Parameter -> its values, for the parameters (not `fixed`) that take
    more than one value among `rows` of one point."""
    out = {}
    for p in params:
        if p in fixed:
            continue
        vals = rows[p].astype(object).where(rows[p].notna(), None).unique()
        if len(vals) > 1:
            out[p] = _sort_key(vals)
    return out


def points(df: pd.DataFrame, x: str, y: str, hue: Optional[str] = None, facet: Optional[str] = None,
           where=None, spread: str = "std") -> tuple[pd.DataFrame, int, int]:
    """The plotted table: one row per (facet, hue, x), sorted, with columns
    facet, hue, x (those given), mean, lo, hi (the error bar's ends) and n
    (the seeds behind the point); and the counts of failed cells and of
    cells without a value of y, x, hue or facet that were left out."""
    import pandas as pd
    if spread not in SPREADS:
        raise TripatrolError(f"unknown spread {spread!r}; one of {', '.join(SPREADS)}")
    _columns(df, x, y, hue, facet)
    keys = [c for c in (facet, hue, x) if c is not None]
    if len(set(keys)) != len(keys):
        raise TripatrolError(f"x, hue and facet must be different columns (got {', '.join(keys)})")
    if y in keys:
        raise TripatrolError(f"y ({y}) is also on x, hue or facet")
    df = _apply_where(df, _parse_where(df, where))
    if df.empty:
        raise TripatrolError(f"no rows left after --where {_where_text(where)}")
    bad = failed_mask(df)
    failed = int(bad.sum())
    ok = df[~bad]
    if ok.empty:
        raise TripatrolError(f"no rows left: all {failed} cells failed (see their error column)")
    yv = ok[y]
    if not pd.api.types.is_numeric_dtype(yv):
        # a CSV column of numbers and blanks may come as text
        blank = yv.isna() | (yv.astype(str).str.strip() == "")
        conv = pd.to_numeric(yv.where(~blank), errors="coerce")
        if (conv.isna() & ~blank).any():
            text = yv[conv.isna() & ~blank].iloc[0]
            raise TripatrolError(f"y column {y!r} is not numeric (it holds {text!r}); pick a metric column")
        yv = conv
    ok = ok.assign(**{y: yv.astype(float)})
    # a cell without a value on one of the axes (NA: the parameter does not
    # apply to its mode, or the run has no such figure) cannot be drawn
    has = ok[[y] + keys].notna().all(axis=1)
    missing = int((~has).sum())
    ok = ok[has]
    if ok.empty:
        raise TripatrolError(f"no rows left: no cell that succeeded has a value of {' and '.join([y] + keys)}")

    params = parameter_columns(ok)
    rows = []
    for key, grp in ok.groupby(keys, sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        vary = _varying(grp, set(keys) | {"seed"}, params)
        if vary:
            where_pt = ", ".join(f"{k}={_fmt(v)}" for k, v in zip(keys, key))
            names = "; ".join(f"{p} ({', '.join(map(_fmt, v[:4]))}{', ...' if len(v) > 4 else ''})"
                              for p, v in vary.items())
            p0, v0 = next(iter(vary.items()))
            pick = next((v for v in v0 if v is not None), v0[0])
            raise TripatrolError(
                f"the point {where_pt} would average over rows that differ in {names}, not only in seed: "
                f"keep one value with --where {p0}={_fmt(pick)}, or put {p0} on --hue or --facet")
        s = seed_spread(grp[y].to_numpy())
        if spread == "std":
            lo, hi = s["mean"] - s["std"], s["mean"] + s["std"]
        else:
            lo, hi = s["min"], s["max"]
        rows.append(dict(zip(keys, key), mean=s["mean"], lo=lo, hi=hi, n=s["count"]))
    table = pd.DataFrame(rows)
    order = {c: {v: i for i, v in enumerate(_sort_key(table[c].unique()))} for c in keys}
    table = table.sort_values(keys, key=lambda col: col.map(order[col.name])).reset_index(drop=True)
    return table, failed, missing


def _numeric(col: pd.Series) -> bool:
    import pandas as pd
    return pd.api.types.is_numeric_dtype(col) and not pd.api.types.is_bool_dtype(col)


def _log_axis(xs: np.ndarray) -> bool:
    return bool(len(xs) and (xs > 0).all() and math.log10(xs.max() / xs.min()) >= LOG_DECADES)


def _check_out(out: str) -> str:
    ext = os.path.splitext(str(out))[1].lower().lstrip(".")
    if ext not in FORMATS:
        what = f".{ext}" if ext else "(no extension)"
        raise TripatrolError(f"cannot write {out}: unknown image format {what} (use .png, .svg or .pdf)")
    return ext


def plot(df: pd.DataFrame, x: str, y: str, hue: Optional[str] = None, facet: Optional[str] = None,
         out: Optional[str] = None, where=None, spread: str = "std", title: Optional[str] = None) -> Drawn:
    """Draw y against x (mean over seeds, error bars), a line per hue value
    and a subplot per facet value; write it to `out` (.png, .svg or .pdf)
    if given.  Bad columns, a non-numeric y, no rows left, or parameters
    varying within a point: TripatrolError, one line."""
    plt = pyplot()
    if out is not None:
        _check_out(out)
    table, failed, missing = points(df, x, y, hue, facet, where, spread)
    numeric_x = _numeric(table[x])
    xs_all = _sort_key(table[x].unique())
    pos = None if numeric_x else {v: i for i, v in enumerate(xs_all)}
    facets = _sort_key(table[facet].unique()) if facet else [None]
    hues = _sort_key(table[hue].unique()) if hue else [None]

    k = len(facets)
    ncols = math.ceil(math.sqrt(k))
    nrows = math.ceil(k / ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(4.6 * ncols + (1.6 if hue else 0.4), 3.4 * nrows + 0.7),
                             sharex=True, sharey=True, squeeze=False, layout="constrained")
    cells = list(grid.flat)
    for ax in cells[k:]:
        fig.delaxes(ax)
    axes = cells[:k]
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    # categorical x: the hues side by side around each category
    width = 0.5 / len(hues) if pos and len(hues) > 1 else 0.0
    for ax, fv in zip(axes, facets):
        sub = table[table[facet] == fv] if facet else table
        for i, hv in enumerate(hues):
            part = sub[sub[hue] == hv] if hue else sub
            if part.empty:
                continue
            m = part["mean"].to_numpy(float)
            err = np.vstack([m - part["lo"].to_numpy(float), part["hi"].to_numpy(float) - m])
            if numeric_x:
                xv = part[x].to_numpy(float)
            else:
                xv = np.asarray([pos[v] for v in part[x]], float) + (i - (len(hues) - 1) / 2) * width
            color = COLORS.get(hv, cycle[i % len(cycle)]) if hue == "policy" else cycle[i % len(cycle)]
            label = _fmt(hv) if hue else y
            ax.errorbar(xv, m, yerr=err, color=color, marker="o", ms=4, lw=1.2, capsize=3,
                        ls="-" if numeric_x else "none", label=label)
        if facet:
            ax.set_title(f"{facet} = {_fmt(fv)}", fontsize=10)
        ax.grid(True, color="0.9", lw=0.6)
    if numeric_x and _log_axis(np.asarray(xs_all, float)):
        axes[0].set_xscale("log")
        if len(xs_all) <= 12:  # ticks at the values swept, written plainly
            axes[0].set_xticks([float(v) for v in xs_all], [_fmt(v) for v in xs_all])
            axes[0].minorticks_off()
    if not numeric_x:
        axes[0].set_xticks(range(len(xs_all)), [_fmt(v) for v in xs_all])
    for j, ax in enumerate(axes):
        if j + ncols >= k:  # nothing below it: the bottom of its column
            ax.set_xlabel(x)
            ax.xaxis.set_tick_params(labelbottom=True)
    for r in range(nrows):
        grid[r][0].set_ylabel(y)

    n = table["n"]
    seeds = f"{n.min()}" if n.min() == n.max() else f"{n.min()} to {n.max()}"
    seeds += " seed" if seeds == "1" else " seeds"
    left = [f"{failed} failed cell{'s' if failed != 1 else ''} left out" if failed else "",
            f"{missing} without a value of {'/'.join(c for c in (y, x, hue, facet) if c)} left out"
            if missing else ""]
    caption = f"{SPREADS[spread]} ({seeds} per point)" + "".join(f"; {w}" for w in left if w)
    head = title or f"{y} by {x}" + (f", per {hue}" if hue else "") + (f", one panel per {facet}" if facet else "")
    fig.suptitle(f"{head}\n{caption}", fontsize=10)
    if hue:
        handles, labels = axes[0].get_legend_handles_labels()
        seen = dict(zip(labels, handles))
        for ax in axes[1:]:  # a hue value may be missing from the first panel
            for h, lab in zip(*ax.get_legend_handles_labels()):
                seen.setdefault(lab, h)
        fig.legend([seen[_fmt(h)] for h in hues if _fmt(h) in seen], [_fmt(h) for h in hues if _fmt(h) in seen],
                   title=hue, fontsize=8, title_fontsize=9, loc="outside right upper")
    drawn = Drawn(figure=fig, axes=axes, points=table, failed=failed, missing=missing, caption=caption)
    if out is None:
        plt.close(fig)  # pyplot lets go of it; the figure stays whole for the caller
        return drawn
    _save(fig, out)
    return drawn
