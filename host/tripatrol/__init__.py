"""tripatrol: patrolling a triangulated region with a robot swarm.

The library behind the `tripatrol` command: graphs and environments, the
graph-level patrol kernel and the swarm emulator (both built from the
firmware's own C through cffi), and the host tools for real robots.
"""
__version__ = "0.1.0"

from .errors import TripatrolError
