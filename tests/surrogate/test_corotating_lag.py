"""wagner-ridge with the co-rotating lag ("uvec"): the world-axes lag of the mid-chord velocity pair
against its closed forms, both plate symmetries, the compiled kernels, storage, and flights of the
shipped wagner-ridge-corot.

    dp_t/dt = λ/τ (u_t − p_t) + Ω p_n,   dp_n/dt = λ/τ (u_n − p_n) − Ω p_t,   λ = (|w| + ν/c)/c
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from surrogate import storage
from surrogate.contract import batch_buffer, batch_outputs, check_section_model, random_states
from surrogate.section import BATCH_WIDTH, STATE_FIELDS, SectionState
from surrogate.wagner import (WagnerRidge, _equilibrium, _memory_series, atom_names, atom_parities, memory_sources,
                              shape_names, state_matrix)

from synthetic import known_study_series

MEMORY = ("un", "s2", "uvec", "w")
TAUS = (1.0, 4.0)


@pytest.fixture(scope="module")
def series(tmp_path_factory):
    return known_study_series(tmp_path_factory.mktemp("corot"))


@pytest.fixture(scope="module")
def fitted(series):
    return WagnerRidge(taus=TAUS, features="products", memory=MEMORY).fit(series)


def _pitching_plate(n, dt, U, om, c, nu=0.0):
    """A plate pitching at constant Ω about its mid-chord in a uniform stream U along world x:
    section components u_t = U cos Ωt, u_n = −U sin Ωt (t̂ = (cos θ, sin θ), n̂ = (−sin θ, cos θ))."""
    t = np.arange(n) * dt
    z = np.zeros(n)
    return SectionState(u_t=U * np.cos(om * t), u_n=-U * np.sin(om * t), a_t=-U * om * np.sin(om * t),
                        a_n=-U * om * np.cos(om * t), Omega=z + om, Omega_dot=z, chord=z + c, pivot=z + 0.5,
                        rho=z + 1.2, nu=z + nu)


def test_names_parities_and_sizes():
    names, par = atom_names(TAUS, MEMORY), atom_parities(TAUS, MEMORY)
    mem = names[8:]
    assert mem == ["m_un_1", "m_un_4", "m_s2_1", "m_s2_4", "m_uvec_t_1", "m_uvec_n_1", "m_uvec_t_4", "m_uvec_n_4",
                   "m_w_1", "m_w_4"]
    assert par[8 + 4] == (1, -1) and par[8 + 5] == (-1, 1)  # p_t as u_t, p_n as u_n
    assert WagnerRidge(taus=TAUS, memory=MEMORY).n_memory == 10
    assert len(shape_names(TAUS, MEMORY)) == 13 + 10


def test_sign_check_plate_pitching_in_a_uniform_stream():
    """p = u is the steady solution for a plate turning at constant Ω in a uniform stream (the world-axes
    lag of a world-fixed vector); from rest p(t) = u(t) (1 − e^{−s/τ}), s = U t / c the chords travelled
    (ν = 0), exactly, step by step. The scalar lags of u_t, u_n (tied to the turning axes) do not reach u."""
    n, dt, U, om, c = 12501, 2e-5, 1.0, 300.0, 1e-3   # 250 chords, 7.5 rad/chord ... 16 turns
    st = _pitching_plate(n, dt, U, om, c)
    S = state_matrix(st)
    M = _memory_series(S, dt, np.array(TAUS), memory_sources(("un", "ut", "uvec", "w")))
    s = U * dt * np.arange(n) / c
    u = np.stack([st.u_t, st.u_n], axis=1)
    for q, tau in enumerate(TAUS):
        p = M[:, 4 + 2 * q:6 + 2 * q]
        np.testing.assert_allclose(p, u * (1 - np.exp(-s / tau))[:, None], rtol=0, atol=1e-12 * U)
        late = s > 40 * tau   # start-up decayed below e^-40
        assert np.max(np.hypot(*(p[late] - u[late]).T)) < 1e-12 * U
        scalar = np.stack([M[:, 2 + q], M[:, q]], axis=1)   # m_ut, m_un at the same tau
        assert np.max(np.hypot(*(scalar[late] - u[late]).T)) > 0.2 * U


def test_at_zero_rotation_the_pair_is_the_scalar_lags_of_u_t_and_u_n():
    rng = np.random.default_rng(2)
    n = 2000
    st = SectionState(u_t=rng.uniform(-3, 3, n), u_n=rng.uniform(-3, 3, n), a_t=rng.normal(0, 1e3, n),
                      a_n=rng.normal(0, 1e3, n), Omega=0.0, Omega_dot=0.0, chord=1e-3, pivot=0.3, rho=1.2,
                      nu=1.5e-5)
    S = state_matrix(st)
    M = _memory_series(S, 2e-5, np.array(TAUS), memory_sources(("un", "ut", "uvec", "w")))
    for q in range(2):
        np.testing.assert_array_equal(M[:, 4 + 2 * q], M[:, 2 + q])   # p_t = m_ut
        np.testing.assert_array_equal(M[:, 5 + 2 * q], M[:, q])       # p_n = m_un


def test_equilibrium_zeroes_every_memory_rate(fitted):
    """_equilibrium solves (u − p) λ/τ + Ω J p = 0: the memory rates there vanish (to round-off), and
    at Ω = 0 the pair is u."""
    st = random_states(300, seed=5)
    lo, hi = fitted.saturation_box()
    M = _equilibrium(state_matrix(st), np.array(TAUS), memory_sources(MEMORY), lo[-1], hi[-1])
    rate = fitted.memory_rate(st, M.T)
    # each term of a rate is at most (λ_max/τ_min + |Ω|) |m|: zero to round-off of that
    assert np.all(np.abs(rate) <= 1e-12 * (hi[-1] + np.abs(st.Omega)) * np.abs(M.T).max())
    st0 = random_states(50, seed=6)
    st0 = SectionState(**{**{k: getattr(st0, k) for k in STATE_FIELDS}, "Omega": 0.0 * st0.Omega,
                          "Omega_dot": 0.0 * st0.Omega})
    M0 = _equilibrium(state_matrix(st0), np.array(TAUS), memory_sources(MEMORY), lo[-1], hi[-1])
    for q in range(2):
        np.testing.assert_allclose(M0[:, 4 + 2 * q], st0.u_t, rtol=1e-15)
        np.testing.assert_allclose(M0[:, 5 + 2 * q], st0.u_n, rtol=1e-15)


def test_contract_and_both_plate_symmetries_exact_on_a_fitted_model(fitted, series):
    assert "check_kernels" in check_section_model(fitted)
    assert any("m_uvec" in f for t in fitted.feature_names_ for f in fitted.feature_names_[t])
    for s in series[:3]:
        st = s.states
        F = fitted.evaluate_history(st, s.dt)
        mi = SectionState(**{**{k: getattr(st, k) for k in STATE_FIELDS}, "u_n": -st.u_n, "a_n": -st.a_n,
                             "Omega": -st.Omega, "Omega_dot": -st.Omega_dot})
        fa = SectionState(**{**{k: getattr(st, k) for k in STATE_FIELDS}, "u_t": -st.u_t, "a_t": -st.a_t,
                             "Omega": -st.Omega, "Omega_dot": -st.Omega_dot, "pivot": 1.0 - st.pivot})
        G, H = fitted.evaluate_history(mi, s.dt), fitted.evaluate_history(fa, s.dt)
        sc = max(np.abs(F.F_t).max(), np.abs(F.F_n).max())
        np.testing.assert_allclose(G.F_t, F.F_t, rtol=0, atol=1e-12 * sc)
        np.testing.assert_allclose(G.F_n, -F.F_n, rtol=0, atol=1e-12 * sc)
        np.testing.assert_allclose(G.M, -F.M, rtol=0, atol=1e-12 * np.abs(F.M).max())
        np.testing.assert_allclose(H.F_t, -F.F_t, rtol=0, atol=1e-12 * sc)
        np.testing.assert_allclose(H.F_n, F.F_n, rtol=0, atol=1e-12 * sc)
        np.testing.assert_allclose(H.M, -F.M, rtol=0, atol=1e-12 * np.abs(F.M).max())


def test_compiled_kernels_are_the_numpy_path(fitted):
    """Forces and memory rates (the ±Ω coupling included) of the scalar and the batch kernel against
    the generic numpy path, on states inside and far outside the box; and at p = u on the pitching
    plate the rate is du/dt in section axes (Ω J u), the sign check of the kernels."""
    rng = np.random.default_rng(8)
    n = 2 * BATCH_WIDTH + 3
    st = random_states(n, seed=3)
    S = np.stack([np.ravel(getattr(st, k)) for k in STATE_FIELDS], axis=1)
    scale = np.where(np.arange(n) % 2 == 0, 1.0, 1e3)
    S[:, 2:6] *= scale[:, None]
    mem = rng.uniform(-3, 3, (fitted.n_memory, n))
    mem[-2:] = np.abs(mem[-2:])
    st = SectionState(**{k: S[:, j] for j, k in enumerate(STATE_FIELDS)})
    F, rate = fitted.forces(st, mem), fitted.memory_rate(st, mem)
    ref = np.concatenate([np.stack([F.F_t, F.F_n, F.M], axis=1), rate.T], axis=1)
    got = np.empty_like(ref)
    for i in range(n):
        fitted.memory_kernel(np.ascontiguousarray(S[i]), np.ascontiguousarray(mem[:, i]), got[i])
    tol = 1e-12 * np.abs(ref).max(axis=0)
    assert np.all(np.abs(got - ref) <= tol)
    X = batch_buffer(S, mem, fitted.n_memory)
    fitted.memory_batch_kernel(X.reshape(-1), X.shape[0])
    assert np.all(np.abs(batch_outputs(X, n, fitted.n_memory) - ref) <= tol)
    # pitching plate, memory p = u: dp/dt = Ω J u = (Ω u_n, −Ω u_t) = d/dt (U cos Ωt, −U sin Ωt)
    pp = _pitching_plate(7, 1e-4, 1.0, 300.0, 1e-3, nu=1.5e-5)
    Sp = state_matrix(pp)
    m = np.zeros((7, fitted.n_memory))
    for q in range(2):
        m[:, 4 + 2 * q], m[:, 5 + 2 * q] = pp.u_t, pp.u_n
    out = np.empty((7, 3 + fitted.n_memory))
    for i in range(7):
        fitted.memory_kernel(Sp[i], np.ascontiguousarray(m[i]), out[i])
    for q in range(2):
        np.testing.assert_allclose(out[:, 3 + 4 + 2 * q], 300.0 * pp.u_n, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out[:, 3 + 5 + 2 * q], -300.0 * pp.u_t, rtol=1e-12, atol=1e-12)


def test_storage_round_trip(fitted, tmp_path):
    import hashlib

    files = storage.serialise(fitted)
    folder = tmp_path / "m"
    folder.mkdir()
    for k, v in files.items():
        (folder / k).write_bytes(v)
    card = {"name": "t", "kind": fitted.kind, "created_utc": "", "code_version": "",
            "files": {k: hashlib.sha256(v).hexdigest() for k, v in files.items()}}
    (folder / storage.CARD_JSON).write_text(json.dumps(card))
    loaded = storage.load_model(folder)
    assert tuple(loaded.memory) == MEMORY and loaded.hyperparameters() == fitted.hyperparameters()
    st = random_states(40, seed=12)
    mem = np.random.default_rng(1).uniform(-2, 2, (fitted.n_memory, 40))
    for a, b in ((loaded.forces(st), fitted.forces(st)), (loaded.forces(st, mem), fitted.forces(st, mem))):
        for k in ("F_t", "F_n", "M"):
            np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    np.testing.assert_array_equal(loaded.memory_rate(st, mem), fitted.memory_rate(st, mem))


@pytest.fixture(scope="module")
def shipped():
    from surrogate.registry import get_model, shipped_names

    assert "wagner-ridge-corot" in shipped_names()
    model = get_model("wagner-ridge-corot")
    assert tuple(model.memory) == MEMORY and tuple(model.taus) == TAUS
    return model


@pytest.mark.parametrize("n", range(1, 7))
def test_flight_cases_do_not_diverge_with_the_shipped_corot_model(n, shipped):
    """As test_wagner's test for the shipped wagner-ridge: ten wingbeats of every case, finite loads,
    inside the card's range of validity."""
    from flightsim.cases import case
    from flightsim.flight import fly
    from flightsim.validity import outside_validity
    from surrogate.registry import MODELS_DIR

    res = fly(case(n), shipped, duration=10 / 218.0)
    assert res.meta["stop_reason"] == "duration"
    assert np.all(np.isfinite(res.history[["Fx_b", "Fy_b", "Fz_b"]].to_numpy()))
    validity = json.loads((MODELS_DIR / "wagner-ridge-corot" / "card.json").read_text())["validity"]
    out = outside_validity(case(n), res.history, validity)
    assert out["fraction_outside"] < 0.05, out
    assert out["by_check"]["pivot"] == 0.0
