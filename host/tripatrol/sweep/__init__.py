"""Sweeps: a grid of seeded patrol runs farmed out to workers (`tripatrol sweep`).

- spec.py: a TOML SPEC (axes and their values) -> the validated grid of cells;
- cell.py: ``run_cell(params)``, one deterministic seeded run (kernel or emulator)
  -> its metrics;
- results.py: the RESULTS table (.parquet or .csv): its columns, ``read``, and
  the writer that keeps every finished cell through a kill (resume);
- plot.py: the `tripatrol sweep plot` figure.

The cells run on tripatrol.engine (in this process, on a dask LocalCluster,
or on a dask scheduler at tcp://HOST:PORT), as every task of tripatrol does.
docs/SWEEPS.md describes the spec, the columns and the schedulers.
"""
