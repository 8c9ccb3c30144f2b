"""Steady translation: the section models against vpm runs of ramped starts at fixed angle of attack.

data/sweeps/vpm/steady12s1 is 12 samples (seed 1) of data/sweeps/steady.toml (α 2-90°, Re 50-260,
16 chords of travel), never trained on; wagner-ridge-steady was trained on the 24 runs of seed 0
(steady24) besides the 72 flapping runs. The figure is the late-time mean (travel 10-16 chords,
after the start-up and the dynamic-stall transient) of C_L and C_D, its relative error against the
solver's, medians over the runs. Measured values are held as regression bands (margin 0.02); the
comparisons the test asserts are the ones the measurement showed.
"""
from pathlib import Path

import numpy as np
import pytest

from surrogate.baselines import BASELINES
from surrogate.fit import predictions, to_series
from surrogate.io import read_training_runs
from surrogate.registry import get_model

DATA = Path(__file__).resolve().parents[2] / "data" / "sweeps" / "vpm" / "steady12s1"
#: chords of travel after which a run counts as steady translation
LATE = 10.0
#: measured 2026-12-21: median |late mean C_L error|, |late mean C_D error|
MEASURED = {"default": (0.344, 0.157), "wagner-ridge-steady": (0.060, 0.031),
            "dickinson1999": (0.507, 0.252), "sane2002": (0.507, 0.252), "wang2004": (0.137, 0.087),
            # measured 2026-12-22: worse than the default here (flapping-only training; docs/surrogate.md)
            "wagner-ridge-corot": (0.579, 0.423)}
MODELS = ("default", "wagner-ridge-steady", "wagner-ridge-corot")


def late_errors(name, model, runs):
    """(median |ΔC_L|/C_L, median |ΔC_D|/C_D) of the late-time means over the runs."""
    el, ed = [], []
    for r in runs:
        p = predictions(name, model, r, to_series(r, 1))
        late = r.history["t_conv"].to_numpy() >= LATE
        cl, cd = p["CL_solver"][late].mean(), p["CD_solver"][late].mean()
        el.append(abs(p["CL_model"][late].mean() / cl - 1))
        ed.append(abs(p["CD_model"][late].mean() / cd - 1))
    return float(np.median(el)), float(np.median(ed))


@pytest.fixture(scope="module")
def errors():
    runs = read_training_runs([DATA])
    assert len(runs) == 12 and {r.manifest["motion"] for r in runs} == {"impulsive"}
    out = {n: late_errors(n, get_model(n), runs) for n in MODELS}
    out.update({n: late_errors(n, BASELINES[n](), runs) for n in sorted(BASELINES)})
    return out


@pytest.mark.parametrize("name", sorted(MEASURED))
def test_late_mean_errors_stay_in_their_band(errors, name):
    """Every model's figure is held (the default's too: its steady lift is known to be wrong at
    small α, docs/surrogate.md, and a change either way should be seen)."""
    (cl, cd), (mcl, mcd) = errors[name], MEASURED[name]
    assert abs(cl - mcl) <= 0.02, f"{name}: median |C_L error| {cl:.3f}, measured {mcl:.3f}"
    assert abs(cd - mcd) <= 0.02, f"{name}: median |C_D error| {cd:.3f}, measured {mcd:.3f}"


@pytest.mark.parametrize("other", ["default", *sorted(BASELINES)])
def test_the_model_trained_on_steady_translation_predicts_it_best(errors, other):
    own, base = errors["wagner-ridge-steady"], errors[other]
    assert own[0] < base[0] and own[1] < base[1], (own, other, base)


def test_late_lift_is_within_ten_per_cent_at_large_angles():
    """Per run, not only the median: measured within 10 % on 7 of 12 runs (every run at α ≥ 33° but the
    84° one, whose C_L is 0.19). The misses are the small angles, where the model still lifts too little:
    −68 % at 2°, −16 % at 16°, −33 % at 18°, −37 % at 27° (+38 % at 84°)."""
    runs = read_training_runs([DATA])
    model = get_model("wagner-ridge-steady")
    hits = 0
    for r in runs:
        p = predictions("m", model, r, to_series(r, 1))
        late = r.history["t_conv"].to_numpy() >= LATE
        hits += abs(p["CL_model"][late].mean() / p["CL_solver"][late].mean() - 1) <= 0.10
    assert hits >= 7, hits


def test_a_steady_run_is_one_half_stroke_of_its_travel_on_the_card():
    """The card's stroke_chords (A/c of a flapping run) of a steady run is its travel U t_end / c, so the
    card of wagner-ridge-steady spans the flapping strokes and the 16-chord translations."""
    import json

    from surrogate.card import stroke_chords
    from surrogate.registry import MODELS_DIR

    assert stroke_chords({"chord": 1e-3, "U_ref": 1.0, "duration": 0.016, "params": {"alpha": 5.0}}) == 16.0
    assert stroke_chords({"chord": 1e-3, "U_ref": 0.7, "params": {"A": 4.2e-3}}) == pytest.approx(4.2)
    card = json.loads((MODELS_DIR / "wagner-ridge-steady" / "card.json").read_text())
    runs = card["training"]["runs"]
    flapping = [r["params"]["A"] / r["params"]["chord"] for r in runs if "A" in r["params"]]
    assert len(flapping) == 72 and len(runs) == 96
    lo, hi = card["validity"]["stroke_chords"]
    # a whole number of steps may end the 16 chords a fraction of a step late
    assert lo == pytest.approx(min(flapping), rel=1e-9) and hi == pytest.approx(16.0, rel=2e-3)
