"""Record and replay: what a robot experienced, re-run through the same C core.

- tape.py: a robot's black-box records (SNAP, INPUT, EVENT, OUTPUT) read from
  its log file and grouped into rounds;
- run.py: the replay: the node rebuilt from a snapshot, the recorded inputs
  fed round by round, every output compared, the first divergence reported;
  what-if replays under another policy.
"""
from .run import Divergence, Verdict, replay
from .tape import Tape, read_tape, robots_in

__all__ = ["Divergence", "Verdict", "Tape", "read_tape", "replay", "robots_in"]
