"""End-to-end trajectory studies with the dvm solver: schema, report links, failure isolation,
cache reuse, bad input at the CLI, and resume after SIGKILL equal to an uninterrupted run."""
import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cfd2d.io import read_run
from cfd2d.simulate import HISTORY_COLUMNS
from workflows.cli import main
from workflows.report import referenced_files
from workflows.study import FRAMES_PER_CYCLE, THESIS_51, run_study

CYCLES = 3
SUMMARY_COLUMNS = {"trajectory", "status", "rank_lift", "thesis_rank_lift", "error", "cycles", "CL_mean", "CD_mean",
                   "CL_seed_mean", "CD_seed_mean", "thesis_CL_seed", "thesis_CD_seed", "periodicity",
                   "solver_wall_time_s", "run_dir"}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """straight (good) next to figure8, whose scratch folder is blocked by a file (fails inside its worker).

    (A bad solver option no longer gets that far: it is refused before the study starts.)
    """
    from workflows import cache, outdir
    from workflows.study import resolve_study

    out = tmp_path_factory.mktemp("study")
    outdir.mark(out, "study")
    spec = resolve_study(trajectories=["figure8"], quick=True, cycles=CYCLES, solver="dvm")[0]
    blocker = cache.scratch_dir(cache.run_key(spec), out / "runs", "figure8")
    blocker.parent.mkdir(parents=True)
    blocker.write_text("in the way")
    res = run_study(out, trajectories=["straight", "figure8"], quick=True, cycles=CYCLES, progress=False, solver="dvm")
    return out, res


def test_failing_trajectory_next_to_a_good_one(study):
    out, res = study
    assert res.status == 1 and set(res.failures) == {"figure8"}
    assert "FileExistsError" in res.failures["figure8"]
    s = pd.read_csv(out / "summary.csv").set_index("trajectory")
    assert s.loc["figure8", "status"] == "failed" and "FileExistsError" in s.loc["figure8", "error"]
    assert s.loc["straight", "status"] == "computed"


def test_output_schema(study):
    out, res = study
    s = pd.read_csv(out / "summary.csv")
    assert SUMMARY_COLUMNS <= set(s.columns)
    m = pd.read_csv(out / "cycle_means.csv")
    assert list(m.columns) == ["trajectory", "cycle", "CL", "CD", "CM", "CL_seed", "CD_seed"]
    assert list(m["cycle"]) == list(range(1, CYCLES + 1)) and set(m["trajectory"]) == {"straight"}
    run = read_run(res.run_dirs["straight"])
    history, manifest, snaps = run.history, run.manifest, run.snapshots
    # The cycle means recomputed independently from the run's history (steps with (k-1)T < t <= kT).
    k = np.ceil(np.round(history["t"] * manifest["frequency"], 9))
    np.testing.assert_allclose(m["CL"], history.groupby(k)["CL"].mean().to_numpy(), rtol=1e-12)
    # The two normalisations differ by (½ρU_ref²c)/(½·1.225·1²·1) (docs/study.md).
    q = 0.5 * 1.225 * manifest["U_ref"] ** 2 * 1e-3 / (0.5 * 1.225)
    np.testing.assert_allclose(m["CL_seed"], m["CL"] * q, rtol=1e-12)
    row = s.set_index("trajectory").loc["straight"]
    assert row["thesis_CL_seed"] == THESIS_51["straight"]["CL_seed"]
    assert row["CL_seed_mean"] == pytest.approx(m["CL_seed"].iloc[-1], rel=1e-9)
    # Wake snapshots over the last cycle (half as many with quick=True), the last at its end t = n T.
    assert len(snaps) == FRAMES_PER_CYCLE // 2 and float(snaps[-1]["t"]) == pytest.approx(CYCLES / manifest["frequency"], rel=1e-12)


def test_report_links_resolve(study):
    out, _ = study
    links = referenced_files(out / "report.html")
    assert links and all(p.exists() for p in links), [p for p in links if not p.exists()]
    names = {p.name for p in links}
    for fig in ("path.png", "last_cycle.png", "cycle_means.png", "velocity.png", "vorticity.png", "wake.gif"):
        assert f"straight_{fig}" in names
    assert "comparison.png" in names and "summary.csv" in names
    text = (out / "report.html").read_text()
    assert "FileExistsError" in text and "Wall times" in text and '"alpha_m": 45.0' in text


def test_finished_run_is_reused(study):
    out, res = study
    before = (res.run_dirs["straight"] / "history.parquet").stat().st_mtime_ns
    t0 = time.perf_counter()
    again = run_study(out, trajectories=["straight"], quick=True, cycles=CYCLES, progress=False, figures=False,
                      solver="dvm")
    assert again.status == 0 and again.run_dirs["straight"] == res.run_dirs["straight"]
    assert pd.read_csv(out / "summary.csv").loc[0, "status"] == "cached"
    assert (again.run_dirs["straight"] / "history.parquet").stat().st_mtime_ns == before
    assert time.perf_counter() - t0 < 60


@pytest.mark.parametrize("argv, match", [
    (["--trajectories", "straight,circle"], "unknown trajectory 'circle'"),
    (["--set", "bogus=1"], "unknown parameter 'bogus'"),
    (["--set", "A=-1"], "A must be > 0"),
    (["--cycles", "0"], "--cycles: expected a whole number >= 1"),
    (["--config", "missing.toml"], "does not exist"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, argv, match):
    out = tmp_path / "out"
    assert main(["study", "--quiet", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err and "Traceback" not in err
    assert not out.exists()


def test_bad_toml_exits_2_and_writes_nothing(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[straight]\nalpha_m = 95\n")
    out = tmp_path / "out"
    assert main(["study", "--quiet", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trajectory 'straight'" in err and "alpha_m" in err
    assert not out.exists()


def _lock_free(path: Path) -> bool:
    fd = os.open(path, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return True
    except BlockingIOError:
        return False
    finally:
        os.close(fd)


@pytest.fixture(scope="module")
def killed_and_resumed(tmp_path_factory):
    """A CLI study SIGKILLed after its first checkpoint and re-run, and an uninterrupted run."""
    tmp = tmp_path_factory.mktemp("resume")
    cycles = 3
    cfg = tmp / "study.toml"
    # 400 steps per cycle: the two cycles left after the first checkpoint take far longer than
    # the 0.5 s an orphaned worker needs to notice its parent is gone, so it cannot finish first.
    cfg.write_text('solver = "dvm"\ncheckpoint_every = 1\n[straight]\nsteps_per_cycle = 400\n')
    out = tmp / "killed"
    cmd = [sys.executable, "-m", "workflows.cli", "study", "--trajectories", "straight", "--quick",
           "--cycles", str(cycles), "--config", str(cfg), "--quiet", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    ckpts = []
    while not ckpts and time.monotonic() < deadline and proc.poll() is None:
        ckpts = list((out / "runs").glob(".straight-*.work/checkpoint.npz")) if (out / "runs").exists() else []
        time.sleep(0.05)
    assert ckpts, f"no checkpoint appeared (exit {proc.poll()}): {proc.stderr.read() if proc.poll() else ''}"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    lock = ckpts[0].parent / ".lock"
    deadline = time.monotonic() + 10  # the orphaned worker notices its parent is gone within 0.5 s
    while not _lock_free(lock) and time.monotonic() < deadline:
        time.sleep(0.1)
    worker_gone = _lock_free(lock)
    finished_before_kill = bool(list((out / "runs").glob("straight-*/history.parquet")))
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    resumed_dir = next((out / "runs").glob("straight-*"))
    info = json.loads((resumed_dir / "study_run.json").read_text())
    ref = run_study(tmp / "ref", trajectories=["straight"], quick=True, cycles=cycles, progress=False, figures=False,
                    solver="dvm",
                    per_trajectory={"straight": {"steps_per_cycle": 400}})
    return {"resumed": read_run(resumed_dir).history, "reference": read_run(ref.run_dirs["straight"]).history, "info": info,
            "worker_gone": worker_gone, "finished_before_kill": finished_before_kill}


def _scaled_difference(a, b):
    """max |a − b| / scale for every column of the documented schema (0 = bit-identical).

    scale = max |b| of the column, except the edge suctions, which are nondimensional
    (suction / 4U_ref) and identically zero up to round-off at a Kutta edge: their scale is 1.
    Solver extras (e.g. the Kelvin residual, itself round-off) are not compared.
    """
    assert a.shape == b.shape and list(a.columns) == list(b.columns)
    worst = {}
    for col in HISTORY_COLUMNS:
        x, y = a[col].to_numpy(float), b[col].to_numpy(float)
        scale = 1.0 if col.startswith("suction") else (np.nanmax(np.abs(y)) if len(y) else 1.0) or 1.0
        worst[col] = float(np.nanmax(np.abs(x - y)) / scale) if len(x) else 0.0
    return worst


def test_killed_study_resumes_from_its_checkpoint(killed_and_resumed):
    r = killed_and_resumed
    assert r["worker_gone"], "the worker outlived the killed study"
    assert not r["finished_before_kill"]
    step = r["info"]["resumed_from_step"]
    assert step > 0 and step % r["info"]["steps_per_cycle"] == 0
    # Before the checkpoint the two histories are the same computation: bit-identical.
    before = _scaled_difference(r["resumed"].iloc[:step], r["reference"].iloc[:step])
    assert max(before.values()) == 0.0, before
    # After it: a looser bound first, so a regression shows its size (the strict test is below).
    after = _scaled_difference(r["resumed"], r["reference"])
    assert max(after.values()) < 1e-6, {k: v for k, v in after.items() if v >= 1e-6}


def test_resume_equals_uninterrupted_run_to_roundoff(killed_and_resumed):
    r = killed_and_resumed
    # Round-off: the same operations in the same order give the same bits; allow 1e-12 of each column's scale.
    after = _scaled_difference(r["resumed"], r["reference"])
    assert max(after.values()) < 1e-12, {k: v for k, v in after.items() if v >= 1e-12}
