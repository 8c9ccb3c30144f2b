"""wagner-ridge: lag states against their closed form, both plate symmetries, the compiled kernel,
recovery of a known model, nested selection, bounded flight, storage refusals."""
from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from sklearn.base import clone

from cfd2d.errors import ParameterError
from surrogate import storage
from surrogate.contract import ContractError, check_section_model, random_states
from surrogate.fit import to_series
from surrogate.io import read_training_runs
from surrogate.section import BATCH_WIDTH, STATE_FIELDS, SectionState, batch_rows
from surrogate.selection import nested_loto
from surrogate.wagner import MEMORY_INPUTS, WagnerRidge, _memory_series, memory_sources, state_matrix

from synthetic import known_study_series


@pytest.fixture(scope="module")
def series(tmp_path_factory):
    return known_study_series(tmp_path_factory.mktemp("wagner"))


@pytest.fixture(scope="module")
def fitted(series):
    return WagnerRidge(taus=(1.0, 4.0)).fit(series)


def test_lag_is_wagner_exponential_in_chords_travelled():
    """Impulsive start at constant speed U, u_n = U sin α: m(s) = u_n (1 − e^{−s/τ}) exactly (ν → 0),
    with s = U t / c the chords travelled, whatever U and c are."""
    for U, c in ((1.0, 1e-3), (3.0, 7e-4)):
        n, dt = 400, 2e-5
        a = math.radians(30)
        st = SectionState(u_t=-U * math.cos(a), u_n=U * math.sin(a), a_t=0.0, a_n=0.0, Omega=0.0, Omega_dot=0.0,
                          chord=c, pivot=0.5, rho=1.2, nu=0.0)
        S = np.repeat(state_matrix(st), n, axis=0)
        taus = np.array([0.5, 2.0])
        M = _memory_series(S, dt, taus, memory_sources(MEMORY_INPUTS))
        s = U * dt * np.arange(n) / c
        for i, tau in enumerate(taus):
            np.testing.assert_allclose(M[:, i], U * math.sin(a) * (1 - np.exp(-s / tau)), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(M[:, 4], U * (1 - np.exp(-s / 0.5)), rtol=1e-12)  # lag of |w|


def test_both_plate_symmetries_are_exact(fitted):
    st = random_states(200)
    F = fitted.forces(st)
    G = fitted.forces(st.mirrored())
    np.testing.assert_allclose(G.F_t, F.F_t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(G.F_n, -F.F_n, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(G.M, -F.M, rtol=1e-12, atol=1e-18)
    # fore-aft: the same plate seen from its other edge, about the same material point (pivot 1 − p)
    fa = SectionState(u_t=-st.u_t, u_n=st.u_n, a_t=-st.a_t, a_n=st.a_n, Omega=-st.Omega, Omega_dot=-st.Omega_dot,
                      chord=st.chord, pivot=1 - st.pivot, rho=st.rho, nu=st.nu)
    H = fitted.forces(fa)
    np.testing.assert_allclose(H.F_t, -F.F_t, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(H.F_n, F.F_n, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(H.M, -F.M, rtol=1e-9, atol=1e-15)


def _with_fit_of(cls, fitted):
    """A ``cls`` (a WagnerRidge subclass) holding ``fitted``'s fitted state."""
    b = cls(**fitted.get_params())
    b.coef_, b.ridge_, b.feature_names_, b.bounds_ = fitted.coef_, fitted.ridge_, fitted.feature_names_, fitted.bounds_
    return b


def test_contract_checker_passes_and_catches_a_broken_kernel(fitted):
    assert "check_kernels" in check_section_model(fitted)
    good = fitted.memory_kernel

    class Broken(WagnerRidge):
        @property
        def memory_kernel(self):
            def k(s, m, out):
                good(s, m, out)
                out[1] *= 1.0 + 1e-6
            return k

    with pytest.raises(ContractError, match="memory_kernel"):
        check_section_model(_with_fit_of(Broken, fitted))


def test_contract_checker_catches_a_broken_batch_kernel(fitted):
    good = fitted.memory_batch_kernel

    class Broken(WagnerRidge):
        @property
        def memory_batch_kernel(self):
            def k(x, n_blocks):
                good(x, n_blocks)
                x[batch_rows(self.n_memory)[1] * BATCH_WIDTH + 3] *= 1.0 + 1e-6  # F_t of strip 3
            return k

    with pytest.raises(ContractError, match="memory_batch_kernel F_t"):
        check_section_model(_with_fit_of(Broken, fitted))


def test_the_batch_kernel_is_the_scalar_kernel_vectorised(fitted):
    """The batch kernel against the scalar one, strip by strip, on a partial last block, states inside
    and far outside the saturation box, at rest and NaN; and LLVM vectorised its strip loop."""
    import re

    from surrogate.contract import batch_buffer, batch_outputs

    rng = np.random.default_rng(7)
    n = 2 * BATCH_WIDTH + 5
    st = random_states(n, seed=4)
    scale = np.where(np.arange(n) % 2 == 0, 1.0, 1e3)  # every other strip saturates every atom
    S = np.stack([np.ravel(getattr(st, k)) for k in STATE_FIELDS], axis=1)
    S[:, 2:6] *= scale[:, None]
    S[5, 1] = np.nan
    mem = rng.uniform(-3, 3, (fitted.n_memory, n)) * scale
    ref = np.empty((n, 3 + fitted.n_memory))
    for i in range(n):
        fitted.memory_kernel(np.ascontiguousarray(S[i]), np.ascontiguousarray(mem[:, i]), ref[i])
    X = batch_buffer(S, mem, fitted.n_memory)
    fitted.memory_batch_kernel(X.reshape(-1), X.shape[0])
    got = batch_outputs(X, n, fitted.n_memory)
    assert np.isnan(got[5]).all() and np.isnan(ref[5]).all()
    ok = np.arange(n) != 5
    # the two differ only where reassociation orders a sum differently: round-off of the largest term
    assert np.all(np.abs(got[ok] - ref[ok]) <= 1e-12 * np.abs(ref[ok]).max(axis=0))
    bk = fitted.memory_batch_kernel
    assert re.search(r"<[248] x double>", bk.inspect_llvm(bk.signatures[0]))  # packed float64 arithmetic


def _kernel_forces(model, S, mem):
    out = np.empty((S.shape[0], 3 + model.n_memory))
    for i in range(S.shape[0]):
        model.memory_kernel(np.ascontiguousarray(S[i]), np.ascontiguousarray(mem[:, i]), out[i])
    return out[:, :3]


def test_compiled_kernels_follow_set_params_and_a_pickled_copy(fitted):
    """A fitted model's compiled kernels are rebuilt when a parameter they bake in changes (here
    ``saturate``, on states far outside the box, where it matters), and a pickled copy (a process
    pool's) compiles its own and gives the same forces as the numpy path."""
    import pickle

    m = _with_fit_of(WagnerRidge, fitted)
    rng = np.random.default_rng(3)
    n = 40
    st = random_states(n, seed=9)
    S = np.stack([np.ravel(getattr(st, k)) for k in STATE_FIELDS], axis=1)
    S[:, 2:6] *= 1e3  # accelerations and rates far outside the training box: saturation clips them
    mem = rng.uniform(-3, 3, (m.n_memory, n))
    mem[-len(m.taus):] = np.abs(mem[-len(m.taus):])
    st_big = SectionState(**{k: S[:, j] for j, k in enumerate(STATE_FIELDS)})
    for saturate in (True, False, True):
        m.set_params(saturate=saturate)
        ref = m.forces(st_big, mem)
        got = _kernel_forces(m, S, mem)
        np.testing.assert_allclose(got, np.stack([ref.F_t, ref.F_n, ref.M], axis=1), rtol=1e-9, atol=1e-15)
    assert not np.allclose(_kernel_forces(m, S, mem), _kernel_forces(m.set_params(saturate=False), S, mem))
    copy = pickle.loads(pickle.dumps(m.set_params(saturate=True)))
    np.testing.assert_allclose(_kernel_forces(copy, S, mem), _kernel_forces(m, S, mem), rtol=0, atol=0)


def test_extended_memory_inputs_keep_kernel_symmetry_storage_and_bounds(series, tmp_path):
    """Lags of Ωc and u_t (``memory``): the generated kernel agrees with the generic path, both plate
    symmetries and the storage round-trip hold (check_section_model), and each new memory follows
    its closed form: at constant state, m = g (1 − e^{−s/τ}) over the chords travelled s."""
    m = WagnerRidge(taus=(1.0, 4.0), features="products", memory=("un", "s2", "oc", "ut", "w")).fit(series)
    assert m.n_memory == 10 and "m_oc_1*m_ut_4" in m.feature_names_["C_n"] + m.feature_names_["C_t"] \
        + m.feature_names_["C_m"]
    assert "check_kernels" in check_section_model(m)
    U, c, om, n, dt = 2.0, 1e-3, 300.0, 300, 2e-5
    st = SectionState(u_t=-U, u_n=0.0, a_t=0.0, a_n=0.0, Omega=om, Omega_dot=0.0, chord=c, pivot=0.5, rho=1.2, nu=0.0)
    M = _memory_series(np.repeat(state_matrix(st), n, axis=0), dt, np.array([1.0, 4.0]),
                       memory_sources(m.memory))
    s = U * dt * np.arange(n) / c
    np.testing.assert_allclose(M[:, 4], om * c * (1 - np.exp(-s)), rtol=1e-12)   # m_oc_1
    np.testing.assert_allclose(M[:, 7], -U * (1 - np.exp(-s / 4)), rtol=1e-12)   # m_ut_4
    loaded = storage.load_model(_saved(m, tmp_path / "m"))
    assert tuple(loaded.memory) == m.memory and loaded.n_memory == 10
    with pytest.raises(ParameterError, match="memory must be"):
        WagnerRidge(memory=("w", "un")).fit(series)


def test_sklearn_idiom(fitted):
    m = WagnerRidge(taus=(0.5, 3.0), reynolds=False)
    assert repr(m) == "WagnerRidge(reynolds=False, taus=(0.5, 3.0))"
    with pytest.raises(ParameterError, match="features"):
        WagnerRidge(features="splines").fit([])
    c = clone(fitted)
    assert c.get_params() == fitted.get_params() and not c.is_fitted
    with pytest.raises(ParameterError, match="taus"):
        WagnerRidge(taus=(2.0, 1.0)).fit([])


def test_recovers_its_own_kind_from_noise_free_histories(series, fitted, tmp_path):
    """Forces generated by a known wagner-ridge model are fitted back to R² ≈ 1 on a run left out."""
    from surrogate.fit import predictions, score
    from synthetic import write_run

    truth = WagnerRidge(taus=(1.0, 4.0), ridge=0.0)
    truth.coef_ = {t: np.where(np.arange(v.size) % 5 == 0, v, 0.0) for t, v in fitted.coef_.items()}
    truth.ridge_, truth.feature_names_, truth.bounds_ = fitted.ridge_, fitted.feature_names_, None
    runs = [write_run(tmp_path / f"r{i}", m, truth, cycles=3, steps_per_cycle=120, A=A, alpha_m=al)
            for i, (m, A, al) in enumerate((("straight", 2.5e-3, 45.0), ("figure8", 3.5e-3, 30.0),
                                             ("ueno", 2.0e-3, 60.0), ("elliptical", 3.0e-3, 40.0)))]
    tr = read_training_runs(runs)
    ser = [to_series(r, 1) for r in tr]
    model = WagnerRidge(taus=(1.0, 4.0), ridge=1e-9).fit(ser[:3])
    s = score(predictions("w", model, tr[3], ser[3]))
    assert s["CL_R2"] > 0.999 and s["CD_R2"] > 0.999


def test_nested_selection_final_model_is_the_plain_fit(series):
    res = nested_loto(series, candidates=({"taus": (1.0, 4.0), "reynolds": True},
                                          {"taus": (0.5, 2.0), "reynolds": False}))
    assert len(res.outer) == len(series)
    plain = WagnerRidge(**res.params).fit(series)
    assert plain.ridge_ == res.ridge
    st = random_states(100)
    a, b = res.model.forces(st), plain.forces(st)
    for k in ("F_t", "F_n", "M"):  # same solution up to the conditioning of the normal equations
        np.testing.assert_allclose(getattr(a, k), getattr(b, k), rtol=0, atol=1e-6 * np.abs(getattr(b, k)).max())


def test_memory_stays_within_its_inputs_and_forces_are_bounded(fitted):
    """The lags are contractive: along a random history every memory lies inside the range of its input."""
    rng = np.random.default_rng(5)
    n = 3000
    st = SectionState(u_t=rng.uniform(-5, 5, n), u_n=rng.uniform(-5, 5, n), a_t=rng.normal(0, 1e4, n),
                      a_n=rng.normal(0, 1e4, n), Omega=rng.normal(0, 3e3, n), Omega_dot=rng.normal(0, 3e6, n),
                      chord=7e-4, pivot=0.25, rho=1.225, nu=1.46e-5)
    M = _memory_series(state_matrix(st), 2e-5, np.array([1.0, 4.0]), memory_sources(MEMORY_INPUTS))
    assert np.abs(M[:, :4]).max() <= 5 * math.sqrt(2) and M[:, 4:].min() >= 0 and M[:, 4:].max() <= 5 * math.sqrt(2)
    F = fitted.evaluate_history(st, 2e-5)
    assert np.all(np.isfinite(F.F_n)) and np.all(np.isfinite(F.M))


def _saturated_forces_numpy(model, st, mem):
    """The saturated readout written out in numpy from the docstring of ``WagnerRidge(saturate=True)``
    (an independent implementation of the compiled kernel): mid-chord state, atoms a → V·clip(a/V),
    degree-2 atoms b → V²·clip(b/V²), r → clip(r), then F = ½ρc Σ coef·f, M_p = M_½ − d F_n."""
    lo, hi = model.saturation_box()
    k = model.n_memory
    c, p, rho, nu = st.chord, st.pivot, st.rho, st.nu
    d = (0.5 - p) * c
    ut, un, at, an, om, omd = st.u_t, st.u_n + st.Omega * d, st.a_t, st.a_n + st.Omega_dot * d, st.Omega, st.Omega_dot
    w = np.hypot(ut, un)
    atoms = [ut, un, w, om * c, (ut**2 - un**2) / w, -2 * un * ut / w, np.abs(ut), np.abs(un)] + list(mem)
    acc = [at * c, an * c, omd * c * c]
    V2 = ut**2 + un**2 + (om * c) ** 2 + np.sum(mem**2, axis=0) + sum(np.abs(x) for x in acc)
    V = np.sqrt(V2)
    atoms = [V * np.clip(a / V, lo[i], hi[i]) for i, a in enumerate(atoms)]
    acc = [V2 * np.clip(b / V2, lo[8 + k + i], hi[8 + k + i]) for i, b in enumerate(acc)]
    r = np.clip(1 / np.sqrt(1 + np.maximum(mem[-1], 0) * c / nu), lo[11 + k], hi[11 + k])
    out = {}
    for t, (names, idx) in model._tables().items():
        tot = 0.0
        for (i, j, re), cf in zip(idx, model.coef_[t]):
            f = atoms[i] * atoms[j] if i >= 0 else acc[-1 - i]
            tot = tot + cf * f * (r if re else 1.0)
        out[t] = 0.5 * rho * c * tot
    return out["C_t"], out["C_n"], out["C_m"] * c - d * out["C_n"]


def test_saturation_changes_nothing_on_the_training_rows_and_is_the_documented_clip(series, fitted):
    """Inside the training box the saturated readout is the fitted one (to round-off); on states far
    outside it (accelerations ×10³, pitch rates ×10², tiny chords, memories off their inputs) the
    compiled kernel gives the documented clip, computed independently in numpy, and differs from the
    unsaturated readout."""
    raw = clone(fitted).set_params(saturate=False)
    raw.coef_, raw.ridge_, raw.feature_names_, raw.bounds_ = fitted.coef_, fitted.ridge_, fitted.feature_names_, None
    for s in series:
        a, b = fitted.evaluate_history(s.states, s.dt), raw.evaluate_history(s.states, s.dt)
        for key in ("F_t", "F_n", "M"):
            x, y = getattr(a, key)[s.keep], getattr(b, key)[s.keep]
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-9 * np.abs(y).max())
    rng = np.random.default_rng(11)
    n = 400
    st = SectionState(u_t=rng.uniform(-3, 3, n), u_n=rng.uniform(-3, 3, n), a_t=rng.normal(0, 1e7, n),
                      a_n=rng.normal(0, 1e7, n), Omega=rng.normal(0, 1e6, n), Omega_dot=rng.normal(0, 1e9, n),
                      chord=rng.uniform(5e-5, 1e-3, n), pivot=rng.uniform(0, 1, n), rho=1.225, nu=1.5e-5)
    mem = rng.uniform(-3, 3, (fitted.n_memory, n))
    mem[-len(fitted.taus):] = np.abs(mem[-len(fitted.taus):])
    F, G = fitted.forces(st, mem), raw.forces(st, mem)
    for key, ref in zip(("F_t", "F_n", "M"), _saturated_forces_numpy(fitted, st, mem)):
        np.testing.assert_allclose(getattr(F, key), ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
        assert np.abs(getattr(G, key) - ref).max() > 0.1 * np.abs(ref).max(), key


def test_lag_rate_is_capped_at_the_training_range(fitted):
    """A strip of 0.05 mm chord at 5 m/s would lag over 2.5 µs (RK4 at 100 steps per 218 Hz beat is
    unstable beyond λh = 2.8); the rate (|w| + ν/c)/c saturates at the training maximum instead."""
    lo, hi = fitted.saturation_box()
    st = SectionState(u_t=-5.0, u_n=0.0, a_t=0.0, a_n=0.0, Omega=0.0, Omega_dot=0.0, chord=5e-5, pivot=0.5,
                      rho=1.225, nu=1.5e-5)
    rate = np.ravel(fitted.memory_rate(st, np.zeros(fitted.n_memory)))
    nt = len(fitted.taus)
    # dm_w/dt = λ (|w| − m_w) with λ = rate/τ and m_w = 0
    np.testing.assert_allclose(rate[2 * nt:], hi[-1] / np.array(fitted.taus) * 5.0, rtol=1e-12)
    assert hi[-1] < 5.0 / 5e-5 / 10


@pytest.fixture(scope="module", params=["wagner-ridge", "wagner-ridge-steady"])
def shipped(request):
    """A shipped wagner-ridge fit, loaded once (its generated kernel compiles once per load)."""
    from surrogate.registry import get_model

    return request.param, get_model(request.param)


@pytest.mark.parametrize("n", range(1, 7))
def test_flight_cases_do_not_diverge_with_the_shipped_vpm_model(n, shipped):
    """The shipped wagner-ridge (fitted to the vpm flight sweep, saturated) flies every case for
    ten wingbeats with finite loads (unsaturated, a four-lag fit of the vpm runs diverged within 4 steps:
    RK4 on the 0.07 mm tip strip's lag; the full 0.25 s is measured by the benchmark)."""
    from flightsim.cases import case
    from flightsim.flight import fly

    name, model = shipped
    res = fly(case(n), model, duration=10 / 218.0)
    assert res.meta["stop_reason"] == "duration"
    assert np.all(np.isfinite(res.history[["Fx_b", "Fy_b", "Fz_b"]].to_numpy()))
    # issue 12 item 5: the flight lies inside the card's range of validity (fly warns above 5 %); measured
    # 0.4-1.4 % of strip evaluations outside, all for an instantaneous Re above the trained 188
    from flightsim.validity import outside_validity
    from surrogate.registry import MODELS_DIR

    validity = json.loads((MODELS_DIR / name / "card.json").read_text())["validity"]
    out = outside_validity(case(n), res.history, validity)
    assert out["fraction_outside"] < 0.05, out
    assert out["by_check"]["pivot"] == 0.0


def _saved(fitted, folder):
    card = {"name": "t", "kind": fitted.kind, "created_utc": "", "code_version": ""}
    files = storage.serialise(fitted)
    folder.mkdir()
    for k, v in files.items():
        (folder / k).write_bytes(v)
    import hashlib
    (folder / storage.CARD_JSON).write_text(json.dumps({**card, "files": {k: hashlib.sha256(v).hexdigest()
                                                                           for k, v in files.items()}}))
    return folder


def test_storage_round_trip_and_refusals(fitted, tmp_path):
    import hashlib

    good = _saved(fitted, tmp_path / "good")
    loaded = storage.load_model(good)
    st = random_states(20)
    np.testing.assert_array_equal(loaded.forces(st).F_n, fitted.forces(st).F_n)
    # non-finite coefficient, hash updated so only the NaN is wrong
    bad = _saved(fitted, tmp_path / "nan")
    doc = json.loads((bad / "model.json").read_text())
    first = next(iter(doc["coefficients"]["C_n"]))
    doc["coefficients"]["C_n"][first] = float("nan")
    data = json.dumps(doc).encode()
    (bad / "model.json").write_bytes(data)
    card = json.loads((bad / "card.json").read_text())
    card["files"]["model.json"] = hashlib.sha256(data).hexdigest()
    (bad / "card.json").write_text(json.dumps(card))
    with pytest.raises(storage.UnsafeModelFile, match="non-finite"):
        storage.load_model(bad)
    # a symlinked model file
    link = _saved(fitted, tmp_path / "link")
    (tmp_path / "elsewhere.json").write_bytes((link / "model.json").read_bytes())
    (link / "model.json").unlink()
    os.symlink(tmp_path / "elsewhere.json", link / "model.json")
    with pytest.raises(storage.UnsafeModelFile, match="symbolic link"):
        storage.load_model(link)
    # a listed path that leaves the folder
    esc = _saved(fitted, tmp_path / "escape")
    card = json.loads((esc / "card.json").read_text())
    card["files"]["../elsewhere.json"] = "0" * 64
    (esc / "card.json").write_text(json.dumps(card))
    with pytest.raises(storage.UnsafeModelFile, match="leaves the model folder"):
        storage.load_model(esc)
    assert issubclass(storage.UnsafeModelFile, ParameterError)


def test_cfd2d_writes_the_state_columns_of_the_protocol():
    import cfd2d

    p = cfd2d.make_problem("straight")
    assert tuple(cfd2d.section_state(p, np.linspace(0, 0.01, 5))) == STATE_FIELDS[:6]


def test_section_state_columns_are_defined_once():
    """The writer (cfd2d), its history schema and the reader (surrogate) share one tuple object."""
    import importlib

    problem, simulate = (importlib.import_module(f"cfd2d.{m}") for m in ("problem", "simulate"))
    reader, section = (importlib.import_module(f"surrogate.{m}") for m in ("io", "section"))
    assert section.STATE_FIELDS is problem.STATE_FIELDS
    assert simulate.SECTION_COLUMNS is problem.STATE_FIELDS
    assert set(problem.STATE_FIELDS) <= set(simulate.HISTORY_COLUMNS)
    assert set(problem.STATE_FIELDS) <= set(reader.REQUIRED_COLUMNS)
