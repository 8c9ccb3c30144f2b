"""The pipeline's headline figure draws every band whose flights flew their whole time."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from workflows.pipeline_report import _clip_to_flown


def _table(band_stopped):
    # case 2's band reaches far below both points (as case 4's did in the full run)
    return pd.DataFrame({
        "case": [1, 2], "dickinson_lift_bw": [1.0, 0.9], "fitted_lift_bw": [0.5, 0.2],
        "fitted_stopped_early": [0, 0], "band_lift_bw_min": [0.45, -0.6], "band_lift_bw_max": [0.55, 0.25],
        "band_stopped_early": band_stopped, "dickinson_dh_m": [0.0, 0.0], "fitted_dh_m": [0.0, 0.0],
        "band_dh_min_m": [0.0, 0.0], "band_dh_max_m": [0.0, 0.0]})


def test_a_band_that_flew_is_not_clipped():
    fig, ax = plt.subplots()
    _clip_to_flown(ax, _table([0, 0]), "lift_bw", 1.0)
    lo, hi = ax.get_ylim()
    plt.close(fig)
    assert lo < -0.6 and hi > 1.0


def test_an_open_band_does_not_set_the_range():
    fig, ax = plt.subplots()
    _clip_to_flown(ax, _table([0, 3]), "lift_bw", 1.0)
    lo, _ = ax.get_ylim()
    plt.close(fig)
    # range from the points only: 0.2 … 1.0 padded by a quarter of the span
    assert np.isclose(lo, 0.2 - 0.25 * 0.8)
