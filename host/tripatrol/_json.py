"""json.dump's `default` for the numbers numpy and pandas hand back
(results tables, experiment measurements)."""
from __future__ import annotations

import numpy as np


def numpy_default(x):
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, tuple):
        return list(x)
    raise TypeError(f"not JSON: {type(x).__name__}")
