"""What `tripatrol experiment paper` runs: every count, length and constant.

The full plan is the paper's experiment at the paper's scale where the
paper gives it (rounds 10,000 / 20,000 / 30,000, r = 1..15, 22 minutes);
``quick`` shrinks it for the tests.  The numbers of the paper itself (the
only numbers in the report not computed by the run) are in ``PAPER``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

#: the paper's own figures, quoted in the report as the paper's
PAPER = {
    "hardware": {"lrv-v": (984, 365), "lfv-e": (750, 485)},  # robot rounds, 1 then 3 patrollers
    "hardware_add_minute": 22,  # "At 22 minutes into the experiment, we added two more robots"
    "hardware_tail_minutes": 10,  # "average refresh time in the last 10 minutes"
    "fig4c_additions": ((10000, 2), (20000, 6)),  # caption; the text says 2 then 5
    "fig4c_rounds": 30000,
    "fig4d_robots": 15,  # "one to fifteen patrolling robots, 8% of the number of triangles"
    "paper193_triangles": 193,
    "hardware_mapping_robots": 16,
}

#: r-one neighbour round (docs/FIRMWARE.md)
ROUND_S = 0.5
#: paper193 is the paper's *simulation*, which counts iterations (one move of
#: every patroller); it has no robot speed.  We give a move the shortest time
#: the emulator allows (1 round of motion) so that a move costs the
#: protocol's own decision cycle, and we measure that cycle in every run.
PAPER193_MOVE_ROUNDS = 1

FIG4D_POLICIES = ("lrv-v", "lfv-v", "lrv-e", "lfv-e", "random", "rotor")
FIG4C_POLICIES = ("lrv-v", "lfv-e")
HARDWARE_POLICIES = ("lrv-v", "lfv-e")
WORST_POLICIES = ("lrv-v", "lfv-v", "lrv-e", "lfv-e")


#: the robot experiment's one free parameter is the patroller's move time (the
#: paper gives no speed): it is fitted on this figure, (policy, phase), phase 1
#: being the one-patroller phase.  LFV-e's: with one patroller no other
#: patroller's visits interfere, and LFV-e's single walk settles into a fixed
#: closed walk (section 1's period), so its average is a fixed number of moves
#: times the time of a move: the figure that measures the move time most
#: directly.  The other three figures are predicted with the fitted value.
HW_FIT = ("lfv-e", 1)
#: the four figures of the robot experiment: (policy, phase)
HW_FIGURES = tuple((p, ph) for p in HARDWARE_POLICIES for ph in (1, 2))


def move_distance(env) -> float:
    """Mean distance in metres between the centroids of adjacent triangles:
    with a move time it gives the patroller's speed."""
    import numpy as np
    c = env.centroids()
    e = np.asarray(env.graph.edges())
    return float(np.hypot(*(c[e[:, 0]] - c[e[:, 1]]).T).mean())


@dataclass
class Plan:
    quick: bool = False
    seed: int = 0
    # Figure 4c: paper193, 1 then +2 then +6 patrollers
    fig4c_rounds: int = 30000
    fig4c_additions: tuple = ((10000, 2), (20000, 6))
    fig4c_sample: int = 50
    # Figure 4d: r = 1..15, several start placements
    fig4d_robots: tuple = tuple(range(1, 16))
    fig4d_seeds: int = 3
    fig4d_rounds: int = 10000
    fig4d_sample: int = 25
    # the robot experiment: hardware16, 1 then 3 patrollers
    hw_phase_minutes: float = 22.0  # both phases (the paper gives only the first)
    hw_tail_minutes: float = 10.0
    hw_seeds: int = 5
    hw_loss: float = 0.05  # the "robot-like" condition: 5% of messages lost, rounds not in step
    hw_sample: int = 5
    # the move times (rounds of motion per move) tried for the fit: from the
    # shortest the emulator allows to well past what the paper's figures need
    hw_move_grid: tuple = tuple(range(1, 49))
    # the same experiment on the floor (hwphysics.py): the patrollers drive,
    # and the one free parameter is their cruise speed (mm/s), tried on this
    # grid and fitted on HW_FIT as above; then the fitted speed on sampled
    # layouts of 16 robots (env hw16:SEED, SEED = 1..hw_layouts), seeds each
    hw_cruise_grid: tuple = (20, 25, 30, 35, 40, 45, 50, 60, 70, 85, 100, 150)
    hw_layouts: int = 16
    hw_layout_seeds: int = 2
    # worst cases (graph level)
    growth_ks: tuple = (1, 2, 4, 8, 16, 32, 64)
    search_triangles: int = 30
    search_evals: int = 6000
    search_objective: str = "n"
    # the offline yardstick
    tsp_kicks: int = 600
    extra: dict = field(default_factory=dict)

    @property
    def hw_phase_rounds(self) -> int:
        return int(round(self.hw_phase_minutes * 60 / ROUND_S))

    @property
    def hw_tail_rounds(self) -> int:
        return int(round(self.hw_tail_minutes * 60 / ROUND_S))


def make_plan(quick: bool = False, seed: int = 0) -> Plan:
    if not quick:
        return Plan(quick=False, seed=seed)
    return Plan(quick=True, seed=seed, fig4c_rounds=9000, fig4c_additions=((3000, 2), (6000, 6)),
                fig4c_sample=30, fig4d_robots=(1, 2, 4, 8, 15), fig4d_seeds=1, fig4d_rounds=4000,
                fig4d_sample=20, hw_seeds=2, hw_move_grid=(20, 24, 28), hw_cruise_grid=(30, 40, 55),
                hw_layouts=3, hw_layout_seeds=1, growth_ks=(1, 2, 4, 8, 16), search_triangles=12,
                search_evals=300, tsp_kicks=40)
