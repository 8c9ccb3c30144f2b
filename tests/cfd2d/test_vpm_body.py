"""Signed distance of the vpm bodies: exact against an independent minimisation, and ordered by
inclusion (the ellipse of semi-axes c/2, τ/2 lies inside the rounded plate of the same chord and
thickness, so its distance is never smaller)."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from cfd2d.vpm.body import BODIES, ellipse_distance, signed_distance


def _brute_force(x, y, a, b):
    """Distance to the parametrised boundary (a cos t, b sin t) by a dense scan and a bounded
    polish; the sign from the implicit function."""
    def f(t):
        return (a * math.cos(t) - x) ** 2 + (b * math.sin(t) - y) ** 2

    ts = np.linspace(0.0, 2.0 * math.pi, 20001)
    t0 = ts[np.argmin([f(t) for t in ts])]
    r = minimize_scalar(f, bounds=(t0 - 4e-4, t0 + 4e-4), method="bounded", options={"xatol": 1e-14})
    d = math.sqrt(r.fun)
    return -d if (x / a) ** 2 + (y / b) ** 2 < 1.0 else d


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-0.6, 0.6), y=st.floats(-0.1, 0.1), tau=st.sampled_from([0.02, 0.1, 0.3]))
def test_ellipse_distance_is_exact(x, y, tau):
    a, b = 0.5, 0.5 * tau
    assert abs(ellipse_distance(x, y, a, b) - _brute_force(x, y, a, b)) < 1e-8


def test_ellipse_distance_on_the_axes():
    a, b = 0.5, 0.05
    assert ellipse_distance(0.7, 0.0, a, b) == 0.7 - a
    assert ellipse_distance(0.0, -0.2, a, b) == 0.2 - b
    assert math.isclose(ellipse_distance(0.0, 0.0, a, b), -b)


def test_ellipse_is_never_closer_than_the_plate_that_contains_it():
    """A first-order distance estimate broke this near the tips of a thin ellipse (mask outside the
    body: +78 % hover lift for τ = 0.02c at 48 cells per chord)."""
    rng = np.random.default_rng(1)
    c, p = 1.0, 0.25
    for tau in (0.02, 0.1):
        s = rng.uniform(-0.9, 0.4, 4000)
        n = rng.uniform(-0.05, 0.05, 4000)
        de = np.array([signed_distance(BODIES["ellipse"], si, ni, c, tau, p) for si, ni in zip(s, n)])
        dp = np.array([signed_distance(BODIES["plate"], si, ni, c, tau, p) for si, ni in zip(s, n)])
        assert np.all(de >= dp - 1e-12)
