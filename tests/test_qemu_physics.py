"""Motion in the world with the real robot image: a QEMU patroller on the
floor (run_emulated(physics=..., qemu=...)).  Its navigation runs in the
image, fed over the tether what the world's copy of it is fed (each IR
frame, each motor period); the world drives the body with its copy, and
every command of the image's must be the world's (the run stops at the
first that differs), as every round's bytes must be its twin's.

- one patroller on hardware16 and paper193, lossless and synchronous:
  every motor period's command identical, every round identical, the
  arrivals those of the all-emulated run (and the kernel's trajectory);
- unsynchronised rounds, loss and the floor's faults (bumps, silent
  corners): still identical, moves given up included;
- a navigation of the image that differs is caught at the motor period.
"""
import numpy as np
import pytest

from helpers.qemu_needs import needs_qemu
from tripatrol.env import build
from tripatrol.errors import TripatrolError
from tripatrol.sim import run_graph
from tripatrol.sim.emulator import run_emulated
from tripatrol.sim.physics import PhysicsConfig

pytestmark = needs_qemu("QEMU on the floor")


@pytest.mark.parametrize("env_name,rounds", [("hardware16", 300), ("paper193", 400)])
def test_a_qemu_patroller_drives_as_the_emulated_one(image, env_name, rounds):
    env = build(env_name)
    start = env.start[0] if env.start else 0
    owner = int(env.owners[start])
    res = run_emulated(env, "lfv-e", starts=[start], rounds=rounds, physics=True, qemu=["p0", owner],
                       qemu_image=image)
    q = {v["label"]: v for v in res.qemu.values()}
    pat = next(v for k, v in q.items() if "patroller" in k)
    assert pat["rounds"] >= rounds and pat["drives"] >= rounds * 31
    emulated = run_emulated(env, "lfv-e", starts=[start], rounds=rounds, physics=True)
    assert np.array_equal(res.arrivals, emulated.arrivals)
    assert np.array_equal(res.physics.moves, emulated.physics.moves)
    seq = [t for _, t in res.trajectories()[0]]
    assert len(seq) > 15
    assert seq == run_graph(env.graph, "lfv-e", [start], len(seq) - 1, trace=True).trace[:, 0].tolist()


def test_faults_and_unsynchronised_rounds_too(image):
    env = build("hardware16")
    kw = dict(robots=2, rounds=300, loss=0.1, async_rounds=True,
              physics=PhysicsConfig(p_bump=0.1, p_lose=0.1, nav={"max_rounds": 12}))
    res = run_emulated(env, "lrv-e", qemu=["p0", "p1"], qemu_image=image, **kw)
    emulated = run_emulated(env, "lrv-e", **kw)
    assert np.array_equal(res.arrivals, emulated.arrivals)
    ended = res.physics.summary()["ended"]
    assert ended["there"] > 10 and ended["gave_up"] > 0
    assert all(v["drives"] > 0 for v in res.qemu.values())


def test_a_divergent_navigation_is_caught_at_the_motor_period(image, monkeypatch):
    """The image's navigation told another cruise speed than the world's
    copy has: the first command that differs stops the run there."""
    from tripatrol.sim import qemu as qemu_mod
    real = qemu_mod.QemuRobot.deploy_call

    def lying(self, name, values, when):
        if name == "nav":
            values = dict(values, cruise_mms=120)
        return real(self, name, values, when)
    monkeypatch.setattr(qemu_mod.QemuRobot, "deploy_call", lying)
    env = build("hardware16")
    with pytest.raises(TripatrolError, match=r"navigation diverged from the world's in round \d+ "
                                             r"\(a motor period\): it commands tv -?\d+ mm/s"):
        run_emulated(env, "lfv-e", starts=[0], rounds=60, physics=True, qemu=["p0"], qemu_image=image)
