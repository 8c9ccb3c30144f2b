"""Lagrangian advection of grid-born particles and M4' remeshing.

Every step each node with non-negligible vorticity becomes a particle, is
advected by the grid velocity (second-order Runge-Kutta in a velocity field
frozen over the step, interpolated with M4'), and its strength is remeshed
onto the grid with the M4' kernel of Monaghan (1985, J. Comput. Phys. 60),

    W(s) = 1 − 5s²/2 + 3|s|³/2          |s| < 1
         = (2 − |s|)² (1 − |s|)/2        1 ≤ |s| < 2,

which conserves circulation, linear and angular impulse (moments 0, 1, 2)
exactly (Koumoutsakos 1997, J. Comput. Phys. 138). Nodes below the
population threshold stay in place, so nothing is discarded: the particle
count is bounded by the grid.

The scatter is parallel over stripes of columns processed in two colours, so
no two threads write to the same node; the order of additions is fixed, so a
run is bit-reproducible whatever the thread count.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

#: Stripe width (columns); scatter regions of same-colour stripes stay apart
#: as long as a particle moves less than MAX_SHIFT cells in a step.
STRIPE = 16
MAX_SHIFT = 5.0


@njit(cache=True, inline="always")
def m4p(s):
    s = abs(s)
    if s < 1.0:
        return 1.0 - 2.5 * s * s + 1.5 * s * s * s
    if s < 2.0:
        return 0.5 * (2.0 - s) * (2.0 - s) * (1.0 - s)
    return 0.0


@njit(cache=True, inline="always")
def _weights(p, out):
    """M4' weights of the four nodes floor(p) − 1 … floor(p) + 2 at fractional index p;
    returns floor(p) − 1.

    The same values as m4p(p − node) without its branches: the distance to node k lies in
    [1, 2), [0, 1), (0, 1], (1, 2] for k = 0…3, so each node's polynomial is known (at the
    ends of those ranges both pieces give 0, up to the sign of zero)."""
    b = int(np.floor(p)) - 1
    s = p - b
    out[0] = 0.5 * (2.0 - s) * (2.0 - s) * (1.0 - s)
    s = p - (b + 1)
    out[1] = 1.0 - 2.5 * s * s + 1.5 * s * s * s
    s = (b + 2) - p
    out[2] = 1.0 - 2.5 * s * s + 1.5 * s * s * s
    s = (b + 3) - p
    out[3] = 0.5 * (2.0 - s) * (2.0 - s) * (1.0 - s)
    return b


@njit(cache=True)
def _interp2(u, v, px, py, wx, wy):
    """M4' interpolation of two node fields at fractional index (px, py), weights computed
    once; 0 outside (a stencil inside the array skips the bounds tests)."""
    nx, ny = u.shape
    ax = _weights(px, wx)
    by = _weights(py, wy)
    su = 0.0
    sv = 0.0
    if ax >= 0 and by >= 0 and ax + 3 < nx and by + 3 < ny:
        for ka in range(4):
            for kb in range(4):
                su += u[ax + ka, by + kb] * wx[ka] * wy[kb]
                sv += v[ax + ka, by + kb] * wx[ka] * wy[kb]
        return su, sv
    for ka in range(4):
        a = ax + ka
        if a < 0 or a >= nx:
            continue
        for kb in range(4):
            b = by + kb
            if b < 0 or b >= ny:
                continue
            su += u[a, b] * wx[ka] * wy[kb]
            sv += v[a, b] * wx[ka] * wy[kb]
    return su, sv


@njit(cache=True)
def _advect_stripe(w, u, v, cx, cy, threshold, i0, i1, out):
    nx, ny = w.shape
    moved = 0
    lost = 0.0
    worst = 0.0
    wx = np.empty(4)
    wy = np.empty(4)
    for i in range(i0, i1):
        for j in range(ny):
            g = w[i, j]
            if g == 0.0:
                continue
            if abs(g) < threshold:
                out[i, j] += g
                continue
            moved += 1
            u1 = u[i, j]
            v1 = v[i, j]
            u2, v2 = _interp2(u, v, i + cx * u1, j + cy * v1, wx, wy)
            px = i + 0.5 * cx * (u1 + u2)
            py = j + 0.5 * cy * (v1 + v2)
            worst = max(worst, abs(px - i), abs(py - j))
            ax = _weights(px, wx)
            by = _weights(py, wy)
            if ax >= 0 and by >= 0 and ax + 3 < nx and by + 3 < ny:
                for ka in range(4):
                    gx = g * wx[ka]
                    for kb in range(4):
                        out[ax + ka, by + kb] += gx * wy[kb]
                continue
            for ka in range(4):
                a = ax + ka
                for kb in range(4):
                    b = by + kb
                    q = g * wx[ka] * wy[kb]
                    if a < 0 or a >= nx or b < 0 or b >= ny:
                        lost += q
                    else:
                        out[a, b] += q
    return moved, lost, worst


@njit(cache=True, parallel=True)
def extrapolate(u, u_old, c_new, c_old):
    """c_new u − c_old u_old in one pass (the mid-step advection velocity)."""
    out = np.empty_like(u)
    nx, ny = u.shape
    for i in prange(nx):
        for j in range(ny):
            out[i, j] = c_new * u[i, j] - c_old * u_old[i, j]
    return out


@njit(cache=True, parallel=True)
def advect_remesh(w, u, v, dt, h, threshold):
    """Advect node strengths w by (u, v) over dt and remesh; returns
    (new w, particles moved, strength lost off the grid, largest shift in cells)."""
    nx, ny = w.shape
    out = np.zeros_like(w)
    n_stripes = (nx + STRIPE - 1) // STRIPE
    moved = np.zeros(n_stripes, np.int64)
    lost = np.zeros(n_stripes)
    worst = np.zeros(n_stripes)
    c = dt / h
    for colour in range(2):
        for s in prange(n_stripes):
            if s % 2 != colour:
                continue
            i0 = s * STRIPE
            i1 = min(nx, i0 + STRIPE)
            m, l, wmax = _advect_stripe(w, u, v, c, c, threshold, i0, i1, out)
            moved[s] = m
            lost[s] = l
            worst[s] = wmax
    return out, moved.sum(), lost.sum(), worst.max()


@njit(cache=True, parallel=True)
def interpolate(f, x0, y0, h, xs, ys):
    """M4' interpolation of a node field at points (xs, ys) (1-D arrays); 0 outside."""
    out = np.empty(xs.size)
    for k in prange(xs.size):
        wx = np.empty(4)
        wy = np.empty(4)
        out[k] = _interp2(f, f, (xs[k] - x0) / h, (ys[k] - y0) / h, wx, wy)[0]
    return out
