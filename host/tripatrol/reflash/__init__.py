"""Re-flashing a swarm over the radio: the robots' and the gateway's
engines (firmware/reflash) in a simulated world of N robots
(host/csrc/reflash_world.c), run through ``run_swarm``; the gateway engine
alone (``Gateway``) for robots behind a bridge robot or swarm-host."""
from .gateway import Gateway
from .world import FAULT_KINDS, ReflashError, run_swarm
