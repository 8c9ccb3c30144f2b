"""The comparison machinery of cfd2d.validation and `wingbeat cfd validate`, solver-independent.

A stand-in solver that returns Theodorsen's exact lift lets the harmonic case be checked
end to end (time grid, fit, phase convention, metrics) without a vortex solver; the
viscous-solver physics tests are in tests/cfd2d/test_vpm*.py.
"""
import importlib
import math

import numpy as np
import pandas as pd
import pytest

from cfd2d import ParameterError, theory
from cfd2d import validation as V

# The driver module itself (the package attribute cfd2d.simulate is the function).
sim = importlib.import_module("cfd2d.simulate")


def test_harmonic_fit_recovers_amplitude_phase_under_trend():
    # y = 0.3 + 0.01 t + 1.7 sin(ωt + 0.4): the fit must return 1.7 e^{0.4i} to round-off.
    w = 3.0
    t = np.linspace(0, 4 * 2 * math.pi / w, 801)
    y = 0.3 + 0.01 * t + 1.7 * np.sin(w * t + 0.4)
    X = V.harmonic_fit(t, y, w)
    assert abs(X - 1.7 * np.exp(0.4j)) < 1e-12


def test_wrap_and_metric_arithmetic():
    assert V.wrap_deg(359.0) == pytest.approx(-1.0)
    assert V.wrap_deg(-181.0) == pytest.approx(179.0)
    m = V.Metric("c", "q", "dvm", 1.02, 1.0, 0.03)
    assert m.error == pytest.approx(0.02) and m.passed
    assert not V.Metric("c", "q", "dvm", 1.04, 1.0, 0.03).passed
    assert not V.Metric("c", "q", "dvm", float("nan"), 1.0, 0.03).passed
    assert V.Metric("c", "q", "dvm", 2.5, 0.0, 3.0, kind="abs").passed


def test_cycle_means_drop_the_partial_boundary_cycle():
    h = pd.DataFrame({"cycle": [1] * 10 + [2] * 10 + [3], "CL": [1.0] * 10 + [3.0] * 10 + [100.0]})
    cm = V.cycle_means(h, "CL")
    assert list(cm.index) == [1, 2] and list(cm) == [1.0, 3.0]


def test_reference_cycle_means_of_an_unevenly_digitised_curve():
    # v(t) = 1 + sin²(πt) + 0.3 t, sampled densely in mid-cycle and sparsely near the
    # cycle boundaries (as a digitiser does where a curve is flat): the exact mean of the
    # linear interpolant over [n−1, n] must not depend on where the samples fall.
    rng = np.random.default_rng(1)
    t = np.sort(np.concatenate([rng.uniform(0.0, 3.0, 3000), [0.0, 3.0]]))
    t = t[(np.abs(t - np.round(t)) > 0.04) | np.isin(t, [0.0, 3.0])]  # a 0.08-wide hole around each boundary
    v = 1.0 + np.sin(math.pi * t) ** 2 + 0.3 * t
    ref = pd.DataFrame({"quantity": "q", "t_over_T": t, "value": v})
    got = V.reference_cycle_means(ref, "q", 2.0).to_numpy()
    exact = 2.0 * np.array([1.0 + 0.5 + 0.3 * (n - 0.5) for n in (1, 2, 3)])
    # A chord across a hole of width w errs by |f''| w³/12 = 2π² w³/12 ≈ 8e-4 (w = 0.08), times
    # the scale 2. Averaging only the points inside each cycle would read ≈ 0.09 high.
    np.testing.assert_allclose(got, exact, atol=2e-3)


def test_reference_cycle_means_skips_a_cycle_the_points_do_not_reach():
    t = np.linspace(0.5, 2.0, 200)
    ref = pd.DataFrame({"quantity": "q", "t_over_T": t, "value": np.ones_like(t)})
    got = V.reference_cycle_means(ref, "q", 1.0)
    assert list(got.index) == [2] and math.isclose(got[2], 1.0)


class TheodorsenSolver:
    """Stand-in solver: Fy is Theodorsen's periodic plunge lift (no transient), Fx = 0."""

    name = "theodorsen"

    def __init__(self, problem, dt, **options):
        self.p, self.dt, self.n = problem, dt, 0
        k = math.pi * problem.frequency * problem.chord / problem.U_ref
        self.lift = theory.theodorsen_plunge_lift(k, problem.params["h0"]).total

    @classmethod
    def default_dt(cls, problem):
        return problem.period / 64

    def options(self):
        return {}

    def step(self):
        self.n += 1
        t = self.n * self.dt
        q = 0.5 * self.p.rho * self.p.U_ref**2 * self.p.chord
        fy = q * float(np.imag(self.lift * np.exp(2j * math.pi * self.p.frequency * t)))
        return dict(Fx=0.0, Fy=fy, Mz=0.0, suction_le=0.0, suction_te=0.0, shed_le=0.0, shed_te=0.0, n_vortices=0)

    def snapshot(self):
        return {}

    def state_dict(self):
        return {}

    def load_state_dict(self, state):
        pass

    def summary(self):
        return {}


@pytest.fixture
def theodorsen_solver(monkeypatch):
    monkeypatch.setitem(sim.SOLVERS, "theodorsen", "tests:unused")
    real = sim.solver_class
    monkeypatch.setattr(sim, "solver_class", lambda n: TheodorsenSolver if n == "theodorsen" else real(n))
    return "theodorsen"


@pytest.mark.parametrize("k", [0.1, 1.0])
def test_harmonic_case_pipeline_is_exact_for_exact_lift(theodorsen_solver, k):
    # With the exact periodic lift as input the pipeline must report zero error: amplitude to
    # 1e-9 relative and phase to 1e-7 deg (least squares on exactly sampled harmonics).
    res = V.harmonic_plunge(solver=theodorsen_solver, quick=True, k=k)
    assert res.metric("CL amplitude").error < 1e-9
    assert res.metric("CL phase").error < 1e-7


def test_run_validate_writes_table_plots_and_report(theodorsen_solver, tmp_path):
    from workflows.cfd_validate import METRIC_COLUMNS, run_validate

    out = tmp_path / "val"
    status = run_validate(out, solvers=(theodorsen_solver,), quick=True, progress=False, cases=("plunge_k0.5",))
    assert status == 0
    table = pd.read_csv(out / "metrics.csv")
    assert list(table.columns) == METRIC_COLUMNS and table["pass"].all() and len(table) == 2
    assert (out / "plunge_k0.5.png").stat().st_size > 10_000
    assert "plunge_k0.5" in (out / "validation.md").read_text()
    assert not list(tmp_path.glob(".val*"))  # no staging folder left behind


def test_run_validate_rejects_bad_names_before_writing(tmp_path):
    from workflows.cfd_validate import run_validate

    with pytest.raises(ParameterError):
        run_validate(tmp_path / "x", solvers=("nope",), progress=False)
    with pytest.raises(ParameterError):
        run_validate(tmp_path / "x", solvers=("dvm",), progress=False, cases=("nope",))
    assert not list(tmp_path.iterdir())


def test_compare_solvers_checks_each_shared_value_against_the_reference_solver():
    a = V.CaseResult("hover", "dvm", "t", [], values={"cycle-4 mean CL": 1.30, "only dvm": 1.0})
    b = V.CaseResult("hover", "vpm", "t", [], values={"cycle-4 mean CL": 1.00})
    (m,) = V.compare_solvers([a, b])
    assert m.solver == "dvm" and m.reference == 1.00 and m.error == pytest.approx(0.30) and not m.passed
    assert V.compare_solvers([a]) == []


def test_info_metrics_are_reported_not_checked():
    m = V.Metric("c", "q", "dvm", 1.2, float("nan"), float("nan"), kind="info")
    assert not m.checked and m.passed and m.row()["passed"] == "n/a"


# ----------------------------------------------------------------- Kinsey & Dumas (2008) Case I


def test_kinsey_dumas_digitised_curves_reproduce_their_table_2():
    """The bundled curves with the heave_pitch kinematics give the paper's cycle statistics
    (efficiency within 0.3 points, mean C_X within 1 %), and the efficiency tells the phase and
    sign conventions apart: the pitch reversed gives ≈ 29.7 %."""
    ref = V.load_reference("kinsey_dumas2008_case1")
    st = V.kd_reference_statistics(ref)
    t2 = V.KD2008_TABLE2
    assert abs(st["eta"] - t2["eta"]) < 0.003
    assert abs(st["mean CX"] / t2["mean CX"] - 1) < 0.01
    for q in ("peak abs(CY)", "peak abs(CM)"):
        assert abs(st[q] / t2[q] - 1) < 0.04  # sharp peaks, sparsely digitised
    reversed_pitch = (st["mean CP heave"] - st["mean CP pitch"]) / V.KD2008_SWEPT
    assert abs(reversed_pitch - t2["eta"]) > 0.03


def _kd_history_from_reference(p, ref, cycles=2, n=400, shift=0.0):
    """A solver-like history whose every cycle is the digitised curves (phase-shifted by ``shift``),
    with the kinematic columns of the problem's own motion."""
    curves = V.kd_reference_curves(ref)
    t = p.period * np.arange(1, cycles * n + 1) / n
    k = p.motion(t)
    ft = t / p.period
    cycle = np.ceil(ft - 1e-9).astype(int)
    phase = ft - (cycle - 1)
    cols = {q: np.interp(np.mod(phase - shift, 1.0), *curves[q], period=1.0) for q in ("CY", "CX", "CM")}
    return pd.DataFrame({"t": t, "cycle": cycle, "phase": phase, "CL": cols["CY"], "CD": cols["CX"],
                         "CM": cols["CM"], "y_dot": k.y_dot, "theta_dot": k.theta_dot})


def test_kinsey_dumas_metrics_pass_for_the_reference_itself_and_fail_when_shifted():
    """End to end through the problem's kinematics (ḣ, θ̇ from heave_pitch, not from the formula):
    the reference curves fed back as a history pass every check; shifted by a tenth of a cycle
    they fail the R² checks and the efficiency."""
    ref = V.load_reference("kinsey_dumas2008_case1")
    p = V.kinsey_dumas_problem()
    metrics, values = V.kinsey_dumas_metrics(_kd_history_from_reference(p, ref), p, ref)
    checked = [m for m in metrics if m.checked]
    assert len(checked) == 8 and all(m.passed for m in checked), [m.row() for m in checked if not m.passed]
    assert values["R2 CY"] > 0.99 and values["RMS CY"] < 0.05
    metrics, _ = V.kinsey_dumas_metrics(_kd_history_from_reference(p, ref, shift=0.1), p, ref)
    failed = {m.quantity for m in metrics if m.checked and not m.passed}
    assert {"cycle 2 CY(t): R^2 vs digitised", "cycle 2 CX(t): R^2 vs digitised", "cycle 2 efficiency eta"} <= failed


def test_kinsey_dumas_case_is_vpm_only():
    with pytest.raises(ParameterError, match="vpm case"):
        V.kinsey_dumas(solver="dvm")
    assert V.CASES["kinsey_dumas"][2] == ("vpm",)


def test_periodic_running_mean_removes_step_jitter_and_wraps():
    """An odd-width mean over an alternating ±a jitter on a slow signal leaves the signal (to the
    window's O(w²) curvature error, and ±a/n from the jitter's odd sample), across the wrap at 0/1."""
    n = 600
    ph = np.arange(1, n + 1) / n
    smooth = np.cos(2 * math.pi * ph)
    jitter = 0.5 * (-1.0) ** np.arange(n)
    m = V.periodic_running_mean(ph, smooth + jitter, 0.005)  # ±3 samples: 7 in the window
    np.testing.assert_allclose(m, smooth, atol=0.5 / 7 + 2e-3)
    assert abs(np.abs(m).max() - 1.0) < 0.5 / 7 + 2e-3 < abs(np.abs(smooth + jitter).max() - 1.0)


def test_report_table_keeps_bars_inside_a_quantity():
    """A quantity with |…| in its name (the Wagner case's worst relative error) stays one cell: every
    table row splits into the header's eight cells on the unescaped bars."""
    import re

    from workflows.cfd_validate import report_markdown

    table = pd.DataFrame([{"case": "impulsive_5deg", "quantity": "max |CL/CLinf / Phi - 1| on s in [1,20]",
                           "solver": "dvm", "measured": 0.6, "reference": 0.6, "error": 0.007, "tolerance": 0.02,
                           "kind": "rel", "pass_": True}])
    md = report_markdown(table, {}, True, 1.0, 1, 1)
    rows = [ln for ln in md.splitlines() if ln.startswith("| ")]
    assert len(rows) == 2
    for ln in rows:
        assert len(re.split(r"(?<!\\)\|", ln.strip())[1:-1]) == 8
