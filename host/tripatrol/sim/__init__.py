"""Simulation: the graph-level kernel (and, later, the swarm emulator)."""
from .kernel import GraphRunResult, lower_bound, run_graph, spread_starts
