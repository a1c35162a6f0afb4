"""The one way tripatrol farms out work: in this process, on worker
processes of this machine (without dask), on a dask LocalCluster, or on a
dask scheduler already running at tcp://HOST:PORT.

A task is a top-level function and its arguments (picklable; a worker
imports the function by name, so every worker needs the same tripatrol),
a key, an estimate of its cost (the costliest start first, so that no
long task is left to run alone at the end) and a label for progress.
``open_pool(scheduler)`` gives a Pool whose ``run(tasks)`` yields each
task's Outcome as it finishes; a task that raised (or whose worker died)
is an Outcome with its error, and the caller decides what that means.
``Scheduler("processes", N)``, which no --scheduler text names, is the
plain process pool that a command of a few seconds uses by default
(`tripatrol replay DIR`), where a LocalCluster's start-up would be most
of its time.

Only a window of tasks is handed to dask at a time (a few per worker
thread), so a grid of any size costs the scheduler little and a stopped
run leaves little behind.  A dask task costs milliseconds of its own:
callers with many small tasks batch them (sweep/cell.py run_grid).

A LocalCluster's workers are started the multiprocessing "spawn" way, so
a script that opens a local pool needs the ``if __name__ == "__main__":``
guard (the `tripatrol` command has it).
"""
from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Optional

from . import __version__
from .errors import TripatrolError

#: seconds to wait for a dask scheduler at tcp://HOST:PORT before giving up
CONNECT_SECONDS = 5.0
#: seconds a closed LocalCluster's worker processes get to end
REAP_SECONDS = 10.0
#: tasks handed to dask per worker thread, ahead of those running
AHEAD = 2
#: a LocalCluster has at most this many worker processes per CPU (a cell
#: is CPU-bound: more buy nothing but memory and open files)
WORKERS_PER_CPU = 4
#: open files a local worker process costs this one (its nanny's pipes,
#: the scheduler's and client's connections), with room for the rest
FILES_PER_WORKER, FILES_KEPT = 16, 256
SCHEDULERS = "serial, local, local:N or tcp://HOST:PORT"


@dataclass
class Task:
    key: Any
    fn: Callable
    args: tuple
    cost: float = 1.0
    label: str = ""


@dataclass
class Outcome:
    task: Task
    value: Any = None
    seconds: float = 0.0  # what the task took, measured where it ran
    error: Optional[BaseException] = None  # the task raised, or its worker died

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class Scheduler:
    kind: str  # "serial", "processes", "local" or "tcp"
    workers: Optional[int] = None  # processes, local: worker processes
    address: Optional[str] = None  # tcp://HOST:PORT

    def __str__(self) -> str:
        if self.kind in ("local", "processes"):
            return f"{self.kind}:{self.workers}"
        return self.address if self.kind == "tcp" else self.kind


def default_workers() -> int:
    """The CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def max_workers() -> tuple[int, str]:
    """The most local workers this machine takes, and why: WORKERS_PER_CPU
    per CPU this process may run on, and what the open-files limit leaves."""
    cpus = default_workers()
    most, why = WORKERS_PER_CPU * cpus, f"{WORKERS_PER_CPU} per CPU of {cpus}"
    try:
        import resource
        soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
    except (ImportError, OSError, ValueError):  # pragma: no cover - not POSIX
        soft = -1
    if soft > 0:
        files = max(1, (soft - FILES_KEPT) // FILES_PER_WORKER)
        if files < most:
            most, why = files, f"the open-files limit {soft} (ulimit -n) leaves room for {files}"
    return most, why


def parse_scheduler(text: str) -> Scheduler:
    """'serial', 'local' (a worker per CPU), 'local:N' (N at most
    max_workers()) or 'tcp://HOST:PORT'."""
    t = str(text).strip()
    if t == "serial":
        return Scheduler("serial")
    if t == "local":
        return Scheduler("local", default_workers())
    if t.startswith("local:"):
        n = t[len("local:"):]
        if not n.isdigit() or int(n) < 1:
            raise TripatrolError(f"{text!r}: local:N needs a number of workers N >= 1 "
                                 "(serial runs everything in this process)")
        most, why = max_workers()
        if int(n) > most:
            raise TripatrolError(f"{text!r}: at most local:{most} on this machine ({why}); a cluster "
                                 "of more machines is a tcp:// scheduler")
        return Scheduler("local", int(n))
    if t.startswith("tcp://"):
        host, sep, port = t[len("tcp://"):].rpartition(":")
        if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
            raise TripatrolError(f"{text!r}: give the scheduler's address as tcp://HOST:PORT")
        return Scheduler("tcp", address=t)
    raise TripatrolError(f"{text!r} is not a scheduler: give {SCHEDULERS}")


def _call(fn, args):
    """The task's result and the seconds it took (measured where it ran)."""
    t0 = time.monotonic()
    out = fn(*args)
    return out, time.monotonic() - t0


def _version() -> str:
    return __version__


class SerialPool:
    """Every task in this process, one after the other (no dask)."""
    workers = 1

    def __init__(self) -> None:
        self.running = 0

    def run(self, tasks: list[Task]) -> Iterator[Outcome]:
        for t in sorted(tasks, key=lambda t: -t.cost):
            self.running = 1
            try:
                out = Outcome(t, *_call(t.fn, t.args))
            except Exception as e:
                out = Outcome(t, error=e)
            self.running = 0
            yield out


def _ignore_sigint() -> None:
    """(A worker process's start) Ctrl-C stops the run in the process
    that started it; its workers ignore it rather than each printing a
    KeyboardInterrupt traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class ProcessPool:
    """Tasks on worker processes of this machine, without dask: for a
    command whose whole work takes seconds (a LocalCluster takes about a
    second to start; a forked worker starts with what this process has
    imported, in milliseconds).  Workers are forked where the platform
    can, started fresh ("spawn") elsewhere."""

    def __init__(self, workers: int) -> None:
        self.workers = max(1, int(workers))
        self.running = 0

    def run(self, tasks: list[Task]) -> Iterator[Outcome]:
        order = sorted(tasks, key=lambda t: -t.cost)
        if not order:
            return
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        ex = ProcessPoolExecutor(min(self.workers, len(order)), mp_context=multiprocessing.get_context(method),
                                 initializer=_ignore_sigint)
        try:
            pending = {ex.submit(_call, t.fn, t.args): t for t in order}
            self.running = min(len(pending), self.workers)
            for f in as_completed(pending):
                t = pending.pop(f)
                try:
                    out = Outcome(t, *f.result())
                except Exception as e:  # the task raised, or its worker died (BrokenProcessPool)
                    out = Outcome(t, error=e)
                self.running = min(len(pending), self.workers)
                yield out
        finally:
            ex.shutdown(wait=True, cancel_futures=True)
            self.running = 0


class DaskPool:
    """Tasks on a dask.distributed client's workers."""

    def __init__(self, client) -> None:
        self.client = client
        self.running = 0
        self.workers = len(client.nthreads())  # connected now (a cluster may grow later)

    def _threads(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def run(self, tasks: list[Task]) -> Iterator[Outcome]:
        from distributed import as_completed
        order = sorted(tasks, key=lambda t: -t.cost)
        client, pending = self.client, {}
        done = as_completed()
        threads, checked = self._threads(), time.monotonic()
        todo = iter(enumerate(order))

        def submit(count: int) -> None:
            for _ in range(count):
                i, t = next(todo, (None, None))
                if t is None:
                    return
                # higher priority first: the costliest of those handed out
                f = client.submit(_call, t.fn, t.args, pure=False, priority=len(order) - i)
                pending[f] = t
                done.add(f)

        submit(threads * (AHEAD + 1))
        try:
            for f in done:
                t = pending.pop(f)
                if f.status == "finished":
                    value, took = f.result()
                    out = Outcome(t, value, took)
                else:
                    try:
                        out = Outcome(t, error=f.exception())
                    except Exception as e:  # cancelled: the scheduler lost it
                        out = Outcome(t, error=e)
                f.release()
                if time.monotonic() - checked > 2.0:  # workers come and go (adaptive clusters)
                    threads, checked = self._threads(), time.monotonic()
                submit(max(0, threads * (AHEAD + 1) - len(pending)))
                self.running = min(len(pending), threads)
                yield out
        finally:
            if sys.exc_info()[0] is not None or pending:
                # stopped early (Ctrl-C, a caller that gave up): what dask
                # says about the tasks cancelled now is noise
                _silence()
            if pending:
                client.cancel(list(pending))
            self.running = 0


def _silence() -> None:
    """Not even dask's errors: for a pool being torn down early, where
    "Couldn't gather keys" of a cancelled task is no news."""
    logging.getLogger("distributed").setLevel(logging.CRITICAL + 1)


def _reap() -> None:
    """Wait for this process's worker processes, so that none is left
    <defunct> once the pool is closed: a LocalCluster's nannies collect an
    ended worker only when their event loop comes to it, and its close may
    return before.  (Ending them here first does not help: the nannies
    start new ones.)"""
    children = multiprocessing.active_children()  # (joins those that ended)
    deadline = time.monotonic() + REAP_SECONDS
    for p in children:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()
            p.join(1.0)


def _quiet() -> None:
    """No dashboard and only dask's errors on stderr, here and in the
    worker processes (which read the environment when they import dask)."""
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "error")
    logging.getLogger("distributed").setLevel(logging.ERROR)


@contextlib.contextmanager
def _workers_ignore_sigint():
    """Ctrl-C reaches the whole process group: the worker processes, started
    meanwhile, inherit SIGINT ignored (through exec, and Python keeps it so),
    and only this process stops the sweep, instead of each worker printing
    a KeyboardInterrupt traceback."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


@contextlib.contextmanager
def open_pool(scheduler) -> Iterator:
    """A SerialPool or a DaskPool for `scheduler` (a Scheduler or its text),
    closed (with its LocalCluster) at the end."""
    s = parse_scheduler(scheduler) if isinstance(scheduler, str) else scheduler
    if s.kind == "serial":
        yield SerialPool()
        return
    if s.kind == "processes":
        yield ProcessPool(s.workers or default_workers())
        return
    _quiet()
    from distributed import Client, LocalCluster
    cluster = None
    if s.kind == "local":
        # no dashboard; the scheduler's HTTP routes (health, metrics) on a
        # free local port, not on 8787, which another cluster may hold
        with _workers_ignore_sigint():
            cluster = LocalCluster(n_workers=s.workers, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None, memory_limit=0,
                                   scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
        client = Client(cluster)
    else:
        try:
            client = Client(s.address, timeout=CONNECT_SECONDS)
        except (OSError, TimeoutError) as e:
            raise TripatrolError(f"cannot reach the dask scheduler at {s.address} within "
                                 f"{CONNECT_SECONDS:g} s ({_one_line(e)})") from None
    try:
        if s.kind == "tcp":
            _check_workers(client, s.address)
        yield DaskPool(client)
    except BaseException:
        _silence()  # an interrupted or failed run: dask's shutdown chatter is not the news
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
            _reap()


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


def _check_workers(client, address: str) -> None:
    """Workers of another tripatrol would compute other numbers: refuse them."""
    try:
        versions = client.run(_version)
    except Exception as e:
        raise TripatrolError(f"the workers of {address} cannot import tripatrol "
                             f"({type(e).__name__}: {_one_line(e)})") from None
    other = sorted({v for v in versions.values() if v != __version__})
    if other:
        raise TripatrolError(f"the workers of {address} run tripatrol {', '.join(other)}, "
                             f"this is {__version__}: install the same version on every worker")


def run_tasks(pool, tasks: list[Task], progress=None) -> dict:
    """Every task on `pool`; {key: value}.  The first task that raised
    raises here (the others are cancelled)."""
    out = {}
    for o in pool.run(tasks):
        if o.error is not None:
            raise o.error
        out[o.task.key] = o.value
        if progress is not None:
            progress.step(o.task.label, o.seconds)
    return out
