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
#: experiments `tripatrol experiment NAME` knows
EXPERIMENTS = ("paper",)


def __getattr__(name):
    # run_paper pulls in matplotlib: imported when asked for, so that every
    # other command (and `tripatrol --help`) starts without it
    if name in ("run_paper", "PaperResult"):
        from . import paper
        return getattr(paper, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
