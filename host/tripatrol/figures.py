"""matplotlib for the pictures tripatrol draws: headless (the Agg backend),
and imported by the drawing functions when they draw, never at import
time, so that a command that draws nothing starts without it."""
from __future__ import annotations


def pyplot():
    """matplotlib.pyplot on the Agg backend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt
