"""Experiments: the seed paper's experiments, re-run (`tripatrol experiment paper`).

- runs.py: ``patrol_run(spec)``, the one function every patrol run goes through;
- plan.py: what is run (counts, lengths, the move-time constants, the paper's numbers);
- fig4c.py, fig4d.py, hardware.py, worstcases.py, yardstick.py: one section each
  (task specs and the analysis of their results);
- claims.py: the paper's claims judged on the measurements;
- plots.py, report.py: the output;
- paper.py: ``run_paper``, the whole experiment (its tasks run through
  tripatrol.engine, as a sweep's cells do).
"""
from .paper import PaperResult, run_paper

#: experiments `tripatrol experiment NAME` knows
EXPERIMENTS = ("paper",)

__all__ = ["EXPERIMENTS", "PaperResult", "run_paper"]
