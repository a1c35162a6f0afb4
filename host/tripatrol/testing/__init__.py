"""Software-in-the-loop tests of a swarm, for a lab's own CI (docs/LAB_CI.md).

- plugin.py: the pytest plugin (found through the ``pytest11`` entry point
  once tripatrol is installed): the ``tripatrol_swarm`` and
  ``tripatrol_logs`` fixtures, the ``--tripatrol-logs`` option and the
  ``tripatrol_logs`` ini setting;
- assertions.py: the checks, plain functions that raise AssertionError
  with what a researcher needs to see (robot, triangle, round, numbers);
- logs.py: the log files of a target and their replays;
- recorded.py: a directory of recorded logs (what ``tripatrol_logs`` gives);
- lab_example.py: the worked example of docs/LAB_CI.md.

Importing this package stays cheap (no numpy, no C core) because pytest
imports it at the start of every session of a project that has tripatrol
installed; the checks import what they need when they run.
"""
from .assertions import assert_all_visited_within, assert_max_refresh_below, assert_replay_identical
from .recorded import RecordedLogs

__all__ = ["RecordedLogs", "assert_all_visited_within", "assert_max_refresh_below",
           "assert_replay_identical"]
