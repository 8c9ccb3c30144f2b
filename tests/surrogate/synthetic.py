"""Run folders whose forces come from a KNOWN section model (test helper, not a test).

The histories have the exact cfd2d schema (built by the driver's own table
code) and the study trajectories' kinematics; only the forces are synthetic,
so "the fit recovers the coefficients / R² ≈ 1" tests the fitting machinery.
"""
from __future__ import annotations

import numpy as np

import cfd2d
from cfd2d import io as cio
from cfd2d.simulate import SimulationResult, _history
from surrogate.fit import to_lab_axes
from surrogate.fitted import make_model
from surrogate.section import SectionState

#: Physically shaped coefficients: Wang 2004 translational terms (C_n = 2.5 sin α + 0.1 sin 3α,
#: C_t = −0.3 cos α − 0.1 cos 3α), rotational circulation, flat-plate added mass π/2, a wake lag.
KNOWN = {
    "C_t": {"w2_cos1a": -0.3, "w2_cos3a": -0.1, "om2": 0.05, "un_x0": 0.2},
    "C_n": {"w2_sin1a": 2.5, "w2_sin3a": 0.1, "w_om": 1.6, "an": np.pi / 2, "w_x0": -0.6, "ut_x1": 0.3},
    "C_m": {"w2_sin2a": -0.25, "omd": -np.pi / 64, "w_om": -0.2},
}


def known_model(kind="qs-memory", U_ref=np.pi * 125 * 2.5e-3):
    m = make_model(kind, U_ref=U_ref)
    names = m.feature_names()
    m.coef_ = {k: np.array([KNOWN[k].get(n, 0.0) for n in names[k]]) for k in names}
    return m


def write_run(folder, motion, model, cycles=4, steps_per_cycle=160, noise=0.0, seed=0, **params):
    p = cfd2d.make_problem(motion, **params)
    dt = p.period / steps_per_cycle
    n = cycles * steps_per_cycle
    t = dt * np.arange(1, n + 1)
    st = SectionState(**cfd2d.section_state(p, t), chord=p.chord, pivot=p.pivot, rho=p.rho, nu=p.nu)
    F = model.evaluate_history(st, dt)
    Fx, Fy = to_lab_axes(F.F_t, F.F_n, p.motion(t).theta)
    if noise:
        rng = np.random.default_rng(seed)
        scale = noise * np.std(Fy)
        Fx, Fy = Fx + scale * rng.standard_normal(n), Fy + scale * rng.standard_normal(n)
    rows = {"Fx": Fx, "Fy": Fy, "Mz": F.M, "n_vortices": np.zeros(n)}
    manifest = {"motion": motion, "params": dict(p.params), "solver": "synthetic", "dt": dt, "n_steps": n,
                "steps_per_cycle": steps_per_cycle, "cycles": cycles, "U_ref": p.U_ref, "Re": p.Re,
                "nu": p.nu, "frequency": p.frequency, "chord": p.chord, "pivot": p.pivot}
    return cio.write_run(SimulationResult(history=_history(p, t, rows), manifest=manifest), folder)


def write_study(root, model, motions=cfd2d.problem.STUDY_TRAJECTORIES, **kw):
    return [write_run(root / m, m, model, **kw) for m in motions]


def known_study_series(root):
    """The four study trajectories (3 cycles, 120 steps each) with the known model's forces, as the
    fitting code's series (first cycle dropped): the training set of the wagner-ridge tests."""
    from surrogate.fit import to_series
    from surrogate.io import read_training_runs

    write_study(root, known_model(), cycles=3, steps_per_cycle=120)
    return [to_series(r, 1) for r in read_training_runs([root])]
