"""A sweep's SPEC: a TOML file of axes -> the validated grid of cells.

Each key is an axis: a list is its values, a scalar one value; the grid is
the product of the axes (``seeds = N`` means seeds 0..N-1).  ``mode`` may
itself be an axis: kernel cells take the common axes and ``steps``,
emulated cells the common axes and the emulator's.  A cell is a dict with
every parameter column of the results (None where it does not apply) and
its id, ``cell``.

Every value goes through the parser `tripatrol sim` uses for it
(tripatrol.argtypes), and every cell through the checks the run itself makes
(sim.kernel.check_run and check_budget, the emulator's budget and events),
so a bad spec fails before any run starts, in one line that names the key
or the cell.  The grid's size is counted from the axes' lengths before any
value is parsed or any cell made, and a grid of more than MAX_CELLS cells
is refused: the grid is held in memory (a dict per cell) and its table
written whole.
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
from dataclasses import dataclass

from .. import argtypes
from ..errors import TripatrolError
from ..experiments.runs import load_env
from ..policies import policy_id
from ..sim import emulator
from ..sim.kernel import check_budget, check_run
from .results import PARAMETERS

MODES = ("kernel", "emulate")
#: keys every mode takes; the axes of one mode only
COMMON = ("env", "policy", "robots", "window", "seeds")
KERNEL_ONLY = ("steps",)
EMULATE_ONLY = ("rounds", "move_rounds", "speed", "loss", "burst", "async", "add")
KEYS = ("mode",) + COMMON + KERNEL_ONLY + EMULATE_ONLY
#: emulator defaults (a cell without loss is lossless, ...)
EMULATE_DEFAULTS = {"loss": 0.0, "async": False}
#: the most cells a sweep may have (its grid and its table are held in
#: memory, a kilobyte or two a cell); split a larger one into several specs
MAX_CELLS = 100_000


@dataclass
class Sweep:
    path: str
    cells: list  # dicts: PARAMETERS + "cell", in grid order

    @property
    def ids(self) -> list:
        return [c["cell"] for c in self.cells]


def load(path: str) -> Sweep:
    """Read and validate a SPEC file."""
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        raise TripatrolError(f"cannot read the sweep spec {path}: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise TripatrolError(f"{path}: not TOML: {e}") from None
    return Sweep(path, grid(data, path))


def cell_id(params: dict) -> str:
    """A cell's stable id: a hash of its parameters that are set (so a
    parameter added to the format later leaves old ids alone)."""
    text = json.dumps({k: v for k, v in params.items() if v is not None and k != "cell"},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def describe(params: dict) -> str:
    """'mode=kernel env=paper193 policy=lrv-v robots=3 ...': a cell in a line."""
    return " ".join(f"{k}={_text(params[k])}" for k in PARAMETERS if params.get(k) is not None)


def _text(v) -> str:
    return str(v).lower() if isinstance(v, bool) else str(v)


# --- values ---------------------------------------------------------------------------

def _arg(parse, key: str, value):
    """Run a tripatrol.argtypes parser on a TOML value; its complaint names the key."""
    try:
        return parse(str(value))
    except argparse.ArgumentTypeError as e:
        raise TripatrolError(f"{key} = {_toml(value)}: {e}") from None


def _toml(value) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    return _text(value)


def _string(key: str, value) -> str:
    if not isinstance(value, str):
        raise TripatrolError(f"{key} = {_toml(value)}: give a string (in quotes)")
    return value


def _number(parse):
    def check(key: str, value):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TripatrolError(f"{key} = {_toml(value)}: give a number")
        return _arg(parse, key, value)
    return check


def _integer(parse):
    def check(key: str, value):
        if isinstance(value, bool) or not isinstance(value, int):
            raise TripatrolError(f"{key} = {_toml(value)}: give an integer")
        return _arg(parse, key, value)
    return check


def _mode(key: str, value) -> str:
    if value not in MODES:
        raise TripatrolError(f"{key} = {_toml(value)}: choose from {', '.join(MODES)}")
    return value


def _policy(key: str, value) -> str:
    try:
        policy_id(_string(key, value))
    except TripatrolError as e:
        raise TripatrolError(f"{key} = {_toml(value)}: {e}") from None
    return value


def _window(key: str, value) -> str:
    text = _string(key, value)
    if text != "half":
        a, b = _arg(argtypes.window, key, text)
        text = f"{a}:{b}"
    return text


def _burst(key: str, value) -> str:
    return ":".join(repr(x) for x in _arg(argtypes.burst, key, _string(key, value)))


def _add(key: str, value) -> str:
    parts = [p for p in _string(key, value).split(",") if p.strip()]
    if not parts:
        raise TripatrolError(f"{key} = {_toml(value)}: give ROUND:COUNT[,ROUND:COUNT...]")
    return ",".join("%d:%d" % _arg(argtypes.add_event, key, p.strip()) for p in parts)


def _bool(key: str, value) -> bool:
    if not isinstance(value, bool):
        raise TripatrolError(f"{key} = {_toml(value)}: give true or false")
    return value


def _parsers() -> dict:
    return {"mode": _mode, "env": _string, "policy": _policy, "robots": _integer(argtypes.positive_int),
            "steps": _integer(argtypes.positive_int), "rounds": _integer(argtypes.positive_int),
            "window": _window, "seed": _integer(argtypes.seed), "move_rounds": _integer(emulator.move_rounds),
            "speed": _number(argtypes.positive_float), "loss": _number(argtypes.probability),
            "burst": _burst, "async": _bool, "add": _add}


def _axis(key: str, raw, parse) -> list:
    """The values of one axis, parsed; duplicates refused (they would be
    the same cell twice)."""
    if key == "seeds":
        key = "seed"
        if isinstance(raw, int) and not isinstance(raw, bool):
            if raw < 1:
                raise TripatrolError(f"seeds = {raw}: give a number of seeds >= 1 (seeds 0..N-1) "
                                     "or a list of seeds")
            return list(range(raw))
        if not isinstance(raw, list):
            raise TripatrolError(f"seeds = {_toml(raw)}: give a number of seeds or a list of seeds")
    values = raw if isinstance(raw, list) else [raw]
    if not values:
        raise TripatrolError(f"{key}: the list is empty (give at least one value)")
    out, seen = [], set()
    for v in values:
        if isinstance(v, (list, dict)):
            raise TripatrolError(f"{key}: give a value or a list of values, not "
                                 f"{'a table' if isinstance(v, dict) else 'a list of lists'}")
        p = parse(key, v)
        if p in seen:
            raise TripatrolError(f"{key}: {_toml(v)} is given twice")
        seen.add(p)
        out.append(p)
    return out


def _length(key: str, raw) -> int:
    """The number of values of an axis, from the TOML value alone (seeds = N
    is N values): what the grid's size is counted from."""
    if key == "seeds" and isinstance(raw, int) and not isinstance(raw, bool):
        return max(raw, 0)
    return len(raw) if isinstance(raw, list) else 1


def count(data: dict) -> int:
    """The cells the grid of a parsed TOML document has, counted from its
    axes' lengths alone (no value parsed, no cell made): per mode, the
    product of the lengths of the axes that mode takes."""
    modes = data.get("mode", ["kernel"])
    modes = modes if isinstance(modes, list) else [modes]
    total = 0
    for mode in modes:
        own = KERNEL_ONLY if mode == "kernel" else EMULATE_ONLY if mode == "emulate" else ()
        n = 1
        for k, v in data.items():
            if k in COMMON or k in own:
                n *= _length(k, v)
        total += n
    return total


def _check_count(data: dict) -> None:
    n = count(data)
    if n > MAX_CELLS:
        sizes = " x ".join(f"{k} {_length(k, v):,}" for k, v in data.items() if _length(k, v) > 1)
        raise TripatrolError(f"the grid has {n:,} cells ({sizes}); a sweep has at most {MAX_CELLS:,}: "
                             "split it into several specs (or fewer values per axis)")


# --- the grid -------------------------------------------------------------------------

def grid(data: dict, name: str = "spec") -> list[dict]:
    """The cells of a parsed TOML document, validated, in grid order."""
    try:
        return _grid(data)
    except TripatrolError as e:
        raise TripatrolError(f"{name}: {e}") from None


def _grid(data: dict) -> list[dict]:
    for k, v in data.items():
        if k not in KEYS:
            hint = (" (the axis is seeds: a number or a list)" if k == "seed" else
                    " (a table: every key of a spec is at its top level)" if isinstance(v, dict) else "")
            raise TripatrolError(f"unknown key {k!r}{hint}; the keys are {', '.join(KEYS)}")
    _check_count(data)  # before any value is parsed or any cell made
    parsers = _parsers()
    axes = {k: _axis(k, v, parsers["seed" if k == "seeds" else k]) for k, v in data.items()}
    if "seed" in axes:
        axes["seeds"] = axes.pop("seed")
    modes = axes.get("mode", ["kernel"])
    for k in ("env", "policy", "robots"):
        if k not in axes:
            raise TripatrolError(f"{k}: missing (every sweep names its {k})")
    if "kernel" not in modes:
        for k in KERNEL_ONLY:
            if k in axes:
                raise TripatrolError(f"{k}: is for mode = \"kernel\" (the emulator counts rounds: give rounds)")
    if "emulate" not in modes:
        for k in EMULATE_ONLY:
            if k in axes:
                raise TripatrolError(f"{k}: is for mode = \"emulate\" (this sweep's mode is kernel"
                                     + ("; the kernel counts steps: give steps)" if k == "rounds" else ")"))
    if "kernel" in modes and "steps" not in axes:
        raise TripatrolError("steps: missing (kernel cells run steps = N)")
    if "emulate" in modes and "rounds" not in axes:
        raise TripatrolError("rounds: missing (emulated cells run rounds = N)")
    if "move_rounds" in axes and "speed" in axes:
        raise TripatrolError("move_rounds and speed: give one (a move's time in rounds, or a speed)")

    cells = []
    for mode in modes:
        own = KERNEL_ONLY if mode == "kernel" else EMULATE_ONLY
        # in the columns' order, the seed innermost (a cell's repeats side by side)
        keys = [k for k in PARAMETERS if (k in own or k in COMMON) and k != "seed"] + ["seed"]
        values = [axes.get("seeds", [0]) if k == "seed" else axes.get(k, [None]) for k in keys]
        for combo in itertools.product(*values):
            params = dict.fromkeys(PARAMETERS)
            params.update(zip(keys, combo))
            params["mode"] = mode
            cells.append(params)
    checked: dict = {}
    for params in cells:
        _check_cell(params, checked)
        params["cell"] = cell_id(params)
    return cells


def _check_cell(params: dict, checked: dict) -> None:
    """Fill a cell's defaults, resolve its window, and make the checks its
    run would make (memoised on what they depend on)."""
    emulate = params["mode"] == "emulate"
    if emulate:
        for k, v in EMULATE_DEFAULTS.items():
            if params[k] is None:
                params[k] = v
        if params["move_rounds"] is None and params["speed"] is None:
            params["speed"] = emulator.DEFAULT_SPEED
    length = params["rounds"] if emulate else params["steps"]
    w = params["window"]
    a, b = (0, length) if w is None else (length // 2, length) if w == "half" else map(int, w.split(":"))
    params["window"] = f"{a}:{b}"
    key = tuple(params[k] for k in ("mode", "env", "robots", "steps", "rounds", "window", "move_rounds",
                                    "speed", "async", "add"))
    if key in checked:
        if checked[key]:
            raise TripatrolError(checked[key])
        return
    try:
        _check_run(params, (a, b), length)
        checked[key] = None
    except TripatrolError as e:
        checked[key] = f"cell {describe(params)}: {e}"
        raise TripatrolError(checked[key]) from None


def _check_run(params: dict, window: tuple, length: int) -> None:
    try:
        env = load_env(params["env"])
    except TripatrolError as e:
        raise TripatrolError(f"env = {_toml(params['env'])}: {e}") from None
    kernel = params["mode"] == "kernel"
    if kernel:
        env.graph.require_connected()
    check_run(env.n, None, params["robots"], length, window, thing="vertex" if kernel else "triangle",
              unit="steps" if kernel else "rounds")
    if kernel:
        check_budget(length, params["robots"])
    a, b = window
    if a == b:  # (as `tripatrol sim` refuses it)
        raise TripatrolError(f"window {a}:{b} is empty: measure over (A, B] with A < B")
    if kernel:
        return
    mesh = getattr(env, "has_mesh", False)
    if mesh:
        env.graph.require_connected(f"{env.name or 'the environment'}: the dual graph of its triangles")
    add = add_events(params["add"])
    n_map = len(env.points) if getattr(env, "points", None) is not None else 0
    emulator._events(length, params["robots"], n_map, add, ())
    patrollers = params["robots"] + sum(c for _, c in add)
    if patrollers > env.n:
        raise TripatrolError(f"{patrollers} patrollers (with add) for {env.n} triangles: at most one "
                             f"patroller per triangle ({env.n})")
    if mesh:
        emulator._check_budget(env, length, patrollers, emulator.ASYNC_SLOTS if params["async"] else 1,
                               params["move_rounds"], params["speed"])


def add_events(text) -> list[tuple[int, int]]:
    """'R:C,R:C' (a cell's add) -> [(round, count), ...]."""
    if not text:
        return []
    return [tuple(int(x) for x in part.split(":")) for part in text.split(",")]
