"""The section state and the section-aero-model protocol (docs/ARCHITECTURE.md).

Section axes: t̂ along the chord toward the leading edge, n̂ = ẑ × t̂ normal,
ẑ the span axis, so (t̂, n̂, ẑ) is right-handed. All quantities per unit span.

State (arrays of one shape, one entry per strip or time sample):
  u_t, u_n   velocity of the air relative to the section at the pivot (m/s)
  a_t, a_n   du_t/dt, du_n/dt, rates of those components in section axes (m/s²)
  Omega, Omega_dot   pitch rate about ẑ (rad/s) and its rate (rad/s²)
  chord (m), pivot (chord fraction from the leading edge), rho (kg/m³), nu (m²/s)

Angle of attack α = atan2(u_n, −u_t) ∈ (−π, π]: α = 0 when the air arrives
along −t̂ (leading edge first); |α| > π/2 means trailing edge first.
Relative-flow direction ŵ = (u_t, u_n)/|w| and lift direction l̂ = ŵ × ẑ, i.e.
in (t̂, n̂) components ŵ = (−cos α, sin α), l̂ = (sin α, cos α). A model with
lift L and drag D (per unit span) gives

  F_t = L sin α − D cos α,   F_n = L cos α + D sin α.

A flat plate is symmetric about its chord line, so every physical model obeys
the mirror symmetry (u_n, a_n, Ω, Ω̇) → −(u_n, a_n, Ω, Ω̇) ⇒ (F_t, F_n, M) → (F_t, −F_n, −M).

Models return forces (N/m) and the pitching moment about the pivot (N·m/m),
never coefficients divided by an instantaneous speed, so they stay finite at
stroke reversal where |w| → 0.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Protocol, runtime_checkable

import numpy as np

from cfd2d.problem import STATE_FIELDS  # defined once, by the writer (cfd2d); re-exported here


@dataclass(frozen=True)
class SectionState:
    u_t: np.ndarray
    u_n: np.ndarray
    a_t: np.ndarray
    a_n: np.ndarray
    Omega: np.ndarray
    Omega_dot: np.ndarray
    chord: np.ndarray
    pivot: np.ndarray
    rho: np.ndarray
    nu: np.ndarray

    def __post_init__(self):
        arrays = np.broadcast_arrays(*(np.asarray(getattr(self, f.name), dtype=float) for f in fields(self)))
        for f, a in zip(fields(self), arrays):
            object.__setattr__(self, f.name, a)

    @classmethod
    def from_frame(cls, df) -> "SectionState":
        """From a table with the STATE_FIELDS columns (a cfd2d history)."""
        missing = [k for k in STATE_FIELDS if k not in df.columns]
        if missing:
            raise KeyError(f"section state columns missing: {', '.join(missing)}")
        return cls(**{k: df[k].to_numpy(dtype=float) for k in STATE_FIELDS})

    @property
    def shape(self) -> tuple:
        return self.u_t.shape

    @property
    def speed(self) -> np.ndarray:
        """|w| (m/s)."""
        return np.hypot(self.u_t, self.u_n)

    @property
    def alpha(self) -> np.ndarray:
        """Angle of attack α = atan2(u_n, −u_t) (rad)."""
        return np.arctan2(self.u_n, -self.u_t)

    def mirrored(self) -> "SectionState":
        """The state reflected about the chord line (see module docstring)."""
        flip = {"u_n", "a_n", "Omega", "Omega_dot"}
        return SectionState(**{f.name: -getattr(self, f.name) if f.name in flip else getattr(self, f.name)
                               for f in fields(self)})

    def take(self, index) -> "SectionState":
        return SectionState(**{f.name: getattr(self, f.name)[index] for f in fields(self)})


@dataclass(frozen=True)
class SectionForces:
    """Force per unit span along t̂ and n̂ (N/m) and moment about the pivot (N·m/m, +ẑ)."""

    F_t: np.ndarray
    F_n: np.ndarray
    M: np.ndarray

    def lift_drag(self, state: SectionState) -> tuple[np.ndarray, np.ndarray]:
        """(L, D): components along l̂ and ŵ; at |w| = 0 the flow direction is undefined and both are 0."""
        w = state.speed
        safe = np.where(w > 0, w, 1.0)
        wt, wn = state.u_t / safe, state.u_n / safe
        D = np.where(w > 0, self.F_t * wt + self.F_n * wn, 0.0)
        L = np.where(w > 0, self.F_t * wn - self.F_n * wt, 0.0)
        return L, D


def forces_from_lift_drag(state: SectionState, L, D, M=None) -> SectionForces:
    """SectionForces from lift and drag per unit span (module docstring)."""
    a = state.alpha
    s, c = np.sin(a), np.cos(a)
    return SectionForces(F_t=L * s - D * c, F_n=L * c + D * s,
                         M=np.zeros_like(a) if M is None else np.asarray(M, dtype=float))


#: strips per block of the batch memory-kernel contract (``memory_batch_kernel``). A compile-time
#: constant so that every row of a block sits at a constant distance from the others: LLVM then
#: proves the loads and stores independent and vectorises the strip loop without run-time alias
#: checks (with the row length a run-time value it needs one check per load-store pair and gives up
#: past 8). 8 = two AVX2 vectors of float64; with 4, a small kernel's lane loop is fully unrolled
#: and stays scalar (a three-line kernel did), and the default model flew no faster.
BATCH_WIDTH = 8


def batch_rows(n_memory: int) -> tuple[int, int, int]:
    """(memory row, output row, rows per block) of the batch layout for a model of ``n_memory`` states.

    A block holds BATCH_WIDTH strips as rows of BATCH_WIDTH float64: rows 0–9 the section state
    (STATE_FIELDS order), then max(n_memory, 1) memory rows, then 3 + n_memory output rows (F_t,
    F_n, M about the pivot, the memory rates). Block b of a buffer X is X[b R B : (b + 1) R B]."""
    m0 = len(STATE_FIELDS)
    o0 = m0 + max(int(n_memory), 1)
    return m0, o0, o0 + 3 + int(n_memory)


@runtime_checkable
class SectionAeroModel(Protocol):
    """Maps section states to forces per unit span.

    Memoryless models have ``n_memory == 0`` and ignore ``memory``. Models with
    wake memory carry ``n_memory`` internal states per strip, obeying
    d(memory)/dt = memory_rate(state, memory); a time integrator (flightsim's
    RK4) can carry them as extra state variables, or use the explicit
    ``reset(shape)`` / ``step(state, dt)`` form.
    """

    name: str
    n_memory: int

    def forces(self, state: SectionState, memory: np.ndarray | None = None) -> SectionForces: ...

    def initial_memory(self, state: SectionState) -> np.ndarray: ...

    def memory_rate(self, state: SectionState, memory: np.ndarray) -> np.ndarray: ...

    def reset(self, shape=()) -> None: ...

    def step(self, state: SectionState, dt: float) -> SectionForces: ...


class SectionModelBase:
    """Shared mechanics: the explicit reset/step form built on forces/memory_rate.

    Subclasses implement ``forces`` and, if ``n_memory > 0``, ``memory_rate`` and
    ``initial_memory``. ``step`` returns the forces at the given state using the
    memory accumulated up to it, then advances the memory over dt (Heun's
    method with the state held fixed), so a force at step n depends only on
    states 0..n (causal).
    """

    name = "base"
    n_memory = 0
    #: attributes holding compiled code, which does not pickle: a copy (a process pool's) compiles
    #: its own on first use
    _compiled_slots = ("_kernel", "_kernel_key", "_batch_kernel")

    def __getstate__(self):
        state = super().__getstate__() or {}
        return {k: v for k, v in state.items() if k not in self._compiled_slots}

    def __init__(self):
        self._memory = None

    def initial_memory(self, state: SectionState) -> np.ndarray:
        return np.zeros((self.n_memory,) + state.shape)

    def memory_rate(self, state: SectionState, memory: np.ndarray) -> np.ndarray:
        return np.zeros_like(memory)

    def reset(self, shape=()) -> None:
        self._memory = None

    def step(self, state: SectionState, dt: float) -> SectionForces:
        if self.n_memory == 0:
            return self.forces(state)
        if self._memory is None or self._memory.shape[1:] != state.shape:
            self._memory = self.initial_memory(state)
        out = self.forces(state, self._memory)
        k1 = self.memory_rate(state, self._memory)
        k2 = self.memory_rate(state, self._memory + dt * k1)
        self._memory = self._memory + 0.5 * dt * (k1 + k2)
        return out

    def evaluate_history(self, states: SectionState, dt: float) -> SectionForces:
        """Forces along a time series (1-D states in time order), stepping memory causally."""
        if self.n_memory == 0:
            return self.forces(states)
        self.reset()
        parts = [self.step(states.take(slice(i, i + 1)), dt) for i in range(states.shape[0])]
        return SectionForces(*(np.concatenate([getattr(p, k) for p in parts]) for k in ("F_t", "F_n", "M")))
