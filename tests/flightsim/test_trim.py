"""Hover trim, periodic orbit, Floquet multipliers and the averaged linear model (issue 14 items 1-2)."""
import math

import numpy as np
import pytest

from flightsim.stability import averaged_jacobian
from flightsim.trim import hover_case
from flightsim.wingbeat_map import LATERAL, LONGITUDINAL, WingbeatMap, full_state, reduced_state
from surrogate.baselines import Dickinson1999


@pytest.fixture(scope="module")
def trimmed(dickinson_hover):
    return dickinson_hover


def test_averaged_trim_balances_weight_and_zeroes_the_moments(trimmed):
    # frozen body: cycle-mean force + weight = 0 and moment = 0, solved by Newton to round-off
    np.testing.assert_allclose(trimmed.averaged_residual, 0.0, atol=1e-10)
    # Drosophila hovers with a stroke amplitude of ~140-160 deg (2 phi1); the quasi-steady trim lands near it
    assert 120 < 2 * math.degrees(trimmed.parameters["phi1"]) < 170


def test_periodic_orbit_returns_to_its_start_and_its_mean_force_is_weight(trimmed):
    orb = trimmed.orbit
    wm = WingbeatMap(orb.case, Dickinson1999())
    Y, _ = wm.propagate(orb.state0, 1.0)
    s1 = reduced_state(Y[-1])
    sc = np.array([1.0, 1.0, 1.0, 1e3, 1e3, 1e3, 1.0, 1.0])  # m/s, rad/s (rates ~1e3 larger), rad
    np.testing.assert_allclose((s1 - orb.s0) / sc, 0.0, atol=1e-11)
    np.testing.assert_allclose(Y[-1, 0:3] - Y[0, 0:3], 0.0, atol=1e-12)  # no drift over the beat (m)
    # the rectangle-rule mean of the RK4 loads differs from RK4's own quadrature by O(h^4): 1e-6 of the weight
    assert np.max(np.abs(orb.residual_force_over_weight)) < 5e-6
    assert np.max(np.abs(orb.residual_moment_nondim)) < 5e-6


def test_symmetric_hover_decouples_longitudinal_and_lateral_and_gravity_terms_are_exact(trimmed):
    A = trimmed.stability.A
    lon, lat = list(LONGITUDINAL), list(LATERAL)
    scale = np.abs(A).max()
    assert np.abs(A[np.ix_(lon, lat)]).max() < 1e-9 * scale and np.abs(A[np.ix_(lat, lon)]).max() < 1e-9 * scale
    g, th = trimmed.averaged_case.vehicle.g, trimmed.averaged_case.initial.pitch
    assert A[0, 7] == pytest.approx(-g * math.cos(th), rel=1e-6)  # ∂u̇/∂θ = −g cos θ
    assert A[1, 6] == pytest.approx(g * math.cos(th), rel=1e-6)  # ∂v̇/∂φ = g cos θ
    assert A[6, 3] == pytest.approx(1.0) and A[7, 4] == pytest.approx(1.0)


def test_floquet_multipliers_match_exp_lambda_T_for_the_longitudinal_modes(trimmed):
    st = trimmed.stability
    T = st.period
    modes = {m.name: m for m in st.modes}
    assert "longitudinal unstable pitch-surge oscillation" in modes  # Sun & Xiong 2005: the hover is unstable
    pairs = st.matched()
    for m in st.modes:
        lam_f = next(f for a, f in pairs if a == m.eigenvalue)
        err = abs(np.exp(m.eigenvalue * T) - np.exp(lam_f * T))
        if m.name.startswith("longitudinal"):
            # averaging error O((λT)²): |λT| ≤ 0.15 for these modes
            assert err < 5e-3, (m.name, m.eigenvalue, lam_f)
        elif "oscillation" in m.name:
            # first-order averaging misses the lateral roll-sway pair at 218 Hz (measured 0.080: 0.3 ± 20.6i
            # against the Floquet −1.6 ± 3.2i 1/s); the second-order model below agrees. Regression band 0.08 + 25 %
            assert err < 0.1, (m.name, m.eigenvalue, lam_f)
        else:
            assert err < 0.02, (m.name, m.eigenvalue, lam_f)  # fast roll subsidence, |λT| = 0.5


def test_unstable_pitch_surge_mode_doubles_in_as_many_wingbeats_as_in_published_hovering_insects(trimmed):
    # published doubling times of the longitudinal unstable oscillatory mode, in wingbeat periods T:
    # 15.6 T (bumblebee, 0.1 s at T = 6.4 ms; Sun & Xiong 2005, J. Exp. Biol. 208:447) and ≈ 14 T (dronefly;
    # Zhang & Sun 2010, Acta Mech. Sin. 26:175, abstract). Different insects and aero models (CFD derivatives
    # against the Dickinson 1999 quasi-steady blade element), so only the scale is compared: within a factor 2
    # of 14-15.6 T. Measured (Floquet) 17.8 T.
    st = trimmed.stability
    lam = max(st.floquet_exponents, key=lambda z: z.real)
    assert abs(lam.imag) > 0  # oscillatory, as published
    beats = math.log(2) / lam.real / st.period
    assert 7.0 < beats < 28.0, beats


def test_second_order_averaged_model_matches_floquet_for_every_mode(trimmed):
    # B2 = (Ω1 + Ω2)/T from the Jacobian along the orbit (Magnus): the commutator term Ω2 carries the
    # products of the within-beat derivative oscillations that set the lightly damped roll-sway pair.
    # Issue 14 target |μ − e^{λT}| ≤ 0.013 like the longitudinal modes; measured max 2.1e-3 (roll-sway)
    st = trimmed.stability
    T = st.period
    errs = [abs(np.exp(a * T) - np.exp(b * T)) for a, b in st.matched(second_order=True)]
    assert max(errs) < 4e-3, errs
    # and its roll-sway pair has the Floquet pair's sign of the real part (stable), which first order gets wrong
    osc = [b for b in st.second_order_eigenvalues if abs(b.imag) > 1 and b.real < 0]
    assert len(osc) == 2


def test_magnus_generator_is_exact_for_a_constant_jacobian_and_second_order_for_a_periodic_one():
    from scipy.linalg import expm

    from flightsim.stability import magnus_generator

    rng = np.random.default_rng(3)
    A0, A1, A2 = rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    np.testing.assert_allclose(magnus_generator(np.repeat(A0[None], 50, axis=0), 2.0), A0, atol=1e-13)
    errors = {}
    for eps in (0.1, 0.05):
        T, n = 1.0, 200
        t = (np.arange(n) + 0.5) * T / n
        c, sn = np.cos(2 * np.pi * t / T)[:, None, None], np.sin(2 * np.pi * t / T)[:, None, None]
        J = eps * (A0[None] + 3 * A1[None] * c + 3 * A2[None] * sn)
        Phi = np.eye(3)
        for Jn in J:
            # exp(hJ) by its Taylor series: ||hJ|| < 0.01, so 8 terms are exact to round-off
            E, term = np.eye(3), np.eye(3)
            for k in range(1, 9):
                term = term @ (Jn * T / n) / k
                E = E + term
            Phi = E @ Phi
        exact = np.sort_complex(np.linalg.eigvals(Phi))
        first = np.sort_complex(np.linalg.eigvals(expm(J.mean(axis=0) * T)))
        second = np.sort_complex(np.linalg.eigvals(expm(magnus_generator(J, T) * T)))
        errors[eps] = (np.abs(first - exact).max(), np.abs(second - exact).max())
    # halving eps: the first-order error falls 5.0×, the second-order one 11.3× (≈ eps³); measured at
    # eps = 0.1: 7.3e-2 (first order) and 6.3e-3 (second)
    assert errors[0.1][1] < 0.15 * errors[0.1][0]
    assert errors[0.1][1] / errors[0.05][1] > 7


def test_first_order_averaging_error_of_roll_sway_vanishes_as_the_wingbeat_frequency_rises():
    # averaging limit with the aerodynamics per wing phase unchanged: f → k f, ρ → ρ/k² (same mean force),
    # ν → k ν (same Re); the body modes slow as 1/k or stay, the wingbeat period falls as 1/k.
    # measured |μ − e^{λT}| of roll-sway: 0.080 (k=1), 5.5e-3 (2), 5.4e-4 (4), 5.2e-5 (8)
    from dataclasses import replace

    from flightsim.trim import hover_trim

    k = 4.0
    v = hover_case().vehicle
    tr = hover_trim(Dickinson1999(), case=hover_case(vehicle=replace(v, rho=v.rho / k ** 2, nu=v.nu * k), f=218 * k))
    st = tr.stability
    T = st.period
    err = max(abs(np.exp(a * T) - np.exp(b * T)) for a, b in st.matched())
    assert err < 1e-3, err  # all modes, first order, at k = 4 (measured 5.4e-4)


def test_monodromy_predicts_the_nonlinear_growth_of_a_small_pitch_perturbation(trimmed):
    orb = trimmed.orbit
    wm = WingbeatMap(orb.case, Dickinson1999())
    d = np.zeros(8)
    d[7] = 1e-5  # rad
    n = 10
    Y, _ = wm.propagate(full_state(orb.s0 + d, (0, 0, orb.state0[2])), n)
    ds = reduced_state(Y[-1]) - orb.s0
    pred = np.linalg.matrix_power(orb.monodromy, n) @ d
    sc = np.array([1.0, 1.0, 1.0, 1e3, 1e3, 1e3, 1.0, 1.0])
    # linear theory holds to O(|δ|): relative error ~1e-5 / 1e-5 growth ... allow 1e-3 of the response
    np.testing.assert_allclose(ds / sc, pred / sc, atol=1e-3 * np.abs(pred / sc).max())


def test_averaged_jacobian_is_independent_of_the_difference_step():
    c = hover_case()
    a = Dickinson1999()
    A1 = averaged_jacobian(c, a, rel_step=1e-4)
    A2 = averaged_jacobian(c, a, rel_step=1e-6)
    # the Dickinson C_D has slope breaks at 0 and 90 deg, so the cycle mean is only C^1 there: the central
    # difference converges more slowly than O(step²); measured 2.3e-6 of max|A| between the two steps
    np.testing.assert_allclose(A1, A2, atol=1e-5 * np.abs(A1).max())


def test_trim_with_a_wake_memory_model_balances_weight_on_a_periodic_orbit_of_body_and_memory():
    # issue 14 item 1 "any SectionAeroModel": the shipped Wagner-ridge model carries 3 memory states per strip;
    # the cycle means are taken on the periodic wake memory (flightsim.wingbeat_map), through the compiled
    # memory kernel
    from flightsim.trim import hover_trim
    from surrogate.registry import get_model

    # the orbit's mean-force residual is the rectangle-rule mean of the RK4 loads against RK4's own
    # quadrature. For the shipped model (72-run fit) it is 8.1e-7 of the weight at 200 steps per beat,
    # 1.15e-6 at 400 and 1.3e-7 at 800 (measured 2026-12-18): not monotone, as the saturated readout's
    # loads are only piecewise smooth (the 24-run fit gave 6.1e-6 and 4.2e-7 at 200 and 400). The
    # issue's ≤ 1e-6 is checked at 800.
    n = 800
    model = get_model("wagner-ridge")  # one instance: each instance compiles its own memory kernel and RK4
    tr = hover_trim(model, steps_per_beat=n)
    np.testing.assert_allclose(tr.averaged_residual, 0.0, atol=1e-10)
    assert tr.orbit.periodicity_residual < 1e-10
    assert np.max(np.abs(tr.orbit.residual_force_over_weight)) < 1e-6
    assert np.max(np.abs(tr.orbit.residual_moment_nondim)) < 1e-10
    # the memory is periodic too: one more beat from state0 returns the same memory and body state
    wm = WingbeatMap(tr.case, model, steps_per_beat=n)
    m0 = wm.periodic_memory(tr.orbit.state0)
    Y, _ = wm._run(np.concatenate([tr.orbit.state0, m0]), wm.steps_per_beat)
    np.testing.assert_allclose(Y[-1, 13:], m0, atol=1e-12 * np.abs(m0).max())
    np.testing.assert_allclose(reduced_state(Y[-1, :13]), tr.orbit.s0, atol=1e-9)
    # and fly, started from state0 with the trim's memory0, stays on the orbit beat after beat
    import flightsim

    np.testing.assert_allclose(tr.orbit.memory0, m0, atol=1e-12 * np.abs(m0).max())
    res = flightsim.fly(tr.case, aero=model, duration=3 * tr.case.right.period, steps_per_beat=n,
                        initial_memory=tr.to_dict()["memory0"])
    h = res.history
    beat3 = h.iloc[-1]
    sc = np.array([1.0, 1.0, 1.0, 1e3, 1e3, 1e3])
    got = np.array([beat3[k] for k in ("u", "v", "w", "p", "q", "r")])
    np.testing.assert_allclose((got - tr.orbit.s0[:6]) / sc, 0.0, atol=1e-9)
