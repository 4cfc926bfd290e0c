"""The ``parastab`` command line.

Exit codes: 0 success, 1 a failed analysis (an integration that failed, a value the
model rejects mid-run, an output that cannot be written), 2 a usage error (bad
arguments, a bad case file, a missing optional dependency), 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
import typing
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _layout as layout
from ._config import config_text
from ._errors import ParameterError, SimulationError
from ._text import linear_report, table
from .case import Case, CaseFileError, _one_line, load_case
from .landing import LandingScatter
from .linear import MAX_THREADS, delay_analysis, linear_analysis
from .montecarlo import MonteCarloResult
from .system import System

if typing.TYPE_CHECKING:
    from .critical import Kind

#: Output formats by file extension, and the modules each needs beyond pandas.
TABLE_FORMATS = {".csv": (), ".parquet": ("pyarrow", "fastparquet"), ".json": ()}


class UsageError(Exception):
    """A command was asked for something it cannot do: exit code 2."""


def _need(feature: str, modules: Sequence[str], install: str) -> None:
    if modules and not any(importlib.util.find_spec(m) for m in modules):
        raise UsageError(f"{feature} needs {' or '.join(modules)}; install it with {install}")


def _need_matplotlib(feature: str) -> None:
    _need(feature, ("matplotlib",), 'pip install "parastab[plot]"')


def _table_path(path: Path, allowed: Sequence[str]) -> Path:
    suffix = path.suffix.lower()
    if suffix not in allowed:
        raise UsageError(
            f"--out {path}: the extension {suffix or '(none)'} is not a known format; "
            f"use one of {', '.join(allowed)}"
        )
    _need(f"writing {path.name}", TABLE_FORMATS[suffix], "pip install pyarrow")
    # Checked before the run, which may be long, rather than when it is over.
    if path.is_dir():
        raise UsageError(f"--out {path}: is a directory; give a file name")
    folder = path.parent
    if not folder.is_dir():
        raise UsageError(f"--out {path}: the directory {folder} does not exist")
    return path


def _write_table(frame: Any, path: Path) -> None:
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame.to_csv(path, index=False)
    elif suffix == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        frame.to_json(path, orient="records", indent=1)


# --- paper -----------------------------------------------------------------------------


def _paper(args: argparse.Namespace) -> int:
    _need_matplotlib("parastab paper")
    from ._paper_report import write_paper_report

    start = time.perf_counter()
    report = write_paper_report(Path(args.out))
    print(report.markdown)
    elapsed = time.perf_counter() - start
    print(f"wrote {len(report.files)} files to {args.out}/ in {elapsed:.1f} s")
    return 0


# --- analyze ---------------------------------------------------------------------------


def _header(case: Case) -> None:
    print(f"# {case.title}")
    print(f"case file: {case.path}; system from {case.system.kind}")
    print()


def _analyze(args: argparse.Namespace) -> int:
    case = load_case(args.case)
    _header(case)
    system = case.system
    delayed = system.lag == "delay" and (system.tau1 != 0.0 or system.tau3 != 0.0)
    analysis = delay_analysis(system) if delayed else linear_analysis(system)
    print("\n".join(linear_report(system, analysis, modes=True)))
    lines = nonlinear_report(case)
    if lines:
        print()
        print("\n".join(lines))
    return 0


def _stability(lambda_p: float) -> str:
    return "stable" if lambda_p < 0.0 else "unstable"


def _trims_report(system: Any) -> list[str]:
    from .steady import trims

    found = trims(system)
    lines = ["## Trims (still air)", ""]
    rows = []
    for t in found:
        lp = t.linearize().lambda_p
        rows.append(
            [
                f"{np.degrees(t.alpha1):.3f}",
                f"{np.degrees(t.alpha3):.3f}",
                f"{np.degrees(t.glide_angle):.3f}",
                f"{t.descent_speed:.5f}",
                f"{t.horizontal_speed:.5f}",
                f"{np.degrees(t.tilt3):.3f}",
                f"{lp:+.3g}",
                _stability(lp),
            ]
        )
    header = [
        "alpha1 (deg)",
        "alpha3 (deg)",
        "glide angle (deg)",
        "descent speed",
        "horizontal speed",
        "payload tilt (deg)",
        "largest Re(root)",
        "",
    ]
    lines += table(header, rows) if rows else ["(none found)"]
    lines += ["", "Speeds in units of C0; the angles of attack and tilts from the vertical."]
    return lines


def _critical_report(system: System, kinds: Sequence[str]) -> list[str]:
    from .critical import critical_disturbance

    lines = ["## Critical disturbance", ""]
    rows = []
    for kind in kinds:
        c = critical_disturbance(system, typing.cast("Kind", kind))
        lo, hi = c.interval
        rows.append([kind, f"{c.value:.4f}", f"[{lo:.4f}, {hi:.4f}]", c.units])
    lines += table(["kind", "critical value", "interval", "units"], rows)
    lines += [
        "",
        "The smallest disturbance from steady descent whose response diverges over t* 0-800.",
    ]
    return lines


def _orbits_report(system: Any, settings: Any) -> list[str]:
    from .orbits import continuation

    b = continuation(system, settings.parameter, settings.bounds, n_points=settings.n_points)
    name = settings.parameter
    body = ("parachute", "riser", "payload")[b.body - 1]
    lines = [
        f"## Limit cycles in {name}",
        "",
        f"Hopf point at {name} = {b.hopf:.6g} (roots +-{b.hopf_frequency:.4f}i); "
        f"{len(b)} orbits, {int(b.stable.sum())} stable, {int(b.stable_in_plane.sum())} "
        f"stable in their plane; stopped: {b.stop_reason}.",
        "",
    ]
    step = max(1, len(b) // 10)
    rows = []
    for k in [*range(0, len(b), step), *([len(b) - 1] if (len(b) - 1) % step else [])]:
        o = b.orbits[k]
        amp = o.amplitude_deg
        rows.append(
            [
                f"{b.parameter[k]:.6g}",
                f"{o.period:.5g}",
                f"{amp[0]:.4g}",
                f"{amp[1]:.4g}",
                f"{amp[2]:.4g}",
                f"{o.largest_multiplier:.6f}",
                "stable" if o.stable else "unstable",
                {True: "stable", False: "unstable", None: "-"}[o.stable_in_plane],
            ]
        )
    header = [
        name,
        "period",
        "parachute amp. (deg)",
        "riser amp. (deg)",
        "payload amp. (deg)",
        "largest multiplier",
        "3D",
        "in plane",
    ]
    lines += table(header, rows)
    for f in b.folds:
        lines.append("")
        lines.append(
            f"Fold at {name} = {f.parameter:.6g}: {body} amplitude "
            f"{f.amplitude_deg[b.body - 1]:.4g} deg, period {f.period:.5g}."
        )
    return lines


def nonlinear_report(case: Case) -> list[str]:
    """The trims, critical disturbances and limit cycles a case's ``[analysis]`` table asks
    for (the trims by default), as Markdown lines. The limit cycles of a lagged system get a
    note instead."""
    settings = case.analysis
    system = case.system
    lines: list[str] = []
    parts = []
    if settings.trims:
        try:
            parts.append(_trims_report(system))
        except (ParameterError, SimulationError) as exc:
            # Listed by default: a system the search cannot take still gets its analysis.
            parts.append(["## Trims (still air)", "", f"not computed: {_one_line(str(exc))}"])
    if settings.critical:
        parts.append(_critical_report(system, settings.critical))
    if settings.orbits is not None:
        if system.tau1 != 0.0 or system.tau3 != 0.0:
            name = settings.orbits.parameter
            note = "not computed: the monodromy does not carry a lagged system's lag states yet"
            parts.append([f"## Limit cycles in {name}", "", note])
        else:
            parts.append(_orbits_report(system, settings.orbits))
    for part in parts:
        if lines:
            lines.append("")
        lines += part
    return lines


# --- simulate --------------------------------------------------------------------------


def _with_attitude(case: Case, attitude: str | None) -> Case:
    """The case with ``--attitude`` in place of its ``integration.attitude``, if given."""
    if attitude is None:
        return case
    import dataclasses

    integration = dataclasses.replace(case.integration, attitude=attitude)
    return dataclasses.replace(case, integration=integration)


def _simulate(args: argparse.Namespace) -> int:
    case = _with_attitude(load_case(args.case), args.attitude)
    out = _table_path(Path(args.out or f"{case.path.stem}.csv"), (".csv", ".parquet"))
    if args.plot:
        _need_matplotlib("--plot")
    import pandas as pd

    res = case.simulate()
    _header(case)
    if res.t.size == 0:  # failed before its first output: nothing to report or write
        print(f"parastab: error: the integration failed: {res.message}", file=sys.stderr)
        return 1
    t0, t1 = case.integration.t_span
    print(f"integrated t* from {t0:g} to {res.t[-1]:.6g} (asked for {t1:g}): {res.message}")
    steps = f"{res.naccept} steps, {res.nreject} rejected, {res.nfev} evaluations"
    print(f"status {res.status}; {steps}")
    print()
    rows = []
    for label, times in zip(case.event_labels, res.t_events, strict=True):
        shown = ", ".join(f"{t:.6g}" for t in times[:5]) + (" ..." if len(times) > 5 else "")
        rows.append([label, len(times), shown or "-"])
    if rows:
        print("\n".join(table(["event", "crossings", "at t*"], rows)))
        print()
    angles = np.degrees(np.abs(res.y[list(layout.PITCH)]).max(axis=1))
    print(
        f"largest |θ1|, |θ2|, |θ3|: {angles[0]:.3f}°, {angles[1]:.3f}°, {angles[2]:.3f}°; "
        f"smallest riser force {res.riser_force.min():.6g}; "
        f"largest constraint residual {res.constraint_residual.max():.3g}"
    )
    names = case.system.state_names  # with first-order lags, the lag states last
    columns = {"t": res.t, **dict(zip(names, res.y, strict=True))}
    columns.update(riser_force=res.riser_force, constraint_residual=res.constraint_residual)
    _write_table(pd.DataFrame(columns), out)
    print(
        f"wrote {out} ({res.t.size} rows: t, the {len(names)} states, riser_force, "
        "constraint_residual)"
    )
    if args.plot:
        png = out.with_suffix(".png")
        _simulation_figure(case, res, png)
        print(f"wrote {png}")
    if not res.success:
        print(f"parastab: error: the integration failed: {res.message}", file=sys.stderr)
        return 1
    return 0


def _simulation_figure(case: Case, res: Any, png: Path) -> None:
    from matplotlib.figure import Figure

    from . import plot

    fig = Figure(figsize=(10.0, 4.0), layout="constrained")
    history, path = fig.subplots(1, 2, width_ratios=(2, 1))
    plot.time_history(res, history)
    history.legend(fontsize="small")
    plot.trajectory(res, path)
    fig.suptitle(case.title)
    fig.savefig(png, dpi=100)


# --- montecarlo ------------------------------------------------------------------------


def _montecarlo(args: argparse.Namespace) -> int:
    case = _with_attitude(load_case(args.case), args.attitude)
    if case.montecarlo is None:
        raise CaseFileError(case.path, "montecarlo", "the case file has no [montecarlo] table")
    default = f"{case.path.stem}-montecarlo.csv"
    out = _table_path(Path(args.out or default), tuple(TABLE_FORMATS))
    if args.plot:
        _need_matplotlib("--plot")
    _header(case)
    with warnings.catch_warnings():
        # Ctrl-C: monte_carlo warns and keeps the finished samples; reported below instead.
        warnings.filterwarnings("ignore", "interrupted", RuntimeWarning)
        mc = case.run_monte_carlo(progress=not args.no_progress, n_threads=args.threads)
    n = len(mc.summary)
    if n == 0:
        print("interrupted before any sample finished", file=sys.stderr)
        return 130
    p, lo, hi = mc.probability_of_divergence()
    diverged = int(mc.summary["diverged"].sum())
    settings = case.montecarlo
    print(
        f"{n} samples ({settings.sampling}, seed {settings.seed}), "
        f"divergence at a payload tilt >= {settings.divergence_deg:g}°"
    )
    print(f"P(divergence) = {p:.4f}  (95% Wilson interval {lo:.4f} to {hi:.4f}; {diverged} of {n})")
    print()
    quantiles = mc.quantiles()
    rows = [[f"{q:g}", *(f"{v:.3f}" for v in quantiles.loc[q])] for q in quantiles.index]
    print("\n".join(table(["quantile", "largest θ1, deg", "largest θ3, deg"], rows)))
    print()
    scatter = _landing_report(mc, case)
    _write_table(mc.summary, out)
    print(f"wrote {out} ({n} rows, one per sample)")
    report = out.with_name(f"{out.stem}-report.json")
    report.write_text(json.dumps(mc.report(), indent=1) + "\n")
    print(f"wrote {report} (the study in numbers)")
    if args.plot:
        png = out.with_suffix(".png")
        _montecarlo_figure(case, mc, scatter, png)
        print(f"wrote {png}")
    if mc.interrupted:
        print(f"parastab: interrupted after {n} of {settings.n} samples", file=sys.stderr)
        return 130
    return 0


def _landing_report(mc: MonteCarloResult, case: Case) -> LandingScatter | None:
    """Print where a landing study's samples landed; its scatter, if it has one."""
    if mc.landing_units is None:
        return None
    unit = mc.landing_units
    points = mc.landing_points()
    n = len(mc.summary)
    print(
        f"released at {case.altitude:g} {unit}: {len(points)} of {n} samples landed "
        f"(the others diverged or were still falling at t* = {case.integration.t_span[1]:g})"
    )
    if len(points) < 2:
        print()
        return None
    s = mc.landing_scatter()
    flight = mc.summary.filter(like="time_of_flight").iloc[:, 0]
    drift = mc.summary.filter(like="drift_").iloc[:, 0]
    time_unit = "s" if unit == "m" else "t*"
    print(
        f"landing point: mean {s.mean[0]:.4g} {unit} north, {s.mean[1]:.4g} {unit} east; "
        f"drift {drift.mean():.4g} {unit} on average; time of flight "
        f"{flight.min():.4g} to {flight.max():.4g} {time_unit}"
    )
    rows = [
        [
            f"{e.k:g}σ",
            f"{e.probability:.2%}",
            f"{e.semi_major:.4g}",
            f"{e.semi_minor:.4g}",
            f"{e.orientation:.1f}",
        ]
        for e in s.ellipses
    ]
    header = ["ellipse", "normal content", f"semi-major, {unit}", f"semi-minor, {unit}"]
    print("\n".join(table([*header, "major axis, deg from north"], rows)))
    print(f"R50 (CEP) {s.r50:.4g} {unit}, R90 {s.r90:.4g} {unit}, R95 {s.r95:.4g} {unit}")
    print()
    return s


def _montecarlo_figure(
    case: Case, mc: MonteCarloResult, scatter: LandingScatter | None, png: Path
) -> None:
    from matplotlib.figure import Figure

    from . import plot

    fig = Figure(figsize=(10.0, 4.5) if scatter else (5.0, 4.5), layout="constrained")
    axes = fig.subplots(1, 2 if scatter else 1, squeeze=False)[0]
    angles = np.degrees(mc.summary["max_abs_th3"].to_numpy())
    axes[0].hist(angles[np.isfinite(angles)], bins=30, color="tab:blue")
    axes[0].axvline(case.montecarlo.divergence_deg if case.montecarlo else 60.0, color="k")
    axes[0].set(xlabel="largest |θ3|, deg", ylabel="samples", title="payload pitch")
    if scatter is not None:
        plot.landing(scatter, mc.landing_points(), axes[1], unit=mc.landing_units or "m")
        axes[1].set_title("landing points")
    fig.suptitle(case.title)
    fig.savefig(png, dpi=100)


# --- the parser ------------------------------------------------------------------------

_FORMATTER = argparse.RawDescriptionHelpFormatter


def _threads(text: str) -> int:
    """An argparse type: a thread count in [1, MAX_THREADS], else a usage error (exit 2)."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= MAX_THREADS:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a thread count; give an integer from 1 to {MAX_THREADS}"
        )
    return n


class _Version(argparse.Action):
    """--version: :func:`parastab.show_config`'s lines, unwrapped (argparse's own version
    action would refill them as one paragraph)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any, **kwargs: Any) -> None:
        print(config_text())
        parser.exit()


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="parastab",
        description="Dynamic stability of a nonrigid parachute and payload (Wolf, 1971).",
        epilog="Exit codes: 0 success, 1 failed analysis, 2 usage error, 130 interrupted. "
        "Case files: docs/case-files.md.",
    )
    parser.add_argument(
        "--version", action=_Version, help="print the version, the SIMD path and the CPU's features"
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    paper = commands.add_parser(
        "paper",
        help="reproduce the paper's sample stability analysis (Eqs. 32-36, Figs. 5-9)",
        description="Reproduce Wolf's sample stability analysis: the Eq. 34 roots beside the "
        "printed ones, the Eq. 35 coefficients, the λp sweeps of Figs. 5-8 with their "
        "stability boundaries, a root locus, and the Fig. 9 nonlinear responses at 5° and 10° "
        "with the linear solution. Writes PNGs, summary.md and summary.json, and prints the "
        "summary.",
        formatter_class=_FORMATTER,
    )
    paper.add_argument(
        "--out",
        default="parastab-paper",
        metavar="DIR",
        help="output directory (default: %(default)s)",
    )
    paper.set_defaults(run=_paper)

    analyze = commands.add_parser(
        "analyze",
        help="linear stability of a case: roots, modes, λp",
        description="Print the linear analysis about steady vertical descent of the case's "
        "system: G coefficients, roots, modes (frequency, damping, period, times to half "
        "and double), the axial root and λp.",
    )
    analyze.add_argument("case", metavar="CASE.toml", help="case file (docs/case-files.md)")
    analyze.set_defaults(run=_analyze)

    simulate = commands.add_parser(
        "simulate",
        help="run a case's nonlinear model; write its time history",
        description="Integrate the nonlinear model from the case's initial state with its "
        "[integration] settings, report its [events], and write t, the states, the riser "
        "force and the constraint residual to CSV or Parquet (by the extension of --out).",
    )
    simulate.add_argument("case", metavar="CASE.toml", help="case file (docs/case-files.md)")
    simulate.add_argument(
        "--out", metavar="FILE", help="output .csv or .parquet (default: CASE.csv, here)"
    )
    simulate.add_argument(
        "--plot", action="store_true", help="also write the angles and trajectory to FILE.png"
    )
    _attitude_option(simulate)
    simulate.set_defaults(run=_simulate)

    montecarlo = commands.add_parser(
        "montecarlo",
        help="a case's Monte Carlo dispersion study: P(divergence)",
        description="Run the case's [montecarlo] study with a progress bar, print the "
        "probability of divergence with its 95% Wilson interval and the quantiles of the "
        "largest pitch angles (and, for a case released at initial.altitude, where the "
        "samples landed: the mean point, the 1-3 sigma ellipses, R50, R90 and R95), and "
        "write one summary row per sample and the study's numbers as FILE-report.json.",
    )
    montecarlo.add_argument("case", metavar="CASE.toml", help="case file (docs/case-files.md)")
    montecarlo.add_argument(
        "--out",
        metavar="FILE",
        help="output .csv, .json or .parquet (default: CASE-montecarlo.csv, here)",
    )
    montecarlo.add_argument(
        "--threads", type=_threads, metavar="N", help="threads to run on (default: all cores)"
    )
    montecarlo.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    montecarlo.add_argument(
        "--plot",
        action="store_true",
        help="also draw the largest payload pitches and the landing points to FILE.png",
    )
    _attitude_option(montecarlo)
    montecarlo.set_defaults(run=_montecarlo)
    return parser


def _attitude_option(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--attitude",
        choices=("euler", "quaternion"),
        help="carry the attitudes as Euler angles or quaternions (docs/theory.md §5.3); "
        "default: the case's integration.attitude",
    )


def _error(message: object) -> None:
    print(f"parastab: error: {_one_line(str(message))}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 success, 1 a failed analysis, 2 a usage error (argparse exits with 2 itself),
        130 interrupted.
    """
    # Ctrl-C is caught around the whole command, from parsing the arguments on.
    try:
        parser = _parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        code: int = args.run(args)
    except (CaseFileError, UsageError) as exc:
        _error(exc)
        return 2
    except (ParameterError, SimulationError, OSError) as exc:
        _error(exc)
        return 1
    except MemoryError:
        # The case file's sizes are bounded before anything is allocated; this is the
        # machine running out while the analysis runs.
        _error("out of memory")
        return 1
    except KeyboardInterrupt:
        _error("interrupted")
        return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
