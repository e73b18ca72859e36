"""The `mjilc` command: argument parsing only; every subcommand calls the library.

Exit statuses, the same for every command (README, "Promises"):

    0    completed: every output written, summary.json (where the command writes one) says "completed"
    1    the run ended early but truthfully: "diverged" (a learner exceeded 10x its initial error), "failed" (an
         output could not be written: disk full, permission; the message names the path), or a failing
         cross-check row; the completed iterations are on disk and summary.json says which
    2    bad input (arguments, files, values), refused before anything runs: one line on stderr,
         `mjilc: error: ...` (`--debug` shows the traceback instead); nothing is written
    130  interrupted by SIGINT (Ctrl-C) or SIGTERM, also during the output phase and by a second signal; the
         completed iterations and a summary.json saying "interrupted" (and what is missing) are on disk
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from .errors import ConfigError
from .startup import Terminated  # raised by the SIGTERM handler, which must import nothing


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (ConfigError), handled like every other bad input."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ConfigError(f"{self.prog}: {message} (see '{self.prog} --help')")


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def _crosscheck(args: argparse.Namespace) -> int:
    from .experiments.crosscheck import suite

    chosen = suite(args.robot, figure=args.figure)  # the one choice of table, by name, before anything runs
    if args.figure is not None:  # an output file: checked before the cases run, like every command's outputs
        from .io.outputs import check_existing_file, check_output_file

        check_output_file(args.figure, key="--figure")
        check_existing_file(args.figure, force=args.force, key="--figure")
    cases = chosen.rows(args.timestep, args.figure)
    print(chosen.table(cases))
    failed = [c for c in cases if not c.passed]
    print(f"{len(cases) - len(failed)} passed, {len(failed)} failed")
    if args.figure is not None:
        print(f"wrote {args.figure}")
    return 1 if failed else 0

def _replay(args: argparse.Namespace) -> int:
    from .servo.replay import format_replay, replay

    result = replay(args.params, args.logs, integrator=args.integrator, out=args.out, force=args.force)
    print(format_replay(result))
    print(f"wrote {Path(args.out) / 'replay.json'} and {len(result['logs'])} figure(s) in {args.out}")
    return 0


def _identify(args: argparse.Namespace) -> int:
    from .servo.identify import format_identify, identify

    result = identify(args.logs, model=args.model, validate_kp=args.validate_kp, loto=args.loto, out=args.out,
                      force=args.force, progress=True if args.progress else None)
    print(format_identify(result))
    print(f"wrote {Path(args.out) / 'identified.toml'}, identify.json, identify.rrd and "
          f"{len(result['training']) + len(result['held_out'])} figure(s) in {args.out}")
    return 0 if result["converged"] and all(lo["converged"] for lo in result.get("loto", [])) else 1


def kp_or_none(text: str) -> float | None:
    if text.strip().lower() == "none":
        return None
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a kp >= 0 or 'none', got {text!r}")
    return value


def nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:  # the real bound, also for a negative value (-1 was once told ">= 0")
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def _guard_convergence(exp, allow: bool) -> list:
    """The divergence guard of every conventional approach: refuse "diverges" (unless `allow`), warn on
    "inconclusive"; returns the reports for the summary."""
    from .experiments.runner import check_convergence

    reports = check_convergence(exp)
    for name, report in reports:
        if report.decision == "diverges":
            text = (f"approach {name!r}: the guard predicts divergence on the friction-free loop ({report.criterion} "
                    f"= {report.value:.4f} > 1)")
            if not allow:
                raise ConfigError(f"{text}; lower gamma, retune delta or Q, or pass --allow-divergent to run it anyway")
            print(f"mjilc: warning: {text}; running anyway (--allow-divergent)", file=sys.stderr)
        elif report.decision == "inconclusive":
            print(f"mjilc: warning: approach {name!r}: convergence not shown ({report.message}); running it, it stops "
                  "by itself at 10x its initial error", file=sys.stderr)
    return reports


def _run(exp, args, plants=None, rrd_name=None) -> int:
    from .experiments.runner import run_experiment
    from .io.outputs import check_output_dir

    if getattr(args, "no_rerun", False):
        exp = exp.with_overrides(outputs={**exp.outputs, "rerun": False})
    check_output_dir(args.out, force=args.force)  # before the convergence guard: a bad --out is found first
    guard = _guard_convergence(exp, args.allow_divergent)
    try:
        summary = run_experiment(exp, args.out, force=args.force, plants=plants, quiet=args.quiet,
                                 rrd_name=rrd_name, guard=guard, threads=getattr(args, "threads", None))
    except KeyboardInterrupt as exc:  # a signal held while summary.json was written: the exit follows the summary
        summary = getattr(exc, "summary", None)  # (a completed run stays completed: exit 0, as the file says)
        if summary is None:
            raise
    if summary["status"] == "interrupted":
        print(f"mjilc: {summary['message']}; the completed iterations are in {args.out}", file=sys.stderr)
        return 130
    if summary["status"] == "failed":
        print(f"mjilc: failed: {summary['message']}; the completed iterations are in {args.out}", file=sys.stderr)
        return 1
    if summary["status"] == "diverged":
        print(f"mjilc: diverged: {summary['message']}; the completed iterations are in {args.out}", file=sys.stderr)
        return 1
    if not args.quiet:
        _print_table(summary)
        written = summary.get("outputs", {}).get("written", [])
        print(f"wrote {len(written)} file(s) in {args.out}: {', '.join(written)}")  # where the outputs are
    return 0


def _print_table(summary: dict) -> None:
    for plant, res in summary["results"].items():
        w = max(16, *(len(n) for n in res))
        print(f"{plant} plant: ||r - x_k||_2 [rad]")
        limited = any("samples_at_limit" in r for r in res.values())  # [plant] u_max: the last trial's use of it
        head = f" {'at limit':>8} {'max |u|':>8}" if limited else ""
        print(f"  {'approach':<{w}} {'k=0':>8} {'k=1':>8} {'k=5':>8} {'final':>8}{head}  estimated f_c")
        for name, r in res.items():
            cells = [f"{r[k]:8.4f}" if r[k] is not None else f"{'-':>8}" for k in ("norm_0", "norm_1", "norm_5", "final")]
            if limited:
                cells += [f"{r['samples_at_limit'][-1]:8d}", f"{r['largest_request'][-1]:8.4f}"] \
                    if r.get("samples_at_limit") else [f"{'-':>8}"] * 2
            shown = [f"{v:.4f}" if not isinstance(v, list) else "(" + ", ".join(f"{x:.3g}" for x in v) + ")"
                     for v in r.get("fc_per_estimation", [])]
            if len(shown) > 4:  # a tracking learner estimates after every trial: the first two and the last
                shown = [*shown[:2], "...", f"{shown[-1]} ({len(shown)} estimates)"]
            fc = ", ".join(shown)
            print(f"  {name:<{w}} {' '.join(cells)}  {fc}")
    if "plant_agreement" in summary:
        pa = summary["plant_agreement"]
        print(f"largest relative difference between the plants' curves: {100 * pa['max_relative_difference']:.3f} %")
    if any("samples_at_limit" in r for res in summary["results"].values() for r in res.values()):
        print("at limit: samples of the last trial the drive limit clipped or the learner put on it; max |u|: its "
              "largest requested torque [N m] (summary.json: per trial)")
    print(f"wall time: {summary['wall_time_s']['total']:.1f} s")


def _paper(args: argparse.Namespace) -> int:
    from .io.config import paper_experiment

    plants = ("mujoco", "analytic") if args.plant == "both" else (args.plant,)
    exp = paper_experiment(plant=plants[0], iterations=args.iterations, seed=args.seed)
    return _run(exp, args, plants=plants, rrd_name="paper.rrd")


def _run_file(args: argparse.Namespace) -> int:
    from .io.config import load

    exp = load(args.experiment)
    if args.out is None:
        args.out = str(Path("results") / exp.name)
    plants = None
    if args.plant is not None:
        plants = ("mujoco", "analytic") if args.plant == "both" else (args.plant,)
        exp = exp.with_overrides(plant_kind=plants[0])
    if args.iterations is not None:  # --iterations as for `mjilc paper`
        exp = exp.with_overrides(iterations=args.iterations)
    return _run(exp, args, plants=plants)


def cutoff_arg(text: str) -> float | None:
    if text.lower() == "none":
        return None
    return positive_float(text)


def _analyze(args: argparse.Namespace) -> int:
    from .io.config import LIFTED_MAX_N
    from .experiments.analyze import analyze, format_result

    N = round(4.0 / args.T)  # the paper reference lasts 4 s
    if N > LIFTED_MAX_N:
        raise ConfigError(f"--T {args.T!r} s gives N = {N} samples of the 4 s paper reference; the lifted analysis "
                          f"forms dense N x N matrices and is bounded to N <= {LIFTED_MAX_N}; use --T >= "
                          f"{4.0 / LIFTED_MAX_N:.4g}")

    result = analyze(injection=args.injection, T=args.T, gamma=args.gamma, delta=args.delta, cutoff=args.cutoff,
                     order=args.order, out=args.out, force=args.force)
    print(format_result(result))
    print(f"wrote {Path(args.out) / 'convergence.json'} and {Path(args.out) / 'convergence.png'}")
    return 0


def _transfer(args: argparse.Namespace) -> int:
    from .io.config import build
    from .experiments.runner import make_plant, true_friction
    from .experiments.transfer import format_rows, run_transfer

    exp = build({"plant": {"kind": args.plant}, "experiment": {"seed": args.seed}})
    result = run_transfer(lambda: make_plant(exp, args.plant), args.out, iterations=args.iterations, seed=args.seed,
                          controller=exp.controller, noise_variance=exp.noise_variance,
                          true_friction=true_friction(exp), force=args.force, plant_name=args.plant)
    if not args.quiet:
        print(f"||r - x||_2 [rad], {args.plant} plant, mean of 3 noise seeds; learned on the first motion only")
        print(format_rows(result["rows"]))
        print(_wrote(args.out, [n for n in ("transfer.csv", "transfer.json", "transfer.png")
                                if (Path(args.out) / n).is_file()]))
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from .experiments.sweep import SweepError, format_summary, run_sweep

    try:
        s = run_sweep(args.sweep, args.out, workers=args.workers, scheduler=args.scheduler,
                      scheduler_timeout=args.scheduler_timeout, quick=args.quick, force=args.force,
                      progress=False if args.quiet else None, threads=args.threads)
    except SweepError as exc:
        if args.debug:
            raise
        print(f"mjilc: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a full disk mid-sweep: sweep.json says "failed" (mjilc.io.disk, docs/faults.md)
        if args.debug:
            raise
        from .io.disk import sweep_failed
        from .experiments.sweep import default_out
        from .io.outputs import write_json

        folder = args.out or default_out(args.sweep)
        print(f"mjilc: failed: {sweep_failed(folder, exc, write_json=write_json)}", file=sys.stderr)
        return 1
    if s["status"] == "interrupted":
        print(f"mjilc: {s['message']}", file=sys.stderr)
        return 130
    if not args.quiet:
        print(format_summary(s))
        print(_wrote(s["out"], _sweep_files(s["out"])))
    return 0


def _sweep_files(folder: str) -> list[str]:
    from .experiments.sweep_outputs import OUTPUT_FILES

    return [name for name in OUTPUT_FILES if (Path(folder) / name).is_file()]


def _wrote(folder: str | Path, names: Sequence[str]) -> str:
    """The line every command ends with: what it wrote and where (the house's wording)."""
    return f"wrote {len(names)} file(s) in {folder}: {', '.join(names)}"


def _bench(args: argparse.Namespace) -> int:
    from .experiments.bench import format_bench, run_bench, write_bench

    from .io.outputs import check_existing_file, check_output_file

    out = check_output_file(args.out)  # a regular file or a new name: never a device, a folder or a symlink
    check_existing_file(out, force=args.force)  # the folders' rule for a file: an existing one only with --force
    result = run_bench(quick=args.quick)
    print(format_bench(result))
    check_output_file(out)  # again: the path may have changed while the benchmarks ran
    write_bench(out, result)
    print(f"wrote {out}")
    return 0


def _add_output_options(p: argparse.ArgumentParser, out_default: str | None, *, shown: str | None = None,
                        quiet: str | None = None) -> None:
    """--out (default `out_default`, described as `shown`), --force and, if `quiet` says what it silences, --quiet."""
    p.add_argument("--out", default=out_default, help=f"output folder (default {shown or out_default})")
    p.add_argument("--force", action="store_true", help="write into a non-empty output folder")
    if quiet:
        p.add_argument("--quiet", action="store_true", help=quiet)


def _add_run_options(p: argparse.ArgumentParser, out_default: str | None) -> None:
    _add_output_options(p, out_default, shown=out_default or "results/NAME", quiet="no progress bar and no table")
    p.add_argument("--no-rerun", action="store_true", help="do not write the Rerun recording")
    p.add_argument("--allow-divergent", action="store_true",
                   help="run a design the convergence criterion predicts to diverge (it stops at 10x the initial error)")
    _add_threads_option(p)


def _add_threads_option(p: argparse.ArgumentParser, what: str = "the cores") -> None:
    p.add_argument("--threads", type=positive_int, default=None,
                   help=f"MuJoCo threads for the lock-step batch of episodes (default: {what})")


def build_parser() -> argparse.ArgumentParser:
    from .plants.mujoco import DEFAULT_TIMESTEP

    parser = _Parser(prog="mjilc", description="mjilc: iterative learning control and learned friction "
                     "feed-forward on a MuJoCo robot joint (Norrlof & Gunnarsson 2020). See the README.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("crosscheck", help="MuJoCo against the exact plant: table of gaps; exit 1 on a failure")
    p.add_argument("--timestep", type=positive_float, default=DEFAULT_TIMESTEP, help="MuJoCo timestep [s]")
    p.add_argument("--robot", default="single_joint", metavar="ROBOT",
                   help="the table: single_joint (the paper's joint, the default), puma560 or two_link (need "
                        "mjilc[reference]), or the xl330 servo (docs/servo.md)")
    p.add_argument("--figure", default=None,
                   help="write the single joint's LuGre breakaway and hysteresis figure (PNG) here")
    p.add_argument("--force", action="store_true", help="overwrite an existing --figure file")
    p.set_defaults(func=_crosscheck)

    p = sub.add_parser("paper", help="reproduce the paper's Section 6 (Figs. 3-5): CSV, JSON, PNG and .rrd")
    p.add_argument("--plant", choices=("mujoco", "analytic", "both"), default="mujoco", help="plant (default mujoco)")
    p.add_argument("--iterations", type=positive_int, default=50, help="iterations per approach (default 50)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="noise seed (default 0)")
    _add_run_options(p, "results/paper")
    p.set_defaults(func=_paper)

    p = sub.add_parser("analyze", help="convergence of a conventional ILC design: eq. 4-5, lifted criteria, "
                                        "predicted against measured")
    p.add_argument("--injection", choices=("reference", "torque"), default="reference", help="ILC input point")
    from .learning.ilc import ConventionalILC as C  # the defaults live in the dataclasses that own them
    from .control.feedback import ControllerParams

    p.add_argument("--T", type=positive_float, default=ControllerParams.T,
                   help=f"sample time [s] (default {ControllerParams.T:g})")
    p.add_argument("--gamma", type=finite_float, default=C.gamma, help=f"L = gamma q^delta: gain (default {C.gamma:g})")
    p.add_argument("--delta", type=nonnegative_int, default=C.delta,
                   help=f"L = gamma q^delta: lead [samples] (default {C.delta})")
    p.add_argument("--cutoff", type=cutoff_arg, default=C.cutoff,
                   help=f"Q cut-off [rad/s], or 'none' (default {C.cutoff:g})")
    p.add_argument("--order", type=positive_int, default=C.order, help=f"Q's Butterworth order (default {C.order})")
    _add_output_options(p, "results/analysis")
    p.set_defaults(func=_analyze)

    p = sub.add_parser("transfer", help="learn on the paper reference, replay on motions never seen: ILC signal "
                                         "against a learned friction model")
    p.add_argument("--plant", choices=("mujoco", "analytic"), default="mujoco", help="plant (default mujoco)")
    p.add_argument("--iterations", type=positive_int, default=20, help="ILC learning iterations (default 20)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="noise seed (default 0)")
    _add_output_options(p, "results/transfer", quiet="no table")
    p.set_defaults(func=_transfer)

    p = sub.add_parser("sweep", help="Monte Carlo and parameter studies: an experiment file plus a [sweep] table, "
                                      "on local cores or a Dask cluster")
    p.add_argument("sweep", help="SWEEP.toml")
    _add_output_options(p, None, shown="results/NAME-sweep", quiet="no progress and no table")
    p.add_argument("--workers", type=positive_int, default=None, help="local processes (default: the cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the tasks on this Dask scheduler, e.g. tcp://host:8786 (needs mjilc[distributed])")
    p.add_argument("--scheduler-timeout", type=positive_float, default=10.0, help="seconds to reach it (default 10)")
    p.add_argument("--quick", action="store_true", help="2 seeds, 2 values per grid key, <= 3 iterations")
    _add_threads_option(p, "the cores / the workers; threads x workers <= the cores")
    p.set_defaults(func=_sweep)

    p = sub.add_parser("bench", help="benchmarks: overhead beside MuJoCo's own speed, protocol time, memory, "
                                      "ILC update cost against trial length")
    p.add_argument("--quick", action="store_true", help="fewer repeats and iterations (well under a minute)")
    p.add_argument("--out", default="bench.json", help="JSON file to write (default bench.json)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.set_defaults(func=_bench)

    p = sub.add_parser("replay", help="free-run the XL330 servo model on BAM's logs: MAE table, replay.json, "
                                       "figures (docs/servo.md)")
    p.add_argument("params", metavar="PARAMS", help="parameter file: a BAM JSON (e.g. m1.json) or our TOML")
    p.add_argument("logs", metavar="LOG", nargs="+", help="BAM log files (.json or .json.gz, raw or processed)")
    p.add_argument("--integrator", choices=("bam", "mujoco", "reference"), default="bam",
                   help="bam = BAM 1.0.2's discretisation (default), mujoco, or the scipy reference")
    _add_output_options(p, "results/replay")
    p.set_defaults(func=_replay)

    p = sub.add_parser("identify", help="fit the XL330 servo model to BAM's logs by least squares: identified.toml, "
                                         "identify.json, figures, .rrd (docs/servo.md)")
    p.add_argument("logs", metavar="LOG", nargs="+", help="BAM log files (.json or .json.gz, raw or processed)")
    p.add_argument("--model", choices=("m1", "m2", "m3", "m4", "m5", "m6", "ours"), default="ours",
                   help="the model to fit (default ours: M3 and a temperature-dependent R, docs/servo.md)")
    p.add_argument("--validate-kp", type=kp_or_none, default=800.0, metavar="KP",
                   help="hold out the logs at this kp (default 800), or 'none' to fit on all")
    p.add_argument("--loto", action="store_true", help="also fit leaving each trajectory out in turn")
    p.add_argument("--progress", action="store_true", help="progress lines on stderr even when it is not a terminal")
    _add_output_options(p, "results/identify")
    p.set_defaults(func=_identify)

    p = sub.add_parser("run", help="run an experiment file (TOML); see the README for the schema")
    p.add_argument("experiment", help="EXPERIMENT.toml")
    p.add_argument("--plant", choices=("mujoco", "analytic", "both"), default=None,
                   help="plant (default: the file's plant.kind); both = MuJoCo, then the analytic reference")
    p.add_argument("--iterations", type=positive_int, default=None,
                   help="trials per approach, iteration 0 included (default: the file's experiment.iterations)")
    _add_run_options(p, None)
    p.set_defaults(func=_run_file)
    return parser


def _interrupt_once(signum, frame) -> None:
    """The program's SIGINT handler: the first Ctrl-C ends the run as Python's own handler does (KeyboardInterrupt);
    any later one is ignored, so it cannot kill the process while it writes its summary or exits, which would turn
    the truthful exit 130 into death by the signal (-2). A second signal while the summary is written is still
    noted by `mjilc.learning.driver.held_signals`."""
    _ignore_both()
    raise KeyboardInterrupt


def _terminate(signum, frame) -> None:
    """The program's SIGTERM handler outside the runs' own (`mjilc.learning.driver.interrupts`): SIGTERM ends any command
    as Ctrl-C does (exit 130, one line; a run's summary says "interrupted"), never by the signal (-15). It imports
    nothing (`Terminated` lives in `mjilc.startup`): it may run in the middle of scipy's import."""
    _ignore_both()  # once: a second one cannot kill the ending
    raise Terminated()


def _ignore_both() -> None:
    """The first of SIGINT and SIGTERM ends the command; from then on both are ignored (a SIGTERM right after a
    Ctrl-C raised in the middle of its ending, a traceback), except where the ending holds them on purpose
    (`mjilc.learning.driver.held_signals` notes them while a summary is written)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


# Python's words when a signal was caught while its Python handler was set and the handler is SIG_IGN by the
# time it would run (SIGINT and SIGTERM sent together: the first one's handler ignores both)
_RACES = frozenset(f"Signal {int(s)} ignored due to race condition" for s in (signal.SIGINT, signal.SIGTERM))


def _redeliver(unraisable) -> None:
    """`sys.unraisablehook` of the program: a signal's exception raised while Python ran a finalizer or a weakref
    callback (e.g. matplotlib's, during garbage collection) is printed as "Exception ignored in ..." and
    swallowed, and the command would go on and exit 0. Here the signal is delivered again instead: its handler is
    put back and the signal raised, so the exception comes in the interrupted code (docs/faults.md, "Endings")."""
    exc = unraisable.exc_value
    if isinstance(exc, OSError) and str(exc) in _RACES:
        return  # a second signal that came with the first: its handler is SIG_IGN by now (once), as it should be
    if isinstance(exc, Terminated):
        sig, handler = signal.SIGTERM, _terminate
    elif isinstance(exc, KeyboardInterrupt):
        sig, handler = signal.SIGINT, _interrupt_once
    else:
        sys.__unraisablehook__(unraisable)
        return
    if signal.getsignal(sig) == signal.SIG_IGN:  # the handler's "once" already spent on the swallowed exception
        signal.signal(sig, handler)
    signal.raise_signal(sig)


def main(argv: Sequence[str] | None = None) -> int:
    """The `mjilc` program (argv None: `sys.argv`, with the program's signal handling) or one call of it from
    Python (argv given: the process's signal handlers are left as they are)."""
    program = argv is None
    from .startup import during_startup  # installed by `import mjilc` in the program (mjilc.startup)

    if program and signal.getsignal(signal.SIGINT) in (signal.default_int_handler, during_startup):
        signal.signal(signal.SIGINT, _interrupt_once)  # an inherited SIG_IGN is kept
    if program and signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, during_startup):
        signal.signal(signal.SIGTERM, _terminate)  # every command, not only while a run drives its trials
    if program:
        sys.unraisablehook = _redeliver  # a signal's exception swallowed by a finalizer is delivered again
    status = _main(argv)
    if program:  # the command has ended truthfully (its summary written); a late signal must not undo its status
        # SIG_IGN, not a handler: at exit CPython puts every Python-level handler back to SIG_DFL, and a SIGINT
        # then (a completed run's last instant) ended the process by the signal, -2, after summary.json said
        # "completed"; an ignored signal stays ignored through the interpreter's finalization
        while True:
            try:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
                signal.signal(signal.SIGTERM, signal.SIG_IGN)
                break
            except KeyboardInterrupt:  # a signal in this very instant (Terminated is one too): the status stands
                continue
        if status == 130:
            _interrupt_was_handled()
    return status


def _interrupt_was_handled() -> None:
    """CPython marks a KeyboardInterrupt raised inside code that a C extension ran with `PyRun_String` (some do
    while they import) as unhandled, even when mjilc caught it, and then ends the process by SIGINT (exit -2)
    instead of the 130 returned (seen for `crosscheck` interrupted while importing). The interrupt was handled:
    the mark is cleared (a private CPython variable, so any failure to reach it changes nothing)."""
    try:
        import ctypes

        ctypes.c_int.in_dll(ctypes.pythonapi, "_Py_UnhandledKeyboardInterrupt").value = 0
    except (ImportError, ValueError, AttributeError, OSError):
        pass


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]  # accepted anywhere: before or after the subcommand
    try:
        args = build_parser().parse_args(argv)
        args.debug = debug
        func: Callable[[argparse.Namespace], int] = args.func
        return func(args)
    except ConfigError as exc:
        if debug:
            raise
        print(f"mjilc: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        from .io.endings import interrupted_line  # names the signal and the command (docs/faults.md)

        print(interrupted_line(exc, argv), file=sys.stderr)
        return 130
    except ImportError as exc:
        signal_exc = _interrupt_behind(exc)
        if signal_exc is None:
            raise
        from .io.endings import interrupted_line

        print(interrupted_line(signal_exc, argv), file=sys.stderr)
        return 130


def _interrupt_behind(exc: BaseException) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt (or `Terminated`) an ImportError was raised from, if any: a C extension whose
    initialisation runs Python code (pybind11's, MuJoCo's `mujoco._specs`) turns a signal's exception raised
    there into "ImportError: initialization failed" chained to it; that is the signal's ending, not an error."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["build_parser", "cutoff_arg", "finite_float", "kp_or_none", "main", "nonnegative_int", "positive_float",
           "positive_int"]
