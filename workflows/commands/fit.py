"""``wingbeat fit``: fit a section aero model to cfd2d runs, validate it, write model + card + figures."""
from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from workflows.cliutil import add_force, add_format, add_out, add_quiet
from workflows.inputs import number

KINDS = ("qs-ridge", "qs-memory", "gbr", "wagner-ridge")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "fit", help="fit a section aero model (qs-ridge, qs-memory, gbr, wagner-ridge) to cfd2d run folders",
        description="Fit a section aero model to the force histories of cfd2d runs, validate it "
                    "leave-one-trajectory-out against the analytic baselines, and write OUT/ with "
                    "model.json (+ .skops for gbr), card.json, card.md and figures/. Hyperparameters "
                    "with --set: ridge (a number, or auto: chosen by leave-one-run-out error), harmonics, memory_taus (comma-separated, chords), U_ref (m/s), "
                    "pivot (chord fraction), and for gbr max_iter, learning_rate, max_leaf_nodes, "
                    "min_samples_leaf, l2_regularization. wagner-ridge (wake-memory lags with a ridge readout) is "
                    "selected by nested leave-one-trajectory-out among its candidates and scored also on "
                    "--test runs, which it is never trained on.")
    p.add_argument("--data", action="extend", nargs="+", required=True, metavar="DIR",
                   help="cfd2d run folders, or folders of them (e.g. a study output); comma-separated or repeated")
    p.add_argument("--kind", choices=KINDS, help="model kind (qs-ridge is the default model); required")
    p.add_argument("--model", dest="kind_old", choices=KINDS, help=argparse.SUPPRESS)  # the spelling before --kind
    p.add_argument("--test", action="extend", nargs="+", default=[], metavar="DIR",
                   help="wagner-ridge: run folders scored by the final model but never trained on")
    p.add_argument("--drop-cycles", type=number(int, low=0, what="cycles"), default=2,
                   help="start-up cycles not fitted or scored (default 2)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a hyperparameter")
    p.add_argument("--name", help="model name in the card (default: the kind)")
    p.add_argument("--no-validate", action="store_true", help="skip leave-one-trajectory-out validation")
    p.add_argument("--no-figures", action="store_true", help="write no figures (a small folder to ship)")
    p.add_argument("--search", choices=("standard", "wide", "corot"),
                   help="wagner-ridge candidates: standard (default; fast kernels), wide (also three-lag "
                        "products and lags of Ωc and u_t: slower flights) or corot (fixed: the default's lags "
                        "plus the co-rotating lag of the velocity pair, memory un,s2,uvec,w)")
    add_format(p)
    add_force(p)
    add_quiet(p)
    add_out(p, "output model folder (replaced if it holds an earlier `fit`)")
    p.set_defaults(func=handle)


def parse_hyper(items) -> dict:
    """--set items -> make_model keyword arguments (memory_taus as a tuple of floats)."""
    from cfd2d.errors import ParameterError
    from workflows.cliutil import parse_set

    hyper = parse_set(items)
    if "memory_taus" in hyper:
        raw = str(hyper["memory_taus"]).strip()
        try:
            hyper["memory_taus"] = tuple(float(v) for v in raw.split(",") if v.strip()) if raw != "none" else ()
        except ValueError:
            raise ParameterError(f"--set memory_taus expects comma-separated numbers (chords), got {raw!r}") from None
    for key, v in hyper.items():
        if key != "memory_taus" and isinstance(v, str) and not (key == "ridge" and v == "auto"):
            raise ParameterError(f"--set {key} must be a number, got {v!r}")
    return hyper


def reproduce_command(args) -> str:
    """The command that refits this model, with paths relative to the working directory (no machine's paths)."""
    from surrogate.card import relative_path

    parts = ["wingbeat", "fit", "--data", *map(relative_path, args.data), "--kind", args.kind,
             "--drop-cycles", str(args.drop_cycles)]
    if getattr(args, "test", None):
        parts += ["--test", *map(relative_path, args.test)]
    for s in args.set:
        parts += ["--set", s]
    if getattr(args, "search", None) and args.search != "standard":
        parts += ["--search", args.search]
    if args.name:
        parts += ["--name", args.name]
    parts += [flag for flag, on in (("--no-validate", args.no_validate), ("--no-figures", args.no_figures)) if on]
    return shlex.join(parts + ["--out", relative_path(args.out)])


def handle(args) -> int:
    from cfd2d import io as cio
    from cfd2d.errors import ParameterError
    from surrogate import storage
    from surrogate.card import build_card
    from surrogate.fit import fit_surrogate
    from surrogate.fitted import make_model
    from surrogate.io import read_training_runs
    from workflows import budget, fit_plots, outdir
    from workflows.inputs import csv_list, run_folders

    if args.kind and args.kind_old and args.kind != args.kind_old:
        raise ParameterError("give the model kind once, with --kind")
    args.kind = args.kind or args.kind_old
    if not args.kind:
        raise ParameterError(f"--kind is required; allowed: {', '.join(KINDS)}")
    args.data = csv_list(args.data, "--data")
    args.test = csv_list(args.test, "--test") if args.test else []
    out = outdir.check(args.out, "fit", data=args.data + args.test)
    if args.kind == "wagner-ridge":
        return handle_nested(args, out)
    if args.search:
        raise ParameterError("--search is used by --kind wagner-ridge only")
    if args.test:
        raise ParameterError("--test is used by --kind wagner-ridge only")
    hyper = parse_hyper(args.set)
    make_model(args.kind, **{"U_ref": 1.0, **hyper})  # validates every hyperparameter before any work
    found = run_folders(args.data)
    size = sum((r / cio.HISTORY).stat().st_size for r in found)
    budget.check(budget.Estimate(f"fit {args.kind} ({len(found)} runs)", len(found), 0.0, 40.0 * size),
                 force=args.force)
    runs = read_training_runs(args.data)
    if not args.no_validate and len(runs) < 2:
        raise ParameterError(f"leave-one-trajectory-out validation needs >= 2 runs, found {len(runs)} "
                             "(add data or pass --no-validate)")
    with outdir.claim(out, "fit"), outdir.staged(out, "fit") as tmp:
        res = fit_surrogate(runs, args.kind, drop_cycles=args.drop_cycles, validate=not args.no_validate, **hyper)
        card = build_card(res, command=reproduce_command(args), name=args.name)
        storage.write_model(res.model, tmp, card)
        if not res.predictions.empty:
            cio.atomic_write_text(tmp / "validation.csv", res.validation.to_csv(index=False))
            if not args.no_figures:
                fig_dir = tmp / "figures"
                fit_plots.history_figures(res.predictions, fig_dir, title="held out (leave-one-trajectory-out)")
                fit_plots.parity_figures(res.predictions, fig_dir, suffix=" (held out)")
    print(summary(res, out) if not args.quiet else summary(res, out).splitlines()[0])
    return 0


def summary(res, out: Path) -> str:
    lines = [f"fit: {res.model.kind} on {len(res.runs)} runs -> {out}"]
    v = res.validation
    if not v.empty:
        lines.append("held-out (leave-one-trajectory-out)      CL R²   CD R²   CL mean err   | dickinson1999 CL R²")
        ref = v[v["model"] == "dickinson1999"].set_index("run")
        for _, r in v[v["model"] == res.model.kind].iterrows():
            d = ref["CL_R2"].get(r["run"], float("nan"))
            lines.append(f"  {r['run'][:36]:<36}  {r['CL_R2']:7.3f} {r['CD_R2']:7.3f}  {100 * r['CL_mean_rel_err']:+9.1f} %"
                         f"   | {d:7.3f}")
    return "\n".join(lines)


def handle_nested(args, out: Path) -> int:
    """wagner-ridge: nested LOTO selection, final fit, test scores, card, figures."""
    from cfd2d import io as cio
    from cfd2d.errors import ParameterError
    from surrogate import storage
    from surrogate.card import build_nested_card
    from surrogate.io import read_training_runs
    from surrogate.selection import SEARCHES, fit_nested
    from workflows import fit_plots, outdir

    if args.set:
        raise ParameterError("wagner-ridge takes no --set: its lags and penalties are chosen by nested "
                             "leave-one-trajectory-out (surrogate.selection.CANDIDATES)")
    runs = read_training_runs(args.data)
    test = read_training_runs(args.test) if args.test else []
    if len(runs) < 3:
        raise ParameterError(f"wagner-ridge needs >= 3 training runs for nested validation, found {len(runs)}")
    names = {r.sha256 for r in runs}
    if any(r.sha256 in names for r in test):
        raise ParameterError("a --test run is also a training run (same history hash); test runs must be unseen")
    with outdir.claim(out, "fit"), outdir.staged(out, "fit") as tmp:
        res = fit_nested(runs, test, drop_cycles=args.drop_cycles, validate=not args.no_validate,
                         candidates=SEARCHES[args.search or "standard"])
        card = build_nested_card(res, command=reproduce_command(args), name=args.name)
        storage.write_model(res.model, tmp, card)
        for key, table in (("validation.csv", res.validation), ("test.csv", res.test)):
            if not table.empty:
                cio.atomic_write_text(tmp / key, table.to_csv(index=False))
        if not args.no_figures and not res.predictions.empty:
            fig_dir = tmp / "figures"
            fit_plots.history_figures(res.predictions, fig_dir, title="held out / test")
            fit_plots.parity_figures(res.predictions, fig_dir, suffix=" (held out / test)")
    if args.quiet:
        print(nested_summary(res, out).splitlines()[0])
        return 0
    print(nested_summary(res, out))
    return 0


def nested_summary(res, out: Path) -> str:
    from surrogate.selection import targets_check

    lines = [f"fit: wagner-ridge {res.nested.params} on {len(res.runs)} runs -> {out}"]
    for title, table in (("held out (nested LOTO)", res.validation), ("test (never trained on)", res.test)):
        if table.empty:
            continue
        t = targets_check(table)
        ceil = res.ceilings.set_index("run")
        lines.append(f"{title:<40} CL R²  (ceiling)  CD R²   CL mean err  beats baselines")
        for _, r in t.iterrows():
            c = ceil["CL_R2_phase"].get(r["run"], float("nan"))
            lines.append(f"  {r['run'][:38]:<38} {r['CL_R2']:6.3f} ({c:6.3f})  {r['CD_R2']:6.3f}  "
                         f"{100 * r['CL_mean_rel_err']:+8.1f} %   {'yes' if r['beats_all_baselines'] else 'no'}")
    return "\n".join(lines)
