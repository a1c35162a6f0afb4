"""Pictures of a run on the floor (run_emulated(physics=...)).

``draw_paths`` draws the patrollers' driven paths over the triangulation
(a colour each, a dot where each started, a ring where it ended);
``animate`` shows the patrol over time: each triangle coloured by its
idleness (rounds since its last visit), the patrollers as r-one-sized discs
with a short trail, written with matplotlib's animation writers (Pillow for
.gif, ffmpeg for .mp4 where it is installed).  Both read the bodies'
samples, so the run must sample them (PhysicsConfig(path_every=...)).
"""
from __future__ import annotations

import os

import numpy as np

from ..env import mesh
from ..env.draw import _check_path, _save
from ..errors import TripatrolError
from ..figures import pyplot
from ..outputs import check

ANIMATIONS = (".gif", ".mp4")
#: the most frames an animation holds (one every few rounds beyond)
MAX_FRAMES = 300
BODY_RADIUS_M = 0.05
TRAIL_ROUNDS = 6


def check_outputs(paths: str | None, animation: str | None, force: bool = False) -> None:
    """Refuse unwritable picture names (and, unless `force`, files that
    exist) before the run, not after it."""
    if paths:
        _check_path(paths, force=force)
    if animation:
        _check_animation(animation, force)


def _samples(res):
    ph = res.physics
    if ph is None:
        raise TripatrolError("pictures of the driven paths need a run with --physics")
    if not len(ph.samples):
        raise TripatrolError("this run sampled no bodies (PhysicsConfig(path_every=...))")
    return ph


def _triangulation(ax, env, colour="0.55", width=0.6):
    from matplotlib.collections import LineCollection
    pts, tri = np.asarray(env.points), np.asarray(env.triangles)
    keys = mesh.primal_edges(tri, len(pts))
    a, b = keys // len(pts), keys % len(pts)
    ax.add_collection(LineCollection(np.stack([pts[a], pts[b]], axis=1), colors=colour, linewidths=width,
                                     zorder=2))
    ax.scatter(pts[:, 0], pts[:, 1], s=10, c="black", zorder=4)


def draw_paths(env, res, path: str, dpi: int = 150) -> None:
    """The driven paths of every patroller over the triangulation."""
    plt = pyplot()
    _check_path(path, dpi)
    ph = _samples(res)
    s = ph.samples
    fig, ax = plt.subplots(figsize=(8, 8))
    ax.set_aspect("equal")
    ax.axis("off")
    _triangulation(ax, env)
    cmap = plt.get_cmap("tab10")
    for p in np.unique(s["patroller"]).tolist():
        q = s[s["patroller"] == p]
        c = cmap(p % 10)
        ax.plot(q["x"], q["y"], "-", color=c, lw=0.9, alpha=0.85, zorder=5, label=f"patroller {p}")
        ax.plot(q["x"][:1], q["y"][:1], "o", color=c, ms=6, zorder=6)
        ax.plot(q["x"][-1:], q["y"][-1:], "o", mfc="none", mec=c, ms=9, mew=1.5, zorder=6)
    ax.autoscale_view()
    summ = ph.summary()
    d = summ["duration_rounds"]
    pace = f", {d['mean']:.1f} rounds a move" if d else ""
    ax.set_title(f"{env.name}: {res.policy}, {res.robots} patroller(s), {res.rounds} rounds, "
                 f"{summ['moves']} moves driven{pace}", fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=4, fontsize=8, frameon=False)
    _save(fig, path, dpi)


def _check_animation(path: str, force: bool = True) -> str:
    if os.path.isdir(path):
        raise TripatrolError(f"{path}: is a directory; give an animation file name (NAME.gif or NAME.mp4)")
    parent = os.path.dirname(os.path.abspath(str(path)))
    if not os.path.isdir(parent):
        raise TripatrolError(f"cannot write {path}: no such directory {parent}")
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in ANIMATIONS:
        raise TripatrolError(f"{path}: unknown animation format {ext or '(none)'!r} (use .gif, or .mp4 "
                             "where ffmpeg is installed)")
    from matplotlib import animation
    if ext == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise TripatrolError(f"{path}: writing .mp4 needs ffmpeg, which is not installed (use .gif)")
    check(path, force)
    return ext


def idleness_at(arrivals: np.ndarray, n: int, times: np.ndarray) -> np.ndarray:
    """Rounds since each triangle's last visit at each of `times` (rounds),
    counted from round 0 for a triangle not yet visited: (len(times), n)."""
    arr = arrivals[np.argsort(arrivals[:, 0], kind="stable")]
    last = np.zeros(n)
    out = np.empty((len(times), n))
    k = 0
    for i, t in enumerate(np.asarray(times, dtype=np.float64)):
        while k < len(arr) and arr[k, 0] <= t:
            last[int(arr[k, 2])] = arr[k, 0]
            k += 1
        out[i] = t - last
    return out


def animate(env, res, path: str, fps: int = 10, dpi: int = 100) -> int:
    """The patrol over time, coloured by idleness.  Returns the frames written."""
    plt = pyplot()
    from matplotlib import animation
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    ext = _check_animation(path)
    ph = _samples(res)
    s = ph.samples
    t = ph.rounds(s["slot"])
    keep = t >= 0
    s, t = s[keep], t[keep]
    pats = np.unique(s["patroller"]).tolist()
    step = max(1, int(np.ceil((res.rounds + 1) / MAX_FRAMES)))
    times = np.arange(0, res.rounds + 1, step, dtype=np.float64)
    idle = idleness_at(res.arrivals, env.n, times)
    pts, tri = np.asarray(env.points), np.asarray(env.triangles)

    # the floor fills the frame; the colour scale below it, the title above
    span = np.ptp(pts, axis=0)
    aspect = float(span[1] / span[0]) if span[0] > 0 else 1.0
    width = 7.0
    fig = plt.figure(figsize=(width, min(max(width * aspect, 2.5), 9.0) + 1.4))
    ax = fig.add_axes([0.02, 0.16, 0.96, 0.76])
    cax = fig.add_axes([0.2, 0.07, 0.6, 0.025])
    ax.set_aspect("equal")
    ax.axis("off")
    vmax = max(float(idle.max()), 1.0)
    tpc = ax.tripcolor(pts[:, 0], pts[:, 1], tri, facecolors=idle[0], cmap="YlOrRd", vmin=0, vmax=vmax,
                       edgecolors="none", zorder=1)
    fig.colorbar(tpc, cax=cax, orientation="horizontal", label="idleness (rounds since the last visit)")
    _triangulation(ax, env, colour="0.35", width=0.5)
    cmap = plt.get_cmap("tab10")
    # true to size where that can be seen, else as large as can be
    radius = max(BODY_RADIUS_M, 0.012 * float(span.max()))
    bodies = PatchCollection([Circle((0, 0), radius) for _ in pats], zorder=6,
                             facecolors=[cmap(p % 10) for p in pats], edgecolors="black", linewidths=0.8)
    ax.add_collection(bodies)
    trails = [ax.plot([], [], "-", color=cmap(p % 10), lw=1.2, zorder=5)[0] for p in pats]
    title = fig.suptitle("", fontsize=10, y=0.975)
    ax.autoscale_view()
    per = {p: (t[s["patroller"] == p], s[s["patroller"] == p]) for p in pats}

    def frame(i):
        now = times[i]
        tpc.set_array(idle[i])
        centres = []
        for k, p in enumerate(pats):
            tt, q = per[p]
            j = int(np.searchsorted(tt, now, side="right")) - 1
            if j < 0:
                centres.append((np.nan, np.nan))
                trails[k].set_data([], [])
                continue
            lo = int(np.searchsorted(tt, now - TRAIL_ROUNDS, side="left"))
            trails[k].set_data(q["x"][lo:j + 1], q["y"][lo:j + 1])
            centres.append((q["x"][j], q["y"][j]))
        bodies.set_paths([Circle(c, radius) for c in centres])
        title.set_text(f"{env.name}, {res.policy}: round {int(now)} ({now * 0.5:.0f} s), "
                       f"worst idleness {idle[i].max():.0f} rounds")
        return [tpc, bodies, title, *trails]

    anim = animation.FuncAnimation(fig, frame, frames=len(times), blit=False)
    writer = animation.PillowWriter(fps=fps) if ext == ".gif" else animation.FFMpegWriter(fps=fps)
    try:
        anim.save(path, writer=writer, dpi=dpi)
    except OSError as e:
        raise TripatrolError(f"cannot write {path}: {e.strerror or e}") from None
    finally:
        plt.close(fig)
    return len(times)
