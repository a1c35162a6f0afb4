"""The spatial order's Hilbert index, checked against what a Hilbert curve
is, not against its own code: on a 2^k x 2^k grid it visits every cell
once, and consecutive cells are side neighbours; and it agrees with the
textbook one-level-at-a-time conversion (xy2d) on random points."""
import numpy as np
import pytest

from tripatrol.env.mesh import HILBERT_BITS, hilbert_index


def _xy2d(n, x, y):
    # the textbook conversion, one bit level at a time, for one point
    d, s = 0, n // 2
    while s > 0:
        rx, ry = int(x & s > 0), int(y & s > 0)
        d += s * s * ((3 * rx) ^ ry)
        if ry == 0:
            if rx == 1:
                x, y = n - 1 - x, n - 1 - y
            x, y = y, x
        s //= 2
    return d


@pytest.mark.parametrize("bits", [4, 8])
def test_the_curve_visits_each_cell_once_through_side_neighbours(bits):
    n = 1 << bits
    gx, gy = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    xy = np.stack([gx.ravel(), gy.ravel()], axis=1).astype(float)  # spans exactly 0..n-1
    d = hilbert_index(xy, bits=bits)
    assert sorted(d.tolist()) == list(range(n * n))
    path = xy[np.argsort(d)]
    steps = np.abs(np.diff(path, axis=0)).sum(axis=1)
    assert (steps == 1).all()


def test_agrees_with_the_textbook_conversion():
    rng = np.random.default_rng(7)
    xy = rng.random((500, 2)) * [3.0, 1.0]
    d = hilbert_index(xy)
    n = 1 << HILBERT_BITS
    lo, span = xy.min(axis=0), float((xy.max(axis=0) - xy.min(axis=0)).max())
    q = np.clip(np.floor((xy - lo) / span * (n - 1) + 0.5), 0, n - 1).astype(int)
    assert d.tolist() == [_xy2d(n, int(a), int(b)) for a, b in q]


def test_degenerate_inputs():
    assert hilbert_index(np.zeros((0, 2))).tolist() == []
    assert hilbert_index(np.ones((3, 2))).tolist() == [0, 0, 0]
