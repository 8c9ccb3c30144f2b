"""Regression bands of the shipped wagner-ridge (fitted to the 72 vpm runs of TRAINING) on vpm runs.

Issue-12 targets on every held-out run: C_L R² ≥ 0.9, C_D R² ≥ 0.95, |cycle-mean C_L error| ≤ 5 %.
Where they are missed the bands hold the measured figures (margin 0.02 in R², 2 points in the mean
error), so a change that makes the model worse fails and one that meets a target shows. Two sets of
held-out runs:

* the four study trajectories (data/sweeps/vpm/study4, never trained on): the shipped model itself
  (and `qs-ridge-study`, the former default: qs-ridge trained on vpm runs of these same trajectories, not held out);
* the training sweeps (leave-one-trajectory-out): the shipped candidate and penalties refitted on the
  other 71 runs (exact ridge on per-run Gram matrices), scored on the run left out.

A third, independent set (flight24s1, never trained or selected on) is tested in test_heldout_lhs.py.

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
#: the shipped model's training data (its card's `reproduce` line)
TRAINING = ("flight24", "flight24s3", "flight_long12", "flight_long12s4")
SHIPPED = "wagner-ridge"
MARGIN_R2, MARGIN_ERR = 0.02, 0.02
ISSUE = "targets: C_L R² 0.9, C_D R² 0.95, mean C_L 5 %"

#: measured 2026-12-18 (card wingbeat/data/models/wagner-ridge, fitted to the 72 TRAINING runs):
#: run -> (C_L R², C_D R², C_L mean rel. error) and the (baseline, metric) pairs it wins
MEASURED_TEST = {'elliptical': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                          'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                          'wang2004': ('CL_R2', 'CD_R2')},
                'model': (0.752, 0.951, 0.12)},
 'figure8': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                       'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                       'wang2004': ()},
             'model': (0.335, 0.867, 0.503)},
 'straight': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
              'model': (0.602, 0.937, 0.013)},
 'ueno': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                    'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                    'wang2004': ('CD_R2',)},
          'model': (0.524, 0.905, 0.361)}}

#: leave-one-trajectory-out over TRAINING with the shipped candidate and penalties
MEASURED_LOTO = {'elliptical-0cd78d7f81ce9472': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.595, 0.928, 0.037)},
 'elliptical-27dcf7abd8aa6ad5': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2'),
                                           'wang2004': ('CL_R2', 'CD_R2')},
                                 'model': (0.635, 0.906, 0.699)},
 'elliptical-596ad3619e40acf8': {'beats': {'dickinson1999': ('CD_R2',),
                                           'sane2002': ('CD_R2',),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.28, 0.955, 0.199)},
 'elliptical-5d598258315d72bc': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CL_mean_rel_err')},
                                 'model': (0.213, 0.715, 0.021)},
 'elliptical-68f664a46dc6c42d': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.598, 0.825, -0.289)},
 'elliptical-85197de88cc20e08': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.375, 0.704, 0.696)},
 'elliptical-87d9fc69c2492e04': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.571, 0.858, 0.779)},
 'elliptical-8864c31073cce42a': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2')},
                                 'model': (0.389, 0.828, 0.916)},
 'elliptical-8f9794e2f308e56b': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.403, 0.76, -0.019)},
 'elliptical-af6ce3ffd7b5a0e6': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.706, 0.901, -0.013)},
 'elliptical-b2403e54a7266fe5': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2'),
                                           'wang2004': ('CD_R2', 'CL_mean_rel_err')},
                                 'model': (-0.01, 0.876, -0.102)},
 'elliptical-b687b87a9e4744ee': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.506, 0.907, 0.636)},
 'elliptical-bae2c763d65f8cd2': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.709, 0.95, -0.165)},
 'elliptical-c776efc28a60afdc': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.365, 0.898, 3.615)},
 'elliptical-d34025f9029912f0': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': (),
                                           'wang2004': ('CL_R2', 'CL_mean_rel_err')},
                                 'model': (0.62, 0.742, -2.714)},
 'elliptical-d4d5fafa6484bb79': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.687, 0.916, -0.046)},
 'elliptical-e39aa7d5590a5265': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                                 'model': (0.695, 0.949, 0.104)},
 'elliptical-fd1a24769cb03b9c': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                           'wang2004': ('CL_R2', 'CD_R2')},
                                 'model': (0.478, 0.881, 0.234)},
 'figure8-1c787e5f52f37193': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                        'wang2004': ()},
                              'model': (0.331, 0.813, 0.429)},
 'figure8-2312303b1c12c3a4': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.202, 0.904, -0.158)},
 'figure8-43a43662684e3dab': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2'),
                                        'sane2002': ('CL_R2', 'CD_R2'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.702, 0.918, 0.118)},
 'figure8-5313a55bcea6b009': {'beats': {'dickinson1999': (), 'sane2002': (), 'wang2004': ()},
                              'model': (-0.072, 0.689, 0.49)},
 'figure8-706b026cc8972643': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CD_R2',)},
                              'model': (0.527, 0.921, 0.092)},
 'figure8-76cda70af5066397': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.578, 0.902, -0.037)},
 'figure8-87cf8e4cf2c7b24c': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.651, 0.902, -0.02)},
 'figure8-98b4d25499006e21': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.637, 0.919, -0.13)},
 'figure8-9b4aa2a103c2b1ef': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CD_R2',)},
                              'model': (0.482, 0.94, -0.7)},
 'figure8-9fcc33ec99878d15': {'beats': {'dickinson1999': ('CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CD_R2',),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.461, 0.731, -2.772)},
 'figure8-a033edeccf038c25': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.661, 0.756, 0.279)},
 'figure8-a35d450e06af892b': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.59, 0.887, -0.417)},
 'figure8-bf1de91d098ebe66': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_mean_rel_err',),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.6, 0.744, -1.716)},
 'figure8-c8ae16199909be5c': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.415, 0.943, 0.037)},
 'figure8-ca57cfa038076829': {'beats': {'dickinson1999': ('CL_R2',),
                                        'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.557, 0.926, 0.074)},
 'figure8-d75774ce5382d8fd': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.645, 0.898, 0.165)},
 'figure8-ebdcded4f7908285': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                              'model': (0.172, 0.919, 0.218)},
 'figure8-f98ffefeeb918551': {'beats': {'dickinson1999': ('CL_R2',),
                                        'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                        'wang2004': ('CL_R2', 'CD_R2')},
                              'model': (0.282, 0.794, 0.892)},
 'straight-0aaed701a578427d': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.561, 0.953, 0.128)},
 'straight-1b459a3576a60503': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.674, 0.878, 0.405)},
 'straight-3f28d41616435d2f': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.736, 0.864, -0.068)},
 'straight-4f6b9eee78c3560b': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.781, 0.933, 0.181)},
 'straight-6d5234b94ec9c203': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.744, 0.967, 0.027)},
 'straight-7330c3c8c8f04d57': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2')},
                               'model': (0.466, 0.93, 0.974)},
 'straight-81de451d96376f94': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.519, 0.814, 0.297)},
 'straight-928476e0e55e134e': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.585, 0.935, -0.073)},
 'straight-92ff6abeaab84c69': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.799, 0.945, -0.218)},
 'straight-969618e862b35571': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.685, 0.893, 0.064)},
 'straight-9754f182322ea313': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CD_R2',),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.364, 0.891, -0.421)},
 'straight-abb7caa00a751031': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2')},
                               'model': (0.449, 0.707, 0.152)},
 'straight-b1c12fa306a85ed9': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.616, 0.949, -0.015)},
 'straight-bbd520a197eba0c2': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.684, 0.938, 0.024)},
 'straight-cadccff7272ef635': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.772, 0.933, 0.038)},
 'straight-e56aaaa39ba8ebd5': {'beats': {'dickinson1999': ('CD_R2',),
                                         'sane2002': ('CD_R2',),
                                         'wang2004': ('CD_R2',)},
                               'model': (0.573, 0.91, -0.56)},
 'straight-ee79ed7c1a6bd8b0': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (0.615, 0.864, -0.156)},
 'straight-f3c4b071af9467cb': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                         'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                               'model': (-0.399, 0.953, -0.259)},
 'ueno-0564aa7c9152b254': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.714, 0.865, 0.081)},
 'ueno-0b24099915052165': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                     'wang2004': ()},
                           'model': (0.37, 0.735, 0.073)},
 'ueno-127a1ec301827f42': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.653, 0.934, 0.234)},
 'ueno-13d3d52ee4eb6fca': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.459, 0.847, -0.056)},
 'ueno-22d9e3744d6011a3': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CD_R2',)},
                           'model': (0.419, 0.799, 0.281)},
 'ueno-25bfa835b36a3470': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2')},
                           'model': (0.505, 0.94, 0.146)},
 'ueno-31e8574e6caf11c8': {'beats': {'dickinson1999': ('CD_R2',),
                                     'sane2002': ('CD_R2',),
                                     'wang2004': ('CD_R2', 'CL_mean_rel_err')},
                           'model': (0.737, 0.941, 0.55)},
 'ueno-4b3a4794c2c51e2a': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.345, 0.948, -0.105)},
 'ueno-5d9fd224c4cd2000': {'beats': {'dickinson1999': ('CD_R2',),
                                     'sane2002': ('CD_R2',),
                                     'wang2004': ('CL_R2', 'CD_R2')},
                           'model': (0.716, 0.884, -0.423)},
 'ueno-629b59bd16ae7d7c': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.651, 0.945, 0.009)},
 'ueno-6a7bd1b2c3cea3ce': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.681, 0.887, 1.439)},
 'ueno-924bbeeebfbf34c6': {'beats': {'dickinson1999': ('CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CD_R2', 'CL_mean_rel_err')},
                           'model': (-0.026, 0.945, -0.045)},
 'ueno-ab2d42de46d94698': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2')},
                           'model': (0.672, 0.828, 0.136)},
 'ueno-bd476ea5cc921d7a': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2'),
                                     'sane2002': ('CL_R2', 'CD_R2'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.675, 0.897, -0.142)},
 'ueno-c11fcb707828b7b8': {'beats': {'dickinson1999': ('CL_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.618, 0.795, 0.292)},
 'ueno-c50b39caba45a6a0': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.434, 0.939, 2.424)},
 'ueno-ecc9c87f4885ac2c': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2',),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.359, 0.858, 0.052)},
 'ueno-ff8f3173503b03a4': {'beats': {'dickinson1999': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'sane2002': ('CL_R2', 'CD_R2', 'CL_mean_rel_err'),
                                     'wang2004': ('CL_R2', 'CD_R2', 'CL_mean_rel_err')},
                           'model': (0.816, 0.878, 0.125)}}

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
    runs = read_training_runs([DATA / d for d in TRAINING])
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
