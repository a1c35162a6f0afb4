"""The argument parsers by their old name, for the two command modules that
still import them from here (flash_swarm.py and image.py, which are being
reworked elsewhere): the parsers themselves are tripatrol.argtypes.  Remove
this file once those two import tripatrol.argtypes."""
from ..argtypes import c_int, positive_int, probability, seed, uint32

__all__ = ["c_int", "positive_int", "probability", "seed", "uint32"]
