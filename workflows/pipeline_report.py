"""The pipeline's headline stage and its report (``report.html``): a document a person reads.

Headline stage (:func:`headline_stage`, folder ``headline/``): the Dickinson 1999 and
fitted-model flights of the compare stage, plus the same cases flown with every
leave-one-trajectory-out refit of the fit (:mod:`workflows.headline`); writes
``headline.csv`` (one row per case), ``caveat.json`` and the headline figure (png for the
page, pdf beside it for print).

Report order: the headline in numbers and words, the held-out accuracy (one table), the
physics caveat, then each stage, then the wall times and every input.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from cfd2d.io import atomic_write_text, write_json
from workflows import headline as hl

REFERENCE = "dickinson1999"


@dataclass
class HeadlineResult:
    table: pd.DataFrame
    caveat: dict
    validity: dict
    figures: list = field(default_factory=list)
    refits: int = 0


def headline_stage(out_dir: Path, fit_dir: Path, sweep_dir: Path, compare, *, duration, drop_cycles: int,
                   progress: bool = True, trim_hover: bool = True, workers: int | None = None,
                   solver: str | None = None, solver_options: dict | None = None) -> HeadlineResult:
    """Refit leave-one-trajectory-out, fly every refit on the compare cases, tabulate and draw.

    trim_hover: also trim the hover with Dickinson 1999 (flightsim.trim.hover_trim: averaged trim of
    φ1, φ0 and the body pitch, then the periodic orbit) and fly that wingbeat from the trim state with
    Dickinson 1999, the fitted model and every refit, for ``duration`` (default: the preset cases' 0.25 s).
    workers: processes flying the models (default: the CPU count); each compiles its models' kernels.
    solver, solver_options: the 2-D solver whose own steady translation the caveat reports (None: none).
    """
    import flightsim
    from surrogate.io import read_training_runs
    from surrogate.registry import get_model
    from surrogate.storage import read_card

    from workflows.cliutil import Progress

    fit_model = get_model(str(fit_dir))
    card = read_card(fit_dir)
    trained = {r["history_sha256"] for r in card["training"]["runs"]}
    runs = [r for r in read_training_runs([sweep_dir]) if r.sha256 in trained]
    refits = hl.loto_refits(fit_model, runs, drop_cycles)
    trim = None
    cases = [pair.case for pair in compare.pairs]
    durations = [duration] * len(cases)
    dickinson = None
    if trim_hover:
        from flightsim.trim import hover_trim
        from surrogate.baselines import BASELINES

        dickinson = BASELINES[REFERENCE]()
        trim = hover_trim(dickinson)
        cases.append(trim.case)
        durations.append(duration if duration is not None else flightsim.case(hl.HOVER_CASE).duration)
    # every refit on every case; the trimmed hover also with Dickinson 1999 and the fit (the
    # preset cases' pairs are the compare stage's flights)
    jobs = [(m, cases, durations) for m in refits]
    if trim_hover:
        jobs += [(dickinson, cases[-1:], durations[-1:]), (fit_model, cases[-1:], durations[-1:])]
    bar = Progress("headline (LOTO refit flights)", sum(len(j[1]) for j in jobs), unit="flights", enabled=progress)
    flown = fly_in_parallel(jobs, workers=workers, progress=bar)
    rows = []
    for i, pair in enumerate(compare.pairs):
        w = flightsim.case(pair.case).vehicle.weight
        band = [f[i] for f in flown[:len(refits)]]
        rows.append(hl.case_row(pair.case, hl.flight_numbers(pair.a, w), hl.flight_numbers(pair.b, w), band))
    if trim_hover:
        band = [f[-1] for f in flown[:len(refits)]]
        rows.append(hl.case_row(hl.TRIM_CASE, flown[-2][0], flown[-1][0], band))
    table = pd.DataFrame(rows)
    cav = hl.caveat(fit_model, solver=solver, solver_options=solver_options)
    cav["CL_tr_at_45deg"] = _at_45(fit_model)
    out = out_dir / "headline"
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "headline.csv", table.to_csv(index=False))
    write_json(out / "caveat.json", cav)
    if trim is not None:
        write_json(out / "trim.json", {"aero": REFERENCE, "parameters": trim.parameters,
                                       "parameter_units": {k: "rad" for k in trim.parameters},
                                       "residual_force_over_weight": list(trim.orbit.residual_force_over_weight),
                                       "residual_moment_nondim": list(trim.orbit.residual_moment_nondim),
                                       "state0": list(trim.orbit.state0)})
    figs = headline_figures(table, out)
    return HeadlineResult(table, cav, card.get("validity", {}), figs, len(refits))


def _fly_job(job) -> list[dict]:
    model, cases, durations = job
    return [hl.fly_models(c, [model], duration=d)[0] for c, d in zip(cases, durations)]


def fly_in_parallel(jobs: list, *, workers: int | None = None, progress=None) -> list[list[dict]]:
    """[(model, cases, durations)] -> per job the flight numbers of each case, in order.

    One job per model, so each model's compiled memory kernel (and the flight integrator specialised
    on it, a few CPU seconds) is built once, in one process; jobs run in spawned worker processes.
    """
    import multiprocessing
    import os
    from concurrent.futures import ProcessPoolExecutor

    n = min(len(jobs), workers or os.cpu_count() or 1)
    out: list = [None] * len(jobs)
    done = 0
    if n <= 1:
        for i, job in enumerate(jobs):
            out[i] = _fly_job(job)
            done += len(job[1])
            if progress is not None:
                progress.update(done)
        return out
    with ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(_fly_job, job): i for i, job in enumerate(jobs)}
        from concurrent.futures import as_completed

        for f in as_completed(futures):
            i = futures[f]
            out[i] = f.result()
            done += len(jobs[i][1])
            if progress is not None:
                progress.update(done)
    return out


def _at_45(fit_model) -> dict:
    """C_L,tr of both models at α = 45° (the study's mid-stroke angle) at the hover section's |w| and Re."""
    from surrogate.baselines import BASELINES

    hs = hl.hover_alpha()
    kw = dict(speed=hs.speed, chord=hs.chord, rho=hs.rho, nu=hs.nu)
    a = np.radians(45.0)
    d = float(hl.translational_lift(BASELINES[REFERENCE](), a, **kw)[0])
    f = float(hl.translational_lift(fit_model, a, pivot=hl.model_pivot(fit_model), **kw)[0])
    return {"dickinson1999": d, "fitted_2d": f, "ratio_2d_over_3d": f / d}


def headline_figures(table: pd.DataFrame, out: Path) -> list:
    """Lift in body weights and altitude change per case: Dickinson 1999, fitted model, model band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from workflows.figures import save_figure

    x = np.arange(len(table))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.8))
    for ax, key, band, scale, ylab in (
            (ax1, "lift_bw", ("band_lift_bw_min", "band_lift_bw_max"), 1.0, "cycle-mean lift L/W (body weights)"),
            (ax2, "dh_m", ("band_dh_min_m", "band_dh_max_m"), 100.0, "altitude change Δh over the flight (cm)")):
        lo, hi = scale * table[band[0]].to_numpy(), scale * table[band[1]].to_numpy()
        ax.bar(x, hi - lo, 0.5, bottom=lo, color="tab:orange", alpha=0.3,
               label="band: fitted model and its leave-one-trajectory-out refits")
        ax.plot(x, scale * table[f"dickinson_{key}"], "ks", label="Dickinson 1999 (revolving 3-D wing)")
        ax.plot(x, scale * table[f"fitted_{key}"], "o", color="tab:orange", label="fitted model (2-D CFD)")
        _clip_to_flown(ax, table, key, scale)
        ax.set_xticks(x, [f"case {c}" if c != hl.TRIM_CASE else "trimmed\nhover" for c in table["case"]])
        ax.set_ylabel(ylab)
        ax.grid(alpha=0.3, axis="y")
    ax1.axhline(1.0, color="0.4", ls=":", lw=1)
    ax2.axhline(0.0, color="0.4", ls=":", lw=1)
    ax1.legend(fontsize=8)
    ax1.set_title("Lift: 1 body weight (dotted) holds altitude")
    ax2.set_title("Altitude change (dotted: none)")
    fig.tight_layout()
    png = save_figure(fig, out / "headline", fmt="png", close=False)
    pdf = save_figure(fig, out / "headline", fmt="pdf")
    return [(png, pdf, "Per flight case: cycle-mean lift in body weights and altitude change, Dickinson 1999 "
                       "(squares) against the fitted model (circles); the shaded bar spans the fitted model and "
                       "its leave-one-trajectory-out refits (model uncertainty); \"open\": a flight of the band left the "
                       "altitude band and stopped early (axes span the flights that flew their whole time).")]


def _clip_to_flown(ax, table: pd.DataFrame, key: str, scale: float) -> None:
    """Axis range from the flights that flew their whole time, bands included (a diverged flight's 1e40 m
    would flatten the rest); cases whose band is open (a band flight stopped early) are marked "open" at the top."""
    vals = list(scale * table[f"dickinson_{key}"])
    vals += [scale * v for v, stop in zip(table[f"fitted_{key}"], table["fitted_stopped_early"]) if not stop]
    band = {"lift_bw": ("band_lift_bw_min", "band_lift_bw_max"), "dh_m": ("band_dh_min_m", "band_dh_max_m")}[key]
    for lo, hi, n in zip(table[band[0]], table[band[1]], table["band_stopped_early"]):
        if not n:  # a band whose flights all flew their whole time is drawn whole
            vals += [scale * lo, scale * hi]
    vals = [v for v in vals if np.isfinite(v)]
    if not vals:
        return
    lo, hi = min(vals), max(vals)
    pad = 0.25 * (hi - lo) or 0.1 * max(abs(hi), 1e-3)
    ax.set_ylim(lo - pad, hi + pad)
    for i, n in enumerate(table["band_stopped_early"]):
        if n:
            ax.annotate("open", (i, hi + 0.8 * pad), ha="center", fontsize=8, color="tab:red")


# ------------------------------------------------------------------------------------------ report

HEADLINE_COLUMNS = {
    "case": "case", "dickinson_lift_bw": "Dickinson L/W", "fitted_lift_bw": "fitted L/W",
    "band_lift_bw_min": "band L/W min", "band_lift_bw_max": "band L/W max",
    "dickinson_dh_m": "Dickinson Δh (m)", "fitted_dh_m": "fitted Δh (m)",
    "dickinson_Mx_b": "Dickinson ⟨Mx_b⟩ (N·m)", "fitted_Mx_b": "fitted ⟨Mx_b⟩ (N·m)",
    "dickinson_My_b": "Dickinson ⟨My_b⟩ (N·m)", "fitted_My_b": "fitted ⟨My_b⟩ (N·m)",
    "dickinson_Mz_b": "Dickinson ⟨Mz_b⟩ (N·m)", "fitted_Mz_b": "fitted ⟨Mz_b⟩ (N·m)",
    "fitted_t_end_s": "flown (s)", "finding": "outside band",
}

HELDOUT_COLUMNS = {"model": "model", "run": "trajectory", "CL_R2": "C_L R²", "CD_R2": "C_D R²",
                   "CL_mean_solver": "solver ⟨C_L⟩", "CL_mean_model": "model ⟨C_L⟩",
                   "CL_mean_rel_err": "⟨C_L⟩ rel. error", "targets": "targets (fitted model)"}


def heldout_table(table: pd.DataFrame) -> pd.DataFrame:
    """THE held-out table: every model on the study trajectories, the fitted model's misses named."""
    from workflows.figures import run_label

    flags = hl.heldout_flags(table).set_index("run")["targets"]
    t = table.copy()
    t["targets"] = [flags.get(r, "") if m == "fitted" else "" for m, r in zip(t["model"], t["run"])]
    t["run"] = [run_label(r) for r in t["run"]]
    return t[[c for c in HELDOUT_COLUMNS if c in t]].rename(columns=HELDOUT_COLUMNS)


def _symmetry_note(t: pd.DataFrame) -> str:
    cols = [f"{m}_{k}" for m in ("dickinson", "fitted") for k in ("Mx_b", "Mz_b")]
    if all(c in t for c in cols) and not t[cols].abs().to_numpy().any():
        return "; ⟨Mx_b⟩ and ⟨Mz_b⟩ are exactly zero: both wings beat alike, so roll and yaw cancel by symmetry"
    return ""


#: Stages that run on several processes at once (their unloaded wall time is about CPU / cores).
PARALLEL_STAGES = ("study", "sweep", "headline")


def wall_table(wall: dict, cpu: dict | None = None, cores: int = 1) -> pd.DataFrame:
    """Per stage: wall time, CPU time (this process and its finished workers) and the unloaded wall
    time it implies, CPU / cores for the parallel stages (:data:`PARALLEL_STAGES`), CPU otherwise."""
    rows = []
    for k, v in wall.items():
        name = k.removesuffix("_s")
        row = {"stage": name, "wall time (s)": float(v)}
        if cpu and k in cpu:
            c = float(cpu[k])
            row["CPU time (s)"] = c
            if name != "total":
                row["unloaded wall, est. (s)"] = c / max(1, cores) if name in PARALLEL_STAGES else c
        rows.append(row)
    t = pd.DataFrame(rows)
    if "unloaded wall, est. (s)" in t:
        t.loc[t["stage"] == "total", "unloaded wall, est. (s)"] = t["unloaded wall, est. (s)"].sum()
    return t.round(1)


def write_report(out_dir: Path, *, study, sweep, heldout, held_figs, compare, inputs, head: HeadlineResult,
                 answers: dict, fit_kind: str, sweep_params: dict) -> Path:
    """answers: one-sentence summaries of the stages (keys study, heldout, compare)."""
    from workflows.compare import headline as compare_headline
    from workflows.report import Report

    t = head.table
    rep = Report("wingbeat pipeline: does a CFD-derived section model change the flight?",
                 f"2-D study → sweep → fitted {fit_kind} section model → flights against Dickinson 1999; "
                 f"{'quick (CI) settings, a smoke test, not a result' if inputs['quick'] else 'full settings'}; "
                 f"total {inputs['wall_time_s']['total_s']:.0f} s")

    rep.section("Headline: the flights, Dickinson 1999 vs the fitted model")
    n_find = int(t["finding"].sum())
    rep.text(f"{n_find} of {len(t)} flight cases differ from Dickinson 1999 by more than the fitted model's own "
             f"uncertainty (the band of the fitted model and its {head.refits} leave-one-trajectory-out refits); "
             f"the other {len(t) - n_find} are not a finding.")
    for s in t["sentence"]:
        rep.text(s)
    rep.table(t[[c for c in HEADLINE_COLUMNS if c in t]].rename(columns=HEADLINE_COLUMNS),
              caption="headline/headline.csv: L/W = −⟨F_z,b⟩/W over whole wingbeats; Δh = altitude change over "
                      "the flight (m); ⟨M⟩ mean body moments (N·m, body axes x forward, y right, z down)"
                      + _symmetry_note(t))
    for png, pdf, caption in head.figures:
        rep.figure(png, caption)
        rep.link(pdf, "the same figure as PDF (vector)")
    rep.link(out_dir / "headline" / "headline.csv", "headline/headline.csv")

    rep.section("Held-out accuracy of the fitted model (study trajectories, not in the training sweep)")
    fl = hl.heldout_flags(heldout)
    missed = int((fl["targets"] != "all targets met").sum())
    rep.text(f"Targets: C_L R² ≥ {hl.TARGETS['CL_R2']}, C_D R² ≥ {hl.TARGETS['CD_R2']}, cycle-mean C_L within "
             f"{100 * hl.TARGETS['CL_mean_rel_err']:.0f} %. The fitted model misses them on {missed} of {len(fl)} "
             f"held-out trajectories" + (": where it misses, a flight difference may be surrogate error, not "
                                         "physics." if missed else ".") + " " + answers["heldout"])
    rep.table(heldout_table(heldout), caption="Held-out scores (heldout/metrics.csv): each model against the "
              "solver on the study trajectories, after the start-up cycles. This is the only held-out table; the "
              "fit's leave-one-trajectory-out cross-validation within the sweep (model card) gives the band above.")
    for path, caption in held_figs:
        rep.figure(path, caption)
        if Path(path).with_suffix(".pdf").is_file():
            rep.link(Path(path).with_suffix(".pdf"), f"{Path(path).stem} as PDF (vector)")

    rep.section("Physics caveat: a 2-D section against a revolving 3-D wing")
    c = head.caveat
    rep.text(hl.caveat_text(c))
    a45 = c["CL_tr_at_45deg"]
    am = sweep_params.get("alpha_m")
    rep.text(f"At α = 45° (the study's mid-stroke angle, same |w| and Re) the two are {a45['dickinson1999']:.2f} "
             f"(Dickinson 1999) and {a45['fitted_2d']:.2f} (fitted 2-D section): ratio {a45['ratio_2d_over_3d']:.2f}."
             + (f" The training sweep's mid-stroke angles span α_m = {am[0]:.0f}°-{am[1]:.0f}°: at the hover angle "
                f"{c['alpha_deg']:.0f}° the fitted model " + ("interpolates." if am[0] <= c["alpha_deg"] <= am[1]
                                                                else "extrapolates in α_m.") if am else ""),
             note=True)

    rep.section("1. Trajectory study (cfd2d)")
    rep.text("What the 2-D study found: " + answers["study"])
    cols = [c for c in ("trajectory", "rank_lift", "CL_mean", "CD_mean", "CL_seed_mean", "thesis_CL_seed",
                        "thesis_rank_lift", "periodicity") if c in study.summary]
    rep.table(study.summary[cols], caption="study/summary.csv (selected columns)")
    comparison = out_dir / "study" / "figures" / "comparison.png"
    if comparison.is_file():
        rep.figure(comparison, "The four trajectories compared (from the study report).")
    rep.link(out_dir / "study" / "report.html", "Full study report")

    rep.section("2. Training sweep and fit")
    cnt = sweep.manifest["counts"]
    rep.text(f"{len(sweep.table)} samples ({sweep.manifest['method']}, seed {sweep.manifest['seed']}) over "
             f"{', '.join(sweep_params)} and the four families: {cnt['computed']} computed, "
             f"{cnt['reused']} reused, {cnt['failed']} failed, on {sweep.manifest.get('space', {}).get('solver', '')}: "
             f"the flight-covering design (the ranges of data/sweeps/flight.toml, derived from the flight's strips "
             f"by surrogate/design.py). The fit ({fit_kind}) sees only these runs; it chose its lags and penalties by "
             f"nested leave-one-trajectory-out among them, and its test scores on the study trajectories "
             f"(fit/test.csv) are the held-out table above.")
    rep.link(out_dir / "sweep" / "samples.csv", "sweep/samples.csv")
    for name in ("card.md", "card.json"):
        if (out_dir / "fit" / name).is_file():
            rep.link(out_dir / "fit" / name, f"model card ({name})")

    rep.section("3. A/B flights: Dickinson 1999 (A) vs the fitted model (B)")
    rep.text("How the flights differ between Dickinson 1999 and the fitted model: " + answers["compare"])
    rep.table(compare_headline(compare.table), caption="compare/compare.csv (selected columns; z down, NED)")
    rep.figure(out_dir / "compare" / "figures" / "divergence.png", "Divergence of the two flights, every case.")
    rep.link(out_dir / "compare" / "report.html", "Full A/B report (overlays per case)")

    rep.section("Wall times")
    load = inputs.get("load_average_start"), inputs.get("load_average_end")
    rep.table(wall_table(inputs["wall_time_s"], inputs.get("cpu_time_s"), inputs.get("cpu_count") or 1),
              caption=f"per stage, this run, on {inputs.get('cpu_count')} cores; load average (1, 5, 15 min) "
                      f"{load[0]} at the start, {load[1]} at the end. CPU time counts this process and its "
                      "finished worker processes; on a shared machine the wall time is inflated, and CPU / cores "
                      "estimates the wall time of the parallel stages alone on this machine")
    rep.inputs(inputs)
    path = out_dir / "report.html"
    rep.write(path)
    return path

