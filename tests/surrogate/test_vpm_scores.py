"""Regression bands of the shipped wagner-ridge (fitted to data/sweeps/vpm/flight24) on vpm runs.

Issue-12 targets on every held-out run: C_L R² ≥ 0.9, C_D R² ≥ 0.95, |cycle-mean C_L error| ≤ 5 %.
Where they are missed the bands hold the measured figures (margin 0.02 in R², 2 points in the mean
error), so a change that makes the model worse fails and one that meets a target shows. Two sets of
held-out runs:

* the four study trajectories (data/sweeps/vpm/study4, never trained on): the shipped model itself
  (and `qs-ridge-study`, the former default: qs-ridge trained on vpm runs of these same trajectories, not held out);
* the sweep (leave-one-trajectory-out): the shipped candidate and penalties refitted on the other
  runs (exact ridge on per-run Gram matrices), scored on the run left out.

Where the model beats a baseline (Dickinson 1999, Sane 2002, Wang 2004) on a run and metric, the
test asserts that it still does; the cases where it does not are listed in MEASURED only.
"""
from pathlib import Path

import pytest

from surrogate.baselines import BASELINES
from surrogate.fit import predictions, score, to_series
from surrogate.io import read_training_runs
from surrogate.registry import get_model
from surrogate.selection import fitted_model, grams
from surrogate.wagner import TARGETS

DATA = Path(__file__).resolve().parents[2] / "data" / "sweeps" / "vpm"
SHIPPED = "wagner-ridge"
MARGIN_R2, MARGIN_ERR = 0.02, 0.02
ISSUE = "targets: C_L R² 0.9, C_D R² 0.95, mean C_L 5 %"

#: measured 2026-12-18 (card wingbeat/data/models/wagner-ridge, the 24 flight24 runs):
#: run -> (C_L R², C_D R², C_L mean rel. error)
MEASURED_TEST = {'elliptical': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                          'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                          'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                'model': (0.647, 0.904, -0.021)},
                 'figure8': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                       'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                       'wang2004': ('CD_R2',)},
                             'model': (0.636, 0.943, 0.357)},
                 'straight': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2')},
                              'model': (0.519, 0.924, -0.116)},
                 'ueno': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                    'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                    'wang2004': ('CL_R2', 'CD_R2')},
                          'model': (0.695, 0.945, 0.214)}}
#: leave-one-trajectory-out over the sweep with the shipped candidate and penalties
MEASURED_LOTO = {'elliptical-596ad3619e40acf8': {'beats': {'dickinson1999': ('CD_R2',),
                                                           'sane2002': ('CD_R2',),
                                                           'wang2004': ('CD_R2', 'CL_mean_rel_err')},
                                                 'model': (0.212, 0.944, 0.195)},
                 'elliptical-8864c31073cce42a': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                                                           'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                                           'wang2004': ('CL_R2',)},
                                                 'model': (0.291, 0.786, 0.661)},
                 'elliptical-8f9794e2f308e56b': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                           'sane2002': ('CD_R2',),
                                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                                 'model': (0.387, 0.781, 0.721)},
                 'elliptical-af6ce3ffd7b5a0e6': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                                 'model': (0.7, 0.896, -0.007)},
                 'elliptical-b687b87a9e4744ee': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                           'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                                 'model': (0.255, 0.705, 0.136)},
                 'elliptical-fd1a24769cb03b9c': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                           'wang2004': ('CD_R2', 'CL_mean_rel_err')},
                                                 'model': (0.458, 0.856, 0.063)},
                 'figure8-1c787e5f52f37193': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                        'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                                        'wang2004': ('CD_R2',)},
                                              'model': (0.495, 0.865, 0.33)},
                 'figure8-2312303b1c12c3a4': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                              'model': (0.199, 0.897, -0.323)},
                 'figure8-5313a55bcea6b009': {'beats': {'dickinson1999': (), 'sane2002': (), 'wang2004': ()},
                                              'model': (0.242, 0.792, 0.398)},
                 'figure8-9fcc33ec99878d15': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                              'model': (0.562, 0.759, -0.128)},
                 'figure8-a35d450e06af892b': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                              'model': (0.657, 0.901, -0.274)},
                 'figure8-bf1de91d098ebe66': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                        'sane2002': (),
                                                        'wang2004': ('CL_R2', 'CL_mean_rel_err')},
                                              'model': (0.457, 0.706, -10.268)},
                 'straight-0aaed701a578427d': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                         'wang2004': ('CD_R2', 'CL_mean_rel_err')},
                                               'model': (0.332, 0.946, -0.249)},
                 'straight-7330c3c8c8f04d57': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                         'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                                         'wang2004': ('CL_R2', 'CD_R2')},
                                               'model': (0.554, 0.937, 1.005)},
                 'straight-9754f182322ea313': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                         'sane2002': ('CD_R2',),
                                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                               'model': (0.436, 0.906, -0.106)},
                 'straight-abb7caa00a751031': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                                                         'sane2002': (),
                                                         'wang2004': ('CD_R2',)},
                                               'model': (0.409, 0.692, 0.257)},
                 'straight-e56aaaa39ba8ebd5': {'beats': {'dickinson1999': ('CD_R2',),
                                                         'sane2002': ('CD_R2',),
                                                         'wang2004': ('CD_R2',)},
                                               'model': (0.529, 0.899, -0.573)},
                 'straight-f3c4b071af9467cb': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                               'model': (-0.487, 0.932, -0.37)},
                 'ueno-0564aa7c9152b254': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                           'model': (0.692, 0.855, 0.109)},
                 'ueno-127a1ec301827f42': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                           'model': (0.686, 0.936, 0.33)},
                 'ueno-25bfa835b36a3470': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'wang2004': ('CL_R2', 'CD_R2')},
                                           'model': (0.468, 0.932, 0.187)},
                 'ueno-4b3a4794c2c51e2a': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'sane2002': ('CL_R2', 'CD_R2'),
                                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                           'model': (0.307, 0.931, 0.052)},
                 'ueno-629b59bd16ae7d7c': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                           'model': (0.595, 0.944, -0.128)},
                 'ueno-ecc9c87f4885ac2c': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                           'model': (0.424, 0.863, -0.011)}}


def _baseline_scores(runs, series):
    return {(name, r.name): score(predictions(name, BASELINES[name](), r, s))
            for name in sorted(BASELINES) for r, s in zip(runs, series)}


def _beats(own, base):
    return {"CL_R2": own["CL_R2"] > base["CL_R2"], "CD_R2": own["CD_R2"] > base["CD_R2"],
            "CL_mean_rel_err": abs(own["CL_mean_rel_err"]) < abs(base["CL_mean_rel_err"])}


def study_scores():
    model = get_model(SHIPPED)
    runs = read_training_runs([DATA / "study4"])
    series = [to_series(r, 1) for r in runs]
    own = {r.name: score(predictions(SHIPPED, model, r, s)) for r, s in zip(runs, series)}
    return own, _baseline_scores(runs, series)


def loto_scores():
    model = get_model(SHIPPED)
    runs = read_training_runs([DATA / "flight24"])
    series = [to_series(r, 1) for r in runs]
    proto = type(model)(**model.get_params())
    Gs = grams(proto, series)
    names = {t: proto._tables()[t][0] for t in TARGETS}
    params = {k: model.get_params()[k] for k in ("taus", "reynolds", "features", "memory")}
    own = {}
    for o, (r, s) in enumerate(zip(runs, series)):
        m = fitted_model(params, Gs, [i for i in range(len(runs)) if i != o], model.ridge_, names)
        own[r.name] = score(predictions("w", m, r, s))
    return own, _baseline_scores(runs, series)


@pytest.fixture(scope="module")
def study():
    return study_scores()


@pytest.fixture(scope="module")
def loto():
    return loto_scores()


def assert_in_band(scores, measured, run):
    own, base = scores
    cl, cd, err = measured[run]["model"]
    s = own[run]
    assert s["CL_R2"] >= cl - MARGIN_R2, f"{run}: C_L R² {s['CL_R2']:.3f} below its band {cl - MARGIN_R2:.3f} ({ISSUE})"
    assert s["CD_R2"] >= cd - MARGIN_R2, f"{run}: C_D R² {s['CD_R2']:.3f} below its band {cd - MARGIN_R2:.3f} ({ISSUE})"
    assert abs(s["CL_mean_rel_err"]) <= abs(err) + MARGIN_ERR, (
        f"{run}: mean C_L error {s['CL_mean_rel_err']:+.3f} outside its band ±{abs(err) + MARGIN_ERR:.3f} ({ISSUE})")
    for name in sorted(BASELINES):
        now = _beats(s, base[(name, run)])
        for metric in measured[run]["beats"].get(name, ()):
            assert now[metric], f"{run}: no longer better than {name} in {metric} (issue 12: beat every baseline)"


@pytest.mark.parametrize("run", sorted(MEASURED_TEST))
def test_study_trajectory_scores_stay_in_their_band(study, run):
    assert_in_band(study, MEASURED_TEST, run)


@pytest.mark.parametrize("run", sorted(MEASURED_LOTO))
def test_sweep_leave_one_out_scores_stay_in_their_band(loto, run):
    assert_in_band(loto, MEASURED_LOTO, run)


def measured_tables():
    """The MEASURED_* dictionaries as this code computes them (to refresh the bands after a refit)."""
    out = {}
    for key, fx in (("MEASURED_TEST", study_scores), ("MEASURED_LOTO", loto_scores)):
        own, base = fx()
        out[key] = {run: {"model": tuple(round(float(s[k]), 3) for k in ("CL_R2", "CD_R2", "CL_mean_rel_err")),
                          "beats": {b: tuple(k for k, v in _beats(s, base[(b, run)]).items() if v)
                                    for b in sorted(BASELINES)}}
                    for run, s in own.items()}
    return out
