"""``parastab paper``: Wolf's sample stability analysis, reproduced end to end.

Everything is computed through the public API. The paper's printed numbers appear only
in the "paper" columns of the report, for the reader to compare; nothing is computed
from them.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from . import __version__, events, plot
from . import _layout as layout
from ._text import format_root, linear_report, table
from .aero import Polynomial
from .boundary import stability_boundary
from .linear import LINEAR_STATE_NAMES, LinearAnalysis, lambda_p, linear_analysis, roots_batch
from .model import pitched_state
from .simulate import SimulationResult, simulate
from .system import System, paper_sample

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# --- what the paper prints, for the comparison columns only -----------------------------

#: Eq. 34 as printed, in the order of LinearAnalysis.roots' pairs and real root.
PRINTED_EQ34 = ("-0.00004 ± 1.74i", "-0.0133 ± 0.208i", "-0.0048 ± 0.059i", "-0.0026")
#: Eq. 35 as printed: (A, B) per mode, the real root's coefficient last.
PRINTED_EQ35 = {
    "th1": (("-0.014", "0.000"), ("0.940", "0.041"), ("0.067", "0.066"), ("0.006", "")),
    "th3": (("-0.000", "0.000"), ("-0.889", "-0.167"), ("1.88", "0.540"), ("0.006", "")),
}
PRINTED_FIG9 = {
    "5": "turned back by the parachute; the oscillations eventually damp out",
    "10": "an uncontrolled divergence",
    "1": "linear and nonlinear agree within ±0.04°",
}

# --- the computations, and their settings ----------------------------------------------

#: Fig. 5's family: λp against C_Nα1, one curve per C_T1.
FIG5_CNA1 = (0.0, 1.5)
FIG5_CT1 = (0.8, 1.0, 1.2, 1.4)
#: Figs. 6–8: one parameter varied from the sample's values (Eq. 33). Fr's range starts
#: at the sample's Fr_m (Eq. 25), filled in at run time.
SWEEPS: dict[str, tuple[str, str, tuple[float, float] | None]] = {
    "fig6": ("r1g", "parachute mass fraction", (0.005, 0.15)),
    "fig7": ("r21", "riser length L2/L1", (0.5, 10.0)),
    "fig8": ("Fr", "Froude number", None),
}
FR_MAX = 100.0
N_SWEEP = 301
#: Fig. 9: the pitch displacements, the span and the angle whose crossing is reported.
FIG9_PITCHES = (5.0, 10.0)
FIG9_SPAN = (0.0, 800.0)
FIG9_SHOWN = 200.0
FIG9_RTOL = 1e-8
DIVERGED_DEG = 85.0
#: The 1° run that checks the nonlinear model against the linear solution
#: (docs/theory.md §2.7 item 6).
SMALL_PITCH = 1.0
#: The limit cycles past the paper (docs/theory.md §5.7): C_Nα1's range, the most orbits
#: per branch, and the steeply falling C_T1 whose branch has a fold.
BIFURCATION_BOUNDS = (1.0, 2.0)
BIFURCATION_POINTS = 14
FOLD_CT1 = (1.0, -20.0)
EQ36_CN1 = (1.0, 2.5)


@dataclass(frozen=True)
class PaperReport:
    """What ``parastab paper`` wrote: the summary (as in summary.json) and the files."""

    summary: dict[str, Any]
    markdown: str
    files: list[Path]


def _roots(lin: LinearAnalysis) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in lin.roots]


def _pitched_linear_state(degrees: float) -> NDArray[np.float64]:
    """The whole system pitched, velocity vertical, in the linear states: u = −θ, θ = θ0."""
    theta = degrees
    return np.array([-theta, theta, 0.0, -theta, theta, 0.0, theta])


def _figure(rows: int = 1, cols: int = 1, size: tuple[float, float] = (6.4, 4.2)) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(rows, cols, squeeze=False)


def _save(fig: Figure, out: Path, name: str, files: list[Path]) -> None:
    path = out / name
    fig.savefig(path, dpi=100)
    files.append(path)


# --- the sections ------------------------------------------------------------------------


def _fig5(base: System, out: Path, files: list[Path]) -> dict[str, Any]:
    x = np.linspace(*FIG5_CNA1, N_SWEEP)
    lp = lambda_p(CNa1=x, CT1=np.array(FIG5_CT1)[:, None])  # the sample's other values
    fig, axes = _figure()
    curves = {}
    for ct, row in zip(FIG5_CT1, lp, strict=True):
        boundary = stability_boundary(base.replace(CT1=ct), "CNa1", FIG5_CNA1)
        plot.lambda_p_sweep(
            x, row, axes[0, 0], parameter="CNa1", boundary=boundary, label=f"$C_{{T1}}$ = {ct:g}"
        )
        curves[f"CT1={ct:g}"] = {"lambda_p": row.tolist(), "boundary": boundary.tolist()}
    ax = axes[0, 0]
    ax.set_title("Fig. 5: λp against $C_{Nα1}$ and $C_{T1}$ (Eq. 33 otherwise)")
    ax.set_ylim(-0.02, max(0.08, float(lp.max()) * 1.05))
    ax.legend()
    _save(fig, out, "fig5_lambda_p_CNa1_CT1.png", files)
    return {"parameter": "CNa1", "values": x.tolist(), "curves": curves}


def _sweep_figure(
    key: str, base: System, modified: System, fr_min: float, out: Path, files: list[Path]
) -> dict[str, Any]:
    name, meaning, bounds = SWEEPS[key]
    lo, hi = bounds if bounds is not None else (fr_min, FR_MAX)
    x = np.linspace(lo, hi, N_SWEEP)
    fig, axes = _figure(1, 2, (9.6, 3.8))
    result: dict[str, Any] = {"parameter": name, "values": x.tolist()}
    for ax, (label, system) in zip(
        axes[0], (("baseline", base), ("modified", modified)), strict=True
    ):
        varied: dict[str, Any] = {name: x, "CNa1": system.symbols["CNa1"]}
        lp = lambda_p(**varied)  # the sample's values for the others
        boundary = stability_boundary(system, name, (lo, hi))
        plot.lambda_p_sweep(x, lp, ax, parameter=name, boundary=boundary)
        cna1 = system.symbols["CNa1"]
        ax.set_title(f"{label}: $C_{{Nα1}}$ = {cna1:g}", fontsize="medium")
        result[label] = {"lambda_p": lp.tolist(), "boundary": boundary.tolist()}
    number = key[-1]
    fig.suptitle(f"Fig. {number}: λp against {meaning} (Eq. 33 otherwise)")
    _save(fig, out, f"fig{number}_lambda_p_{name}.png", files)
    return result


def _root_locus(out: Path, files: list[Path]) -> None:
    cna1 = np.linspace(0.05, 1.5, 146)
    fig, axes = _figure()
    plot.root_locus(roots_batch(CNa1=cna1), axes[0, 0], values=cna1, parameter="CNa1")
    axes[0, 0].set_title("Roots as $C_{Nα1}$ varies (Eq. 33 otherwise)")
    _save(fig, out, "root_locus_CNa1.png", files)


#: The lags of the lag figure: τ1 and τ3 from 0 to this, in t* (Ericsson & Reding's
#: equivalent time lag, docs/theory.md §5.6).
LAG_MAX = 1.0
#: The lags whose λp the summary lists, t*.
LAG_REPORTED = (0.074, 0.3, 0.6)


def _lag_figure(base: System, modified: System, out: Path, files: list[Path]) -> dict[str, Any]:
    """λp against the canopy lag τ1 and the payload lag τ3, first order and delay, for the
    baseline and the modified sample, with the stability boundaries in τ."""
    x = np.linspace(0.0, LAG_MAX, N_SWEEP)
    fig, axes = _figure(1, 2, (9.6, 3.8))
    result: dict[str, Any] = {"values": x.tolist()}
    for ax, (label, system) in zip(
        axes[0], (("baseline", base), ("modified", modified)), strict=True
    ):
        cna1 = system.symbols["CNa1"]
        result[label] = {}
        for k, name in enumerate(("tau1", "tau3")):
            curves: dict[str, Any] = {}
            forms: tuple[tuple[Literal["first_order", "delay"], str], ...] = (
                ("first_order", "-"),
                ("delay", "--"),
            )
            for lag, style in forms:
                swept: dict[str, Any] = {name: x}
                lp = lambda_p(CNa1=cna1, lag=lag, **swept)
                boundary = stability_boundary(system.replace(lag=lag), name, (0.0, LAG_MAX))
                body = "canopy τ1" if name == "tau1" else "payload τ3"
                plot.lambda_p_sweep(
                    x,
                    lp,
                    ax,
                    parameter=name,
                    boundary=boundary,
                    label=f"{body}, {lag.replace('_', ' ')}",
                    color=f"C{k}",
                    linestyle=style,
                )
                listed: dict[str, Any] = {name: np.array(LAG_REPORTED)}
                at = lambda_p(CNa1=cna1, lag=lag, **listed)
                curves[lag] = {
                    "lambda_p": lp.tolist(),
                    "boundary": boundary.tolist(),
                    "at": dict(zip(map(str, LAG_REPORTED), at.tolist(), strict=True)),
                }
            result[label][name] = curves
        ax.set_xlabel("lag τ, t*")
        ax.set_title(f"{label}: $C_{{Nα1}}$ = {cna1:g}", fontsize="medium")
        ax.legend(fontsize="small")
    fig.suptitle("λp against an equivalent time lag of the canopy or the payload")
    _save(fig, out, "lag_lambda_p_tau.png", files)
    return result


def _run(system: System, degrees: float, **kwargs: Any) -> SimulationResult:
    return simulate(system, FIG9_SPAN, pitched_state(system, degrees), rtol=FIG9_RTOL, **kwargs)


def _fig9(out: Path, files: list[Path]) -> dict[str, Any]:
    cubic = paper_sample(aero="cubic")
    lin = linear_analysis(cubic)
    watch = [events.angle("th3", DIVERGED_DEG, terminal=False)]
    runs = {d: _run(cubic, d, events=watch) for d in FIG9_PITCHES}
    fig, axes = _figure(2, 1, (7.2, 6.4))
    found: dict[str, Any] = {}
    for ax, (degrees, res) in zip(axes[:, 0], runs.items(), strict=True):
        shown = res.t <= FIG9_SHOWN
        th3 = np.degrees(res.y[layout.PAYLOAD_PITCH])
        peak = int(np.argmax(np.abs(th3)))
        crossings = res.t_events[0]
        found[f"{degrees:g}"] = {
            "status": res.status,
            "message": res.message,
            "t_final": float(res.t[-1]),
            "max_abs_th3_deg": float(abs(th3[peak])),
            "t_max_abs_th3": float(res.t[peak]),
            "final_abs_th3_deg": float(abs(th3[-1])),
            f"t_th3_{DIVERGED_DEG:g}deg": float(crossings[0]) if len(crossings) else None,
        }
        view = dataclasses.replace(res, t=res.t[shown], y=res.y[:, shown])
        plot.time_history(view, ax, states=("th1", "th3"), label="nonlinear")
        if degrees == FIG9_PITCHES[0]:
            t = np.linspace(0.0, FIG9_SHOWN, 2001)
            x = lin.response(t, np.radians(_pitched_linear_state(degrees)))
            plot.time_history((t, x), ax, states=("th1", "th3"), label="linear", linestyle="--")
        ax.set_title(f"{degrees:g}° pitch displacement", fontsize="medium")
        ax.set_xlim(0.0, min(FIG9_SHOWN, 2.0 * float(res.t[-1])))  # a divergence is short
        ax.legend(fontsize="small", ncols=2)
    fig.suptitle("Fig. 9: responses to large pitch displacements (Eq. 36, $C_{Nα1}$ = 1)")
    _save(fig, out, "fig9_response.png", files)

    small = _run(cubic, SMALL_PITCH, t_eval=np.linspace(*FIG9_SPAN, 8001))
    linear = lin.response(small.t, np.radians(_pitched_linear_state(SMALL_PITCH)))
    th3 = small.y[layout.PAYLOAD_PITCH] - linear[LINEAR_STATE_NAMES.index("th3")]
    gap = float(np.degrees(np.max(np.abs(th3))))
    found[f"{SMALL_PITCH:g}"] = {"max_abs_th3_nonlinear_minus_linear_deg": gap}
    return found


#: The canopy's lag of the Fig. 9 comparison, in t* (docs/theory.md §5.2).
FIG9_LAG_TAU1 = 0.6


def _fig9_lag(out: Path, files: list[Path]) -> dict[str, Any]:
    """Fig. 9's 5° response of the Eq. 36 sample, quasi-steady and with a canopy lag of
    τ1 = FIG9_LAG_TAU1, first order and delay."""
    degrees = FIG9_PITCHES[0]
    systems = {
        "quasi-steady": paper_sample(aero="cubic"),
        "first order": paper_sample(aero="cubic", tau1=FIG9_LAG_TAU1),
        "delay": paper_sample(aero="cubic", tau1=FIG9_LAG_TAU1, lag="delay"),
    }
    watch = [events.angle("th3", DIVERGED_DEG, terminal=False)]
    fig, ax = _figure(1, 1, (7.2, 4.2))
    found: dict[str, Any] = {"tau1": FIG9_LAG_TAU1, "pitch_deg": degrees}
    for (label, system), style in zip(systems.items(), ("-", "--", ":"), strict=True):
        res = _run(system, degrees, events=watch)
        th3 = np.degrees(res.y[layout.PAYLOAD_PITCH])
        crossings = res.t_events[0]
        found[label] = {
            "status": res.status,
            "t_final": float(res.t[-1]),
            "max_abs_th3_deg": float(np.max(np.abs(th3))),
            "final_abs_th3_deg": float(abs(th3[-1])),
            f"t_th3_{DIVERGED_DEG:g}deg": float(crossings[0]) if len(crossings) else None,
        }
        shown = res.t <= FIG9_SHOWN
        ax[0, 0].plot(res.t[shown], th3[shown], style, label=label)
    ax[0, 0].set_xlabel("t* = C0 t / L")
    ax[0, 0].set_ylabel("payload pitch θ3 (°)")
    ax[0, 0].set_xlim(0.0, FIG9_SHOWN)
    ax[0, 0].legend(fontsize="small", title=f"canopy lag τ1 = {FIG9_LAG_TAU1:g} t*")
    fig.suptitle(f"Fig. 9's {degrees:g}° response with an equivalent time lag on the canopy")
    _save(fig, out, "fig9_lag.png", files)
    return found


def _past_the_paper(out: Path, files: list[Path]) -> dict[str, Any]:
    """The Eq. 36 sample's critical pitch and its limit cycles in C_Nα1 (docs/theory.md
    §5.5, §5.7), with the bifurcation diagram; and the branch of a parachute whose C_T
    falls steeply with α, which turns back at a fold."""
    from .critical import critical_disturbance
    from .orbits import continuation

    cubic = paper_sample(aero="cubic")
    critical = critical_disturbance(cubic, "pitch")
    folding = cubic.replace(aero_parachute=Polynomial(cn=EQ36_CN1, ct=FOLD_CT1))
    branches = {
        "eq36": continuation(cubic, "CNa1", BIFURCATION_BOUNDS, n_points=BIFURCATION_POINTS),
        "steep_ct1": continuation(
            folding, "CNa1", BIFURCATION_BOUNDS, n_points=BIFURCATION_POINTS, step=0.1
        ),
    }
    fig, axes = _figure(1, 2, (10.0, 4.2))
    titles = {"eq36": "Eq. 36", "steep_ct1": "$C_{T1} = 1 - 20α^2$"}
    found: dict[str, Any] = {
        "critical_pitch_deg": critical.value,
        "critical_pitch_interval_deg": list(critical.interval),
    }
    for ax, (key, branch) in zip(axes[0], branches.items(), strict=True):
        plot.bifurcation(branch, ax, in_plane=True)
        ax.set_title(f"{titles[key]}: solid stable in the pitch plane", fontsize="medium")
        found[key] = {
            "hopf_CNa1": branch.hopf,
            "hopf_frequency": branch.hopf_frequency,
            "CNa1": branch.parameter.tolist(),
            "period": branch.period.tolist(),
            "parachute_amplitude_deg": branch.amplitude_deg[:, 0].tolist(),
            "stable": branch.stable.tolist(),
            "stable_in_plane": branch.stable_in_plane.tolist(),
            "folds": [
                {"CNa1": f.parameter, "parachute_amplitude_deg": float(f.amplitude_deg[0])}
                for f in branch.folds
            ],
        }
    fig.suptitle("Limit cycles born at the Hopf point in $C_{Nα1}$ (every one unstable in 3D)")
    _save(fig, out, "bifurcation_CNa1.png", files)
    return found


def _eq35(lin: LinearAnalysis) -> dict[str, Any]:
    solution = lin.general_solution(_pitched_linear_state(1.0))  # degrees in, degrees out: linear
    return {state: [term._asdict() for term in solution.terms(state)] for state in ("th1", "th3")}


# --- the report --------------------------------------------------------------------------


def _markdown(summary: dict[str, Any], base: System, modified: System) -> str:
    lines = [
        "# Wolf (1971): the sample stability analysis, reproduced by parastab",
        "",
        f"parastab {summary['parastab_version']}. The sample of Eqs. 32–33 with Fr = 19.7 "
        "(the paper never prints Fr) and the printed i1 formula. Columns marked *paper* "
        "are the paper's printed values, for comparison.",
    ]
    titles = {
        "baseline": "Baseline sample, Eqs. 32-33 (C_Na1 = 0.1)",
        "modified": "Modified parachute, Eq. 34 (C_Na1 = 1.0)",
    }
    for key, system in (("baseline", base), ("modified", modified)):
        lines += ["", f"## {titles[key]}", ""]
        lines += linear_report(system, linear_analysis(system))

    lines += ["", "## Eq. 34: the roots of the modified system", ""]
    roots = [complex(*r) for r in summary["modified"]["roots"]]
    pairs = [roots[0], roots[2], roots[4], roots[6]]
    names = ["λ1,2", "λ3,4", "λ5,6", "λ7"]
    rows = [
        [n, format_root(z).replace(" + ", " ± "), p]
        for n, z, p in zip(names, pairs, PRINTED_EQ34, strict=True)
    ]
    lines += table(["root", "parastab", "paper"], rows)

    lines += [
        "",
        "## Eq. 35: the general solution after a 1° pitch of every body",
        "",
        "Each mode's term in degrees, e^{σt*}(A cos ωt* + B sin ωt*); the real root's "
        "term is A e^{σt*}.",
        "",
    ]
    rows = []
    for state in ("th1", "th3"):
        for term, (pa, pb) in zip(summary["eq35"][state], PRINTED_EQ35[state], strict=True):
            b = f"{term['B']:.3f}" if term["omega"] else ""
            rows.append(
                [
                    state,
                    f"{term['sigma']:.5f}",
                    f"{term['omega']:.4f}",
                    f"{term['A']:.3f}",
                    b,
                    pa,
                    pb,
                ]
            )
    lines += table(["state", "σ", "ω", "A", "B", "paper A", "paper B"], rows)

    lines += ["", "## Figs. 5–8: λp sweeps and the stability boundaries found", ""]
    rows = []
    for b in summary["boundaries"]:
        held = ", ".join(f"{k} = {v:g}" for k, v in b["held"].items())
        values = ", ".join(f"{v:.4g}" for v in b["values"]) or "none in range"
        rows.append([b["figure"], b["parameter"], f"{b['range'][0]:.4g} – {b['range'][1]:.4g}"])
        rows[-1] += [held, values]
    lines += table(["figure", "parameter", "range", "held", "λp = 0 at"], rows)

    lines += ["", "## Fig. 9: large disturbances, Eq. 36 coefficients", ""]
    f9 = summary["fig9"]
    rows = []
    for key in ("5", "10"):
        run = f9[key]
        crossed = run[f"t_th3_{DIVERGED_DEG:g}deg"]
        if crossed is None:
            outcome = (
                f"bounded: the payload pitch θ3 peaks at {run['max_abs_th3_deg']:.2f}° (t* = "
                f"{run['t_max_abs_th3']:.1f}), {run['final_abs_th3_deg']:.2f}° at t* = "
                f"{run['t_final']:g}"
            )
        else:
            outcome = (
                f"diverges: θ3 passes {DIVERGED_DEG:g}° at t* = {crossed:.1f}; "
                f"stopped at t* = {run['t_final']:.1f} ({run['message']})"
            )
        rows.append([f"{key}°", outcome, PRINTED_FIG9[key]])
    gap = f9["1"]["max_abs_th3_nonlinear_minus_linear_deg"]
    rows.append(
        [
            "1°",
            f"θ3 nonlinear and linear differ by at most {gap:.3f}° over t* ∈ [0, {FIG9_SPAN[1]:g}]",
            PRINTED_FIG9["1"],
        ]
    )
    lines += table(["pitch", "parastab", "paper"], rows)

    lines += ["", "## Past the paper: an equivalent time lag (Ericsson & Reding)", ""]
    lag_rows: list[list[str]] = []
    for label in ("baseline", "modified"):
        for name in ("tau1", "tau3"):
            for lag, curve in summary["lag"][label][name].items():
                crossings = ", ".join(f"{v:.4g}" for v in curve["boundary"]) or "none"
                shown = [f"{v:+.4g}" for v in curve["at"].values()]
                lag_rows.append([label, name, lag.replace("_", " "), *shown, crossings])
    taus = [f"λp at {t:g}" for t in LAG_REPORTED]
    header = ["system", "lag", "form", *taus, f"λp = 0 at τ in [0, {LAG_MAX:g}]"]
    lines += table(header, lag_rows)
    lines += ["", "(τ in t* = C0 t / L; the other body without lag)"]
    f9l = summary["fig9_lag"]
    lag_runs = []
    for label in ("quasi-steady", "first order", "delay"):
        run = f9l[label]
        crossed = run[f"t_th3_{DIVERGED_DEG:g}deg"]
        outcome = (
            f"bounded: |θ3| at most {run['max_abs_th3_deg']:.2f}°, {run['final_abs_th3_deg']:.3f}° "
            f"at t* = {run['t_final']:g}"
            if crossed is None
            else f"diverges: θ3 passes {DIVERGED_DEG:g}° at t* = {crossed:.1f}"
        )
        lag_runs.append([label, outcome])
    lines += [
        "",
        f"Fig. 9's {f9l['pitch_deg']:g}° response with a canopy lag τ1 = {f9l['tau1']:g} "
        "(fig9_lag.png):",
        "",
    ]
    lines += table(["canopy", "payload pitch over t* 0–800"], lag_runs)

    past = summary["past_the_paper"]
    lo, hi = past["critical_pitch_interval_deg"]
    eq36, steep = past["eq36"], past["steep_ct1"]
    lines += [
        "",
        "## Past the paper: the critical pitch and the limit cycles (Eq. 36)",
        "",
        f"Critical pitch of every body (the smallest that diverges over t* 0–800): "
        f"{past['critical_pitch_deg']:.4f}° (interval {lo:.4f}–{hi:.4f}°). What bounds the "
        "basin there is the gliding trim, a saddle (docs/theory.md §5.5).",
        "",
        f"Hopf point at C_Nα1 = {eq36['hopf_CNa1']:.5g} (the parachute's fast mode, "
        f"±{eq36['hopf_frequency']:.4f}i). The orbits born there grow with C_Nα1, to a "
        f"{eq36['parachute_amplitude_deg'][-1]:.3g}° parachute swing at "
        f"{eq36['CNa1'][-1]:.4g}: stable in the pitch plane "
        f"({sum(eq36['stable_in_plane'])} of {len(eq36['CNa1'])}), unstable out of it "
        f"({sum(eq36['stable'])} stable in 3D).",
    ]
    for fold in steep["folds"]:
        lines += [
            "",
            f"With C_T1 = 1 − 20α², the branch turns back at a fold at C_Nα1 = "
            f"{fold['CNa1']:.5g} ({fold['parachute_amplitude_deg']:.3g}° swing), where the "
            "orbits lose their stability in the plane.",
        ]

    lines += ["", "## Figures", ""]
    lines += [f"![{name}]({name})" for name in summary["files"] if name.endswith(".png")]
    return "\n".join(lines) + "\n"


def write_paper_report(out: Path, progress: Callable[[str], None] | None = None) -> PaperReport:
    """Compute the paper's sample analysis and write its PNGs, summary.md and summary.json.

    Parameters
    ----------
    out : pathlib.Path
        The output directory, created if needed.
    progress : callable, optional
        Called with a short note before each step.
    """
    note = progress or (lambda _: None)
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    base = paper_sample()
    modified = paper_sample(CNa1=1.0)
    lin_base, lin_mod = linear_analysis(base), linear_analysis(modified)
    summary: dict[str, Any] = {
        "parastab_version": __version__,
        "baseline": {
            "system": base.to_dict(),
            "G": lin_base.G.tolist(),
            "roots": _roots(lin_base),
            "lambda_p": lin_base.lambda_p,
        },
        "modified": {
            "system": modified.to_dict(),
            "G": lin_mod.G.tolist(),
            "roots": _roots(lin_mod),
            "lambda_p": lin_mod.lambda_p,
        },
        "eq35": _eq35(lin_mod),
    }
    note("Fig. 5: λp against C_Nα1 and C_T1")
    fig5 = _fig5(base, out, files)
    boundaries = [
        {
            "figure": "fig5",
            "parameter": "CNa1",
            "range": list(FIG5_CNA1),
            "held": {"CT1": float(ct)},
            "values": curve["boundary"],
        }
        for ct, curve in zip(FIG5_CT1, fig5["curves"].values(), strict=True)
    ]
    for system in (base, modified):
        bounds = (0.5, 2.0)
        boundaries.append(
            {
                "figure": "fig5",
                "parameter": "CT1",
                "range": list(bounds),
                "held": {"CNa1": system.symbols["CNa1"]},
                "values": stability_boundary(system, "CT1", bounds).tolist(),
            }
        )
    sweeps = {"fig5": fig5}
    for key in SWEEPS:
        note(f"Fig. {key[-1]}: λp against {SWEEPS[key][0]}")
        sweeps[key] = _sweep_figure(key, base, modified, base.Fr_m, out, files)
        for label, system in (("baseline", base), ("modified", modified)):
            x = sweeps[key]["values"]
            boundaries.append(
                {
                    "figure": key,
                    "parameter": sweeps[key]["parameter"],
                    "range": [x[0], x[-1]],
                    "held": {"CNa1": system.symbols["CNa1"]},
                    "values": sweeps[key][label]["boundary"],
                }
            )
    note("root locus against C_Nα1")
    _root_locus(out, files)
    note("λp against the lags τ1 and τ3")
    summary["lag"] = _lag_figure(base, modified, out, files)
    note("Fig. 9: nonlinear responses at 5° and 10°")
    summary["fig9"] = _fig9(out, files)
    note(f"Fig. 9 at 5° with a canopy lag τ1 = {FIG9_LAG_TAU1:g}")
    summary["fig9_lag"] = _fig9_lag(out, files)
    note("past the paper: the critical pitch and the limit cycles of the Eq. 36 sample")
    summary["past_the_paper"] = _past_the_paper(out, files)
    summary["sweeps"] = sweeps
    summary["boundaries"] = boundaries
    summary["paper_printed"] = {"eq34": PRINTED_EQ34, "eq35": PRINTED_EQ35, "fig9": PRINTED_FIG9}
    files += [out / "summary.md", out / "summary.json"]
    summary["files"] = [p.name for p in files]
    markdown = _markdown(summary, base, modified)
    (out / "summary.md").write_text(markdown, encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    return PaperReport(summary, markdown, files)
