"""Nested leave-one-trajectory-out model selection and validation of :class:`surrogate.wagner.WagnerRidge`.

Outer loop: each training run in turn is held out. Inner loop, on the other
runs only: every candidate (lag lengths, Reynolds factor) and every ridge
penalty is scored by leave-one-run-out squared error of the section
coefficients (exact ridge solutions from per-run Gram matrices, features
scaled to unit RMS over the inner runs); the candidate with the least summed
relative error over the three targets wins, with its best penalty per target.
That model, refitted on all inner runs, predicts the held-out run, which it has
never seen in fitting or in selection. The final model is selected the same
way on all runs (one level less) and is what ships; test runs (the study
trajectories) are scored only by it, never trained on.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from cfd2d.errors import ParameterError
from surrogate.wagner import RIDGE_GRID, TARGETS, WagnerRidge, training_bounds

#: Candidates searched by default: lag lengths (chords), the Reynolds factor and the feature set.
#: The all-products sets made flights of cases 1-6 diverge before the readout was saturated
#: (2026-12-18); saturated (WagnerRidge.saturate, the default) they fly, and are searched again.
CANDIDATES = (
    {"taus": (0.5, 2.0, 8.0), "reynolds": True, "features": "physics"},
    {"taus": (0.5, 2.0, 8.0), "reynolds": False, "features": "physics"},
    {"taus": (1.0, 4.0), "reynolds": True, "features": "physics"},
    {"taus": (0.3, 1.0, 3.0, 10.0), "reynolds": True, "features": "physics"},
    {"taus": (2.0,), "reynolds": False, "features": "physics"},
    {"taus": (2.0,), "reynolds": True, "features": "products"},
    {"taus": (1.0, 4.0), "reynolds": True, "features": "products"},
)

#: All products over three lags: 9 memory states and ≈ 150 products, so a flight runs ≈ 20 % slower
#: than with two lags (390-410 against 490-510 asymmetric wingbeats per CPU-second, case 3, same
#: session, 2026-12-18), below issue 12's 500. On the 72 training runs of the shipped default its
#: leave-one-trajectory-out median C_L R² was 0.585 against 0.581 for two lags, a tie, so it is
#: left out of the default search (docs/decisions.md, "Surrogate (session 5)"):
#: ``fit_nested(runs, test, candidates=CANDIDATES + SLOW_CANDIDATES)``.
SLOW_CANDIDATES = (
    {"taus": (0.5, 2.0, 8.0), "reynolds": True, "features": "products"},
)

#: Lags of further inputs (Ωc, u_t; WagnerRidge.memory), searched with CANDIDATES on the 24 flight24
#: runs (2026-12-18, docs/decisions.md "Surrogate (session 5)"): nested LOTO picked (u_n, |w| sin 2α,
#: Ωc, |w|) but its held-out C_L R² was higher on 12 of 24 sweep runs and lower on all four study
#: runs, so they are not in the default search. Kept to reproduce that comparison:
#: ``fit_nested(runs, test, candidates=CANDIDATES + MEMORY_CANDIDATES)``.
MEMORY_CANDIDATES = (
    {"taus": (1.0, 4.0), "reynolds": True, "features": "products", "memory": ("un", "s2", "oc", "w")},
    {"taus": (1.0, 4.0), "reynolds": True, "features": "products", "memory": ("un", "s2", "oc", "ut", "w")},
    {"taus": (2.0,), "reynolds": True, "features": "products", "memory": ("un", "s2", "oc", "w")},
)

#: The shipped default's hyperparameters plus the co-rotating lag of the velocity pair ("uvec",
#: surrogate.wagner) at the same lags: fixed, not searched (only the ridge penalties are chosen, by
#: the inner LOTO). Measured: docs/surrogate.md, "Co-rotating lag";
#: shipped as wingbeat/data/models/wagner-ridge-corot.
COROT_CANDIDATES = (
    {"taus": (1.0, 4.0), "reynolds": True, "features": "products", "memory": ("un", "s2", "uvec", "w")},
)

#: The candidate lists of ``wingbeat fit --search``: "standard" (the default search, the fast kernels),
#: "wide" (also the slower three-lag products and the lags of further inputs) and "corot" (the fixed
#: co-rotating-lag model, COROT_CANDIDATES).
SEARCHES = {"standard": CANDIDATES, "wide": CANDIDATES + SLOW_CANDIDATES + MEMORY_CANDIDATES,
            "corot": COROT_CANDIDATES}


@dataclass
class Grams:
    """Per run and target: XᵀX, Xᵀy, yᵀy, row count (unscaled weighted features)."""

    G: dict
    b: dict
    yy: dict
    n: dict
    bounds: tuple = None


def grams(model: WagnerRidge, series) -> list[Grams]:
    rows = model.design_rows(series)
    out = []
    for r in rows:
        out.append(Grams(G={t: r[t][0].T @ r[t][0] for t in TARGETS}, b={t: r[t][0].T @ r[t][1] for t in TARGETS},
                         yy={t: float(r[t][1] @ r[t][1]) for t in TARGETS}, n={t: len(r[t][1]) for t in TARGETS},
                         bounds=r["bounds"]))
    return out


def _solve(Gs: list[Grams], use: list[int], t: str, lam: float):
    """Ridge weights (unscaled feature units) on runs ``use`` and the scale used."""
    G = sum(Gs[i].G[t] for i in use)
    b = sum(Gs[i].b[t] for i in use)
    n = sum(Gs[i].n[t] for i in use)
    scale = np.sqrt(np.diag(G) / n)
    scale = np.where(scale > 0, scale, 1.0)
    Gsc = G / np.outer(scale, scale) + lam * n * np.eye(G.shape[0])
    return np.linalg.solve(Gsc, b / scale) / scale


def inner_errors(Gs: list[Grams], use: list[int], grid=RIDGE_GRID) -> dict[str, np.ndarray]:
    """Per target: leave-one-run-out SSE over ``use`` for each penalty of ``grid``, relative to Σ y²."""
    out = {}
    for t in TARGETS:
        G_all = sum(Gs[i].G[t] for i in use)
        b_all = sum(Gs[i].b[t] for i in use)
        n_all = sum(Gs[i].n[t] for i in use)
        yy_all = sum(Gs[i].yy[t] for i in use)
        errs = np.zeros(len(grid))
        for g in use:
            G, b, n = G_all - Gs[g].G[t], b_all - Gs[g].b[t], n_all - Gs[g].n[t]
            scale = np.sqrt(np.diag(G) / n)
            scale = np.where(scale > 0, scale, 1.0)
            Gsc = G / np.outer(scale, scale)
            Gg = Gs[g].G[t] / np.outer(scale, scale)
            bg = Gs[g].b[t] / scale
            for k, lam in enumerate(grid):
                w = np.linalg.solve(Gsc + lam * n * np.eye(G.shape[0]), b / scale)
                errs[k] += Gs[g].yy[t] - 2 * w @ bg + w @ Gg @ w
        out[t] = errs / yy_all
    return out


def select(all_grams: list[list[Grams]], use: list[int], candidates, grid=RIDGE_GRID):
    """(index of the best candidate, {target: penalty}, table of inner errors) on runs ``use``."""
    rows, best = [], None
    for c, Gs in enumerate(all_grams):
        errs = inner_errors(Gs, use, grid)
        lam = {t: float(grid[int(np.argmin(errs[t]))]) for t in TARGETS}
        total = float(sum(errs[t].min() for t in TARGETS))
        rows.append({"candidate": c, "inner_rel_sse": total, **{f"rel_sse_{t}": float(errs[t].min()) for t in TARGETS}})
        if best is None or total < best[0]:
            best = (total, c, lam)
    return best[1], best[2], pd.DataFrame(rows)


def fitted_model(params: dict, Gs: list[Grams], use: list[int], lam: dict, names: dict) -> WagnerRidge:
    m = WagnerRidge(ridge="auto", **params)
    m.coef_ = {t: _solve(Gs, use, t, lam[t]) for t in TARGETS}
    m.ridge_ = dict(lam)
    m.feature_names_ = names
    m.bounds_ = training_bounds(Gs, use, m._validated(), m._memory())
    m._kernel = m._batch_kernel = m._args_cache = None
    return m


@dataclass
class NestedResult:
    """model: selected and fitted on all runs; params: its candidate; outer: per held-out run the
    candidate chosen on the others and the fitted model; inner: the selection table of the final model."""

    model: WagnerRidge
    params: dict
    ridge: dict
    outer: list
    inner: pd.DataFrame
    candidates: tuple = CANDIDATES


def nested_loto(series, candidates=CANDIDATES, grid=RIDGE_GRID, validate: bool = True) -> NestedResult:
    """Nested leave-one-trajectory-out selection (module docstring) over ``series``."""
    if len(series) < 3:
        raise ParameterError(f"nested leave-one-trajectory-out needs >= 3 runs, got {len(series)}")
    cands = [dict(c) for c in candidates]
    protos = [WagnerRidge(**c) for c in cands]
    all_grams = [grams(p, series) for p in protos]
    names = [{t: p._tables()[t][0] for t in TARGETS} for p in protos]
    idx = list(range(len(series)))
    outer = []
    if validate:
        for o in idx:
            use = [i for i in idx if i != o]
            c, lam, _ = select(all_grams, use, cands, grid)
            outer.append({"held_out": o, "candidate": c, "params": cands[c], "ridge": lam,
                          "model": fitted_model(cands[c], all_grams[c], use, lam, names[c])})
    c, lam, table = select(all_grams, idx, cands, grid)
    model = fitted_model(cands[c], all_grams[c], idx, lam, names[c])
    return NestedResult(model=model, params=cands[c], ridge=lam, outer=outer, inner=table, candidates=tuple(cands))


# ------------------------------------------------------------------------------ fit + validate

#: The surrogate issue's targets on every held-out run (issue 12, item 3).
TARGETS_ISSUE = {"CL_R2_min": 0.90, "CL_R2_goal": 0.95, "CD_R2_min": 0.95, "CL_mean_rel_err_max": 0.05}


@dataclass
class NestedFit:
    """The shipped model and every score behind it.

    validation: outer leave-one-trajectory-out scores of the model and of the baselines per
    training run; test: scores on the test runs (never trained on) of the final model and the
    baselines; predictions: the held-out and test histories; ceilings: R²_phase per run."""

    nested: NestedResult
    runs: list
    test_runs: list
    drop_cycles: int
    validation: pd.DataFrame
    test: pd.DataFrame
    predictions: pd.DataFrame
    ceilings: pd.DataFrame

    @property
    def model(self) -> WagnerRidge:
        return self.nested.model


def ceiling(run, series) -> dict:
    """R²_phase of the solver's C_L and C_D over the scored rows (:func:`surrogate.metrics.periodicity`)."""
    from surrogate import metrics

    h = run.history[series.keep]
    q = 0.5 * h["rho"] * float(run.manifest["U_ref"]) ** 2 * h["chord"]
    out = {"run": run.name}
    for key, col in (("CL", "Fy"), ("CD", "Fx")):
        out[f"{key}_R2_phase"] = metrics.periodicity(h[col] / q, h["cycle"])["R2_phase"]
    return out


def fit_nested(runs, test_runs=(), *, drop_cycles: int = 1, candidates=CANDIDATES, validate: bool = True) -> NestedFit:
    """Nested LOTO over ``runs``, the final model on all of them, scored also on ``test_runs``."""
    from surrogate.fit import _table, baseline_predictions, predictions, to_series

    series = [to_series(r, drop_cycles) for r in runs]
    test_series = [to_series(r, drop_cycles) for r in test_runs]
    nested = nested_loto(series, candidates, validate=validate)
    kind = WagnerRidge.kind
    held = [predictions(kind, o["model"], runs[o["held_out"]], series[o["held_out"]]) for o in nested.outer]
    base = baseline_predictions(runs, series) if validate else []
    test = [predictions(kind, nested.model, r, s) for r, s in zip(test_runs, test_series)]
    test_base = baseline_predictions(list(test_runs), test_series) if test_runs else []
    validation = _table(held + base) if held else pd.DataFrame()
    if not validation.empty:
        chosen = {runs[o["held_out"]].name: o["candidate"] for o in nested.outer}
        validation["candidate"] = [chosen.get(r) if m == kind else None
                                   for m, r in zip(validation["model"], validation["run"])]
    test_table = _table(test + test_base) if test else pd.DataFrame()
    preds = [p.assign(split="held_out") for p in held + base] + [p.assign(split="test") for p in test + test_base]
    ceilings = pd.DataFrame([ceiling(r, s) for r, s in zip(list(runs) + list(test_runs), series + test_series)])
    return NestedFit(nested=nested, runs=list(runs), test_runs=list(test_runs), drop_cycles=int(drop_cycles),
                     validation=validation, test=test_table,
                     predictions=pd.concat(preds, ignore_index=True) if preds else pd.DataFrame(),
                     ceilings=ceilings)


def targets_check(table: pd.DataFrame, kind: str = WagnerRidge.kind) -> pd.DataFrame:
    """Per run: the issue-12 targets and the comparison with each baseline (True = met)."""
    from surrogate.baselines import BASELINES

    if table.empty:
        return pd.DataFrame()
    own = table[table["model"] == kind].set_index("run")
    rows = []
    for run, r in own.iterrows():
        row = {"run": run, "CL_R2": r["CL_R2"], "CD_R2": r["CD_R2"], "CL_mean_rel_err": r["CL_mean_rel_err"],
               "CL_R2_ge_0.9": bool(r["CL_R2"] >= TARGETS_ISSUE["CL_R2_min"]),
               "CD_R2_ge_0.95": bool(r["CD_R2"] >= TARGETS_ISSUE["CD_R2_min"]),
               "CL_mean_within_5pct": bool(abs(r["CL_mean_rel_err"]) <= TARGETS_ISSUE["CL_mean_rel_err_max"])}
        beats = True
        for b in sorted(BASELINES):
            d = table[(table["model"] == b) & (table["run"] == run)]
            if d.empty:
                continue
            d = d.iloc[0]
            beats &= bool(r["CL_R2"] > d["CL_R2"] and r["CD_R2"] > d["CD_R2"]
                          and abs(r["CL_mean_rel_err"]) < abs(d["CL_mean_rel_err"]))
        row["beats_all_baselines"] = bool(beats)
        rows.append(row)
    return pd.DataFrame(rows)
