"""Plots of parastab results, with matplotlib (the optional extra ``parastab[plot]``).

Each function draws on ``ax`` (default: the current axes, ``plt.gca()``) and returns it;
none calls ``plt.show()``. matplotlib is imported when a function is first called, so
``import parastab`` never imports it.

- :func:`time_history`: θ1, θ2, θ3 of a nonlinear run or a linear response, in degrees.
- :func:`trajectory`: the parachute's path in the x–z plane.
- :func:`lambda_p_sweep`: λp against a parameter, with the stability boundary marked.
- :func:`root_locus`: the roots of the characteristic polynomial as a parameter varies.
- :func:`landing`: landing points with their 1σ/2σ/3σ ellipses and the CEP circle.
- :func:`wind_profile`: a wind's mean speed and direction against altitude.
- :func:`ground_track`: the parachute's path over the ground, north against east.
- :func:`wind_history`: the wind each body met along a run (gusts, turbulence).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _layout as layout
from ._errors import ParameterError
from .landing import LandingScatter
from .linear import LINEAR_STATE_NAMES, LinearAnalysis
from .model import STATE_NAMES
from .simulate import SimulationResult

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from .system import System

__all__ = [
    "ground_track",
    "lambda_p_sweep",
    "landing",
    "root_locus",
    "time_history",
    "trajectory",
    "wind_history",
    "wind_profile",
]

#: Axis labels for the paper's symbols, in matplotlib's mathtext.
SYMBOL_LABELS = {
    "CNa1": r"$C_{N\alpha 1}$",
    "CT1": r"$C_{T1}$",
    "CNa3": r"$C_{N\alpha 3}$",
    "CT3": r"$C_{T3}$",
    "r1g": r"$r_{1g}$",
    "r21": r"$r_{21}$",
    "rA": r"$r_A$",
    "rD1": r"$r_{D1}$",
    "r4T": r"$r_{4T}$",
    "Fr": "Fr",
    "Fr_ratio": r"Fr / Fr$_m$",
}

_BODY = {"1": "parachute", "2": "riser", "3": "payload"}
_GREEK = {"psi": "ψ", "th": "θ", "phi": "φ"}
TIME_LABEL = r"$t_* = C_0 t / L$"


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError(
            'parastab.plot needs matplotlib; install it with pip install "parastab[plot]"'
        ) from None
    return plt


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    current: Axes = _pyplot().gca()
    return current


def _run_axes(result: object, ax: Axes | None) -> Axes:
    """The axes to draw a nonlinear run on, once ``result`` is checked to be one."""
    if not isinstance(result, SimulationResult):
        raise ParameterError(f"result must be a SimulationResult, got {type(result).__name__}")
    return _axes(ax)


def _angle_label(name: str) -> str:
    for prefix, greek in _GREEK.items():
        if name.startswith(prefix) and name[len(prefix) :] in _BODY:
            body = name[len(prefix) :]
            return f"{greek}{body} {_BODY[body]}"
    return name


def time_history(
    result: SimulationResult | tuple[ArrayLike, ArrayLike],
    ax: Axes | None = None,
    *,
    states: Sequence[str] = ("th1", "th2", "th3"),
    label: str | None = None,
    **line_kwargs: Any,
) -> Axes:
    """Plot pitch angles against time t*, in degrees.

    Parameters
    ----------
    result : SimulationResult or (t, x)
        A run of :func:`parastab.simulate`, or a linear response: times ``t`` and
        ``x = LinearAnalysis.response(t, x0)`` of shape (7, len(t)), in radians.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    states : sequence of str, default ("th1", "th2", "th3")
        Angle states to draw: names of ``parastab.STATE_NAMES`` (ψ, θ, φ of each body)
        for a run, of ``LINEAR_STATE_NAMES`` (th1, th2, th3) for a linear response. For a
        run with ``attitude="quaternion"`` a pitch is drawn as atan2(−B31, B33), θ below
        90° and continuous through it (docs/theory.md §5.3).
    label : str, optional
        Prefix of each line's legend entry, e.g. "linear".
    **line_kwargs
        Passed to ``Axes.plot`` (e.g. ``linestyle="--"``). Without ``color``, θ1, θ2 and
        θ3 take the colours C0, C1, C2, so that a linear and a nonlinear history of the
        same state match.

    Returns
    -------
    matplotlib Axes

    Raises
    ------
    ParameterError
        If a state is not an angle of the result.
    """
    if isinstance(result, SimulationResult):
        t, y, names = result.t, result.y, STATE_NAMES
        angles = layout.ANGLE_NAMES
    else:
        t = np.asarray(result[0], dtype=np.float64)
        y = np.asarray(result[1], dtype=np.float64)
        names = LINEAR_STATE_NAMES
        angles = ("th1", "th3", "th2")
        if y.shape != (len(names), t.size):
            raise ParameterError(
                f"a linear response has shape {y.shape}; it must be (7, len(t)) = (7, {t.size})"
            )
    ax = _axes(ax)
    for state in states:
        if state not in angles:
            raise ParameterError(f"state = {state!r} is out of range; it must be one of {angles}")
        kwargs = dict(line_kwargs)
        if "color" not in kwargs and state[-1] in _BODY:
            kwargs["color"] = f"C{int(state[-1]) - 1}"
        name = _angle_label(state)
        values = y[names.index(state)]
        if getattr(result, "y_quaternion", None) is not None and state.startswith("th"):
            # A quaternion run goes past 90°, where the derived θ turns back (and ψ, φ
            # flip by 180°): draw the pitch in the body's vertical plane instead,
            # atan2(−B31, B33) = atan2(sin θ, cos θ cos φ), equal to θ below 90° and
            # continuous through it.
            phi = y[names.index("phi" + state[2:])]
            values = np.arctan2(np.sin(values), np.cos(values) * np.cos(phi))
            name += " (through 90°)"
        ax.plot(
            t,
            np.degrees(values),
            label=f"{label}: {name}" if label else name,
            **kwargs,
        )
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("angle, degrees")
    ax.grid(True, alpha=0.3)
    return ax


def trajectory(
    result: SimulationResult,
    ax: Axes | None = None,
    *,
    label: str | None = None,
    **line_kwargs: Any,
) -> Axes:
    """Plot the parachute CG's path in the vertical x–z plane, in units of L.

    z points down (Earth axes, docs/theory.md §1.1), so the z axis is drawn increasing downward
    and the system falls down the page.

    Parameters
    ----------
    result : SimulationResult
        A run of :func:`parastab.simulate`.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    label : str, optional
        The line's legend entry.
    **line_kwargs
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib Axes
    """
    ax = _run_axes(result, ax)
    x, z = result.y[STATE_NAMES.index("x")], result.y[STATE_NAMES.index("z")]
    ax.plot(x, z, label=label, **line_kwargs)
    if not ax.yaxis_inverted():
        ax.invert_yaxis()
    ax.set_xlabel("x / L")
    ax.set_ylabel("z / L (down)")
    ax.grid(True, alpha=0.3)
    return ax


def _crossings(x: NDArray[np.float64], lp: NDArray[np.float64]) -> NDArray[np.float64]:
    """Where the sampled λp changes sign, by linear interpolation between samples."""
    found = []
    for i in np.flatnonzero(np.sign(lp[:-1]) * np.sign(lp[1:]) < 0):
        found.append(x[i] - lp[i] * (x[i + 1] - x[i]) / (lp[i + 1] - lp[i]))
    return np.array(found, dtype=np.float64)


def lambda_p_sweep(
    values: ArrayLike,
    lambda_p: ArrayLike,
    ax: Axes | None = None,
    *,
    parameter: str = "parameter",
    boundary: ArrayLike | None = None,
    label: str | None = None,
    **line_kwargs: Any,
) -> Axes:
    """Plot λp against a parameter, and mark where it crosses zero.

    Parameters
    ----------
    values : array_like, shape (n,)
        The parameter's values.
    lambda_p : array_like, shape (n,)
        λp at those values, e.g. from :func:`parastab.lambda_p`.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    parameter : str
        The parameter's name; paper symbols (CNa1, r1g, Fr, ...) get their symbol as the
        axis label.
    boundary : array_like, optional
        The stability boundary, e.g. :func:`parastab.stability_boundary`'s output. By
        default the sign changes of the sampled λp, interpolated linearly.
    label : str, optional
        The curve's legend entry.
    **line_kwargs
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib Axes
        λp < 0 is stable; the line λp = 0 is drawn, and each boundary point is marked
        with a vertical dotted line and its value.
    """
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    lp = np.asarray(lambda_p, dtype=np.float64).reshape(-1)
    if x.shape != lp.shape or x.size < 2:
        raise ParameterError(
            f"values and lambda_p must be 1-D of the same length >= 2, got {x.shape} and {lp.shape}"
        )
    ax = _axes(ax)
    (line,) = ax.plot(x, lp, label=label, **line_kwargs)
    ax.axhline(0.0, color="0.4", linewidth=0.8)
    edges = _crossings(x, lp) if boundary is None else np.asarray(boundary, np.float64)
    for b in edges.reshape(-1):
        ax.axvline(b, color=line.get_color(), linestyle=":", linewidth=1.0)
        # Written up the line, at the top, so that neighbouring boundaries stay legible.
        ax.annotate(
            f"{b:.3g}",
            (b, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(-2, -4),
            textcoords="offset points",
            rotation=90,
            ha="right",
            va="top",
            color=line.get_color(),
            fontsize="small",
        )
    ax.set_xlabel(SYMBOL_LABELS.get(parameter, parameter))
    ax.set_ylabel(r"$\lambda_p$ (stable below 0)")
    ax.grid(True, alpha=0.3)
    return ax


def root_locus(
    roots: ArrayLike | LinearAnalysis | Sequence[LinearAnalysis],
    ax: Axes | None = None,
    *,
    values: ArrayLike | None = None,
    parameter: str = "parameter",
    label: str | None = None,
    **scatter_kwargs: Any,
) -> Axes:
    """Plot the roots in the complex plane as a parameter varies.

    Parameters
    ----------
    roots : array_like, LinearAnalysis or sequence of LinearAnalysis
        Roots of shape (n, 7) (e.g. :func:`parastab.roots_batch` over n values) or (7,),
        or the analyses whose ``roots`` to draw.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    values : array_like, shape (n,), optional
        The parameter's value for each row; the points are coloured by it, with a colour
        bar named ``parameter``.
    parameter : str
        The parameter's name, for the colour bar.
    label : str, optional
        The points' legend entry.
    **scatter_kwargs
        Passed to ``Axes.scatter``.

    Returns
    -------
    matplotlib Axes
        The imaginary axis, the stability boundary, is drawn.
    """
    if isinstance(roots, LinearAnalysis):
        z = np.asarray(roots.roots).reshape(1, -1)
    elif isinstance(roots, Sequence) and roots and isinstance(roots[0], LinearAnalysis):
        z = np.array([a.roots for a in roots])  # type: ignore[union-attr]
    else:
        z = np.asarray(roots, dtype=np.complex128)
        z = z.reshape(1, -1) if z.ndim == 1 else z
    if z.ndim != 2:
        raise ParameterError(f"roots has shape {z.shape}; it must be (7,) or (n, 7)")
    ax = _axes(ax)
    kwargs: dict[str, Any] = {"s": 6, **scatter_kwargs}
    if values is not None:
        v = np.asarray(values, dtype=np.float64).reshape(-1)
        if v.size != z.shape[0]:
            raise ParameterError(
                f"values has {v.size} entries; it must have one per row of roots ({z.shape[0]})"
            )
        kwargs["c"] = np.repeat(v, z.shape[1])
        kwargs.setdefault("cmap", "viridis")
    points = ax.scatter(z.real.reshape(-1), z.imag.reshape(-1), label=label, **kwargs)
    if values is not None:
        ax.figure.colorbar(points, ax=ax, label=SYMBOL_LABELS.get(parameter, parameter))
    ax.axvline(0.0, color="0.4", linewidth=0.8)
    ax.axhline(0.0, color="0.8", linewidth=0.6)
    ax.set_xlabel(r"Re $\lambda$")
    ax.set_ylabel(r"Im $\lambda$")
    ax.grid(True, alpha=0.3)
    return ax


def landing(
    scatter: LandingScatter,
    points: ArrayLike | None = None,
    ax: Axes | None = None,
    *,
    sigmas: Sequence[float] = (1.0, 2.0, 3.0),
    unit: str = "m",
    cep: bool = True,
) -> Axes:
    """Plot landing points (east to the right, north up) with their k-σ ellipses.

    Parameters
    ----------
    scatter : LandingScatter
        From :func:`parastab.landing_scatter`.
    points : array_like (n, 2), optional
        The (north, east) points the scatter was computed from, drawn as dots.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    sigmas : sequence of float
        The k of the ellipses drawn, each labelled with its normal probability content.
    unit : str
        The points' unit, for the axis labels ("m" or "L").
    cep : bool
        Also draw the circle of radius R50 (the CEP) about the mean.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> import parastab as ps
    >>> pts = np.random.default_rng(0).normal(size=(200, 2)) * [20.0, 8.0]
    >>> ax = ps.plot.landing(ps.landing_scatter(pts), pts)
    >>> len(ax.lines)  # three ellipses, the CEP circle and the mean
    5
    """
    if not isinstance(scatter, LandingScatter):
        raise ParameterError(f"scatter must be a LandingScatter, got {type(scatter).__name__}")
    ax = _axes(ax)
    if points is not None:
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ParameterError(f"points has shape {p.shape}; it must be (n, 2): north, east")
        ax.scatter(p[:, 1], p[:, 0], s=6, alpha=0.5, color="0.4", label=f"{len(p)} landings")
    for k in sigmas:
        e = scatter.ellipse(k)
        ring = scatter.ellipse_points(k)
        ax.plot(ring[:, 1], ring[:, 0], label=f"{k:g}σ ({100 * e.probability:.1f} %)")
    if cep:
        theta = np.linspace(0.0, 2.0 * np.pi, 100)
        north = scatter.mean[0] + scatter.r50 * np.cos(theta)
        east = scatter.mean[1] + scatter.r50 * np.sin(theta)
        ax.plot(east, north, "k--", lw=1, label=f"CEP {scatter.r50:.3g} {unit}")
    ax.plot([scatter.mean[1]], [scatter.mean[0]], "k+", ms=10, label="mean")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"east / {unit}")
    ax.set_ylabel(f"north / {unit}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def wind_profile(
    wind: Any,
    altitudes: ArrayLike,
    ax: Axes | None = None,
    *,
    t: float = 0.0,
    unit: str = "m",
    speed_unit: str = "m/s",
) -> Axes:
    """Plot a wind's mean horizontal speed against altitude, with its direction (where it
    blows from, degrees clockwise from north) on a second axis.

    Parameters
    ----------
    wind : parastab.wind part
        Any part or sum of parts (turbulence is left out: the mean wind is drawn).
    altitudes : array_like
        The altitudes to draw at, in the wind's length unit.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    t : float
        The time the field is taken at (gusts triggered by time depend on it).
    unit, speed_unit : str
        The labels of the altitude and speed axes.

    Returns
    -------
    matplotlib Axes
        The speed's axes (the direction's is its ``twiny``).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> import parastab as ps
    >>> shear = ps.wind.PowerLaw(8.0, 10.0, 1 / 7, 270.0)
    >>> ax = ps.plot.wind_profile(shear, np.linspace(1.0, 500.0, 50))
    >>> ax.get_xlabel()
    'speed / m/s'
    """
    from .wind import WindPart

    if not isinstance(wind, WindPart):
        raise ParameterError(f"wind must be a parastab.wind part, got {type(wind).__name__}")
    h = np.asarray(altitudes, dtype=np.float64)
    w = wind.profile(h, t=t)
    ax = _axes(ax)
    speed = np.hypot(w[:, 0], w[:, 1])
    ax.plot(speed, h, label="speed")
    ax.set_xlabel(f"speed / {speed_unit}")
    ax.set_ylabel(f"altitude / {unit}")
    ax.grid(True, alpha=0.3)
    # Meteorological: where it blows from, so the opposite of its velocity.
    direction = np.degrees(np.arctan2(-w[:, 1], -w[:, 0])) % 360.0
    calm = speed <= 1e-12 * max(float(speed.max(initial=0.0)), 1e-300)
    twin = ax.twiny()
    twin.plot(np.where(calm, np.nan, direction), h, "C1--", label="direction")
    twin.set_xlim(0.0, 360.0)
    twin.set_xlabel("direction (from) / °", color="C1")
    return ax


def ground_track(
    result: SimulationResult,
    ax: Axes | None = None,
    *,
    label: str | None = None,
    **line_kwargs: Any,
) -> Axes:
    """Plot the parachute CG's path over the ground: north (x) up, east (y) to the right,
    in units of L, with the start marked.

    Parameters
    ----------
    result : SimulationResult
        A run of :func:`parastab.simulate`.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    label : str, optional
        The line's legend entry.
    **line_kwargs
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib Axes
    """
    ax = _run_axes(result, ax)
    north, east = result.y[STATE_NAMES.index("x")], result.y[STATE_NAMES.index("y")]
    (line,) = ax.plot(east, north, label=label, **line_kwargs)
    ax.plot(east[:1], north[:1], "o", color=line.get_color())
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east y / L")
    ax.set_ylabel("north x / L")
    ax.grid(True, alpha=0.3)
    return ax


def wind_history(
    result: SimulationResult,
    system: System,
    wind: Any,
    ax: Axes | None = None,
    *,
    speed_unit: str | None = None,
) -> Axes:
    """Plot the wind each body met along a run (:func:`parastab.winds_seen`): its north,
    east and up components against t*, the parachute's solid and the payload's dashed,
    so that a gust or turbulence shows where the two bodies felt it differently.

    Parameters
    ----------
    result : SimulationResult
        A run of :func:`parastab.simulate` in ``wind``.
    system : System
        The run's system.
    wind : parastab.wind part
        The run's wind.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    speed_unit : str, optional
        The speed axis's unit: default "m/s" for a ``System.from_physical``, "C0"
        otherwise.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import parastab as ps
    >>> s = ps.paper_sample("cubic")
    >>> gust = ps.wind.CosineGust(0.1, 90.0, onset=1.0, rise=2.0, hold=1.0, fall=2.0)
    >>> res = ps.simulate(s, (0.0, 8.0), ps.pitched_state(s, 0.0), wind=gust)
    >>> ax = ps.plot.wind_history(res, s, gust)
    >>> ax.get_ylabel()
    'wind / C0'
    """
    from .model import winds_seen

    if not isinstance(result, SimulationResult):
        raise ParameterError(
            f"result must be a parastab.SimulationResult, got {type(result).__name__}"
        )
    seen = winds_seen(system, result.t, result.y, wind)
    if speed_unit is None:
        speed_unit = "m/s" if getattr(system, "C0", None) is not None else "C0"
    ax = _axes(ax)
    # Earth axes are north, east, down: up is −down.
    components = (("north", 0, 1.0), ("east", 1, 1.0), ("up", 2, -1.0))
    for body, style in (("parachute", "-"), ("payload", "--")):
        for k, (name, i, sign) in enumerate(components):
            ax.plot(
                result.t,
                sign * seen[body][:, i],
                style,
                color=f"C{k}",
                label=f"{body}: {name}",
            )
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(f"wind / {speed_unit}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", ncols=2)
    return ax


def _runs(flags: NDArray[np.bool_]) -> list[tuple[int, int, bool]]:
    """Maximal runs [start, stop] (inclusive ends shared with the next run) of equal flags."""
    out: list[tuple[int, int, bool]] = []
    start = 0
    for k in range(1, flags.size + 1):
        if k == flags.size or flags[k] != flags[start]:
            out.append((start, min(k, flags.size - 1), bool(flags[start])))
            start = k
    return out


def bifurcation(
    branch: Any,
    ax: Axes | None = None,
    *,
    body: int | None = None,
    in_plane: bool = False,
    label: str | None = None,
    **line_kwargs: Any,
) -> Axes:
    """Plot a branch of periodic orbits: a body's pitch amplitude against the parameter.

    Stable orbits are drawn solid and unstable ones dashed; the equilibrium the orbits
    surround is drawn at amplitude 0 the same way (solid where its λp < 0); the Hopf
    point is marked with a circle and each fold with a cross.

    Parameters
    ----------
    branch : parastab.OrbitBranch
        From :func:`parastab.continuation`.
    ax : matplotlib Axes, optional
        Where to draw; default the current axes.
    body : int, optional
        1 parachute, 2 riser, 3 payload; default the body the continuation started on
        (the one that pitches most in the critical mode).
    in_plane : bool, default False
        Judge stability by the multipliers of the motions in the pitch plane
        (``PeriodicOrbit.stable_in_plane``) rather than by all of them.
    label : str, optional
        The branch's legend entry.
    **line_kwargs
        Passed to ``Axes.plot`` for the branch.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> import parastab as ps
    >>> b = ps.continuation(ps.paper_sample(aero="cubic"), "CNa1", (1.0, 2.0), n_points=3)
    >>> fig, ax = plt.subplots()
    >>> ax = ps.plot.bifurcation(b, ax)
    >>> ax.get_ylabel()
    'parachute pitch amplitude (deg)'
    >>> plt.close(fig)
    """
    from .orbits import OrbitBranch

    if not isinstance(branch, OrbitBranch):
        raise ParameterError(f"branch must be a parastab.OrbitBranch, got {type(branch).__name__}")
    if body is None:
        body = branch.body
    if body not in (1, 2, 3):
        raise ParameterError(f"body = {body!r} is out of range; it must be 1, 2 or 3")
    ax = _axes(ax)
    # The branch starts at the Hopf point, at amplitude 0, and passes through its folds,
    # where the orbits after them take over the line's style.
    stability = branch.stable_in_plane if in_plane else branch.stable
    xs, amps, marks = [branch.hopf], [0.0], [bool(stability[0])] if len(stability) else [True]
    folds = {f.index: f for f in branch.folds}
    for k, orbit in enumerate(branch.orbits):
        xs.append(float(branch.parameter[k]))
        amps.append(float(orbit.amplitude_deg[body - 1]))
        marks.append(bool(stability[k]))
        if k in folds and k + 1 < len(stability):
            xs.append(folds[k].parameter)
            amps.append(float(folds[k].amplitude_deg[body - 1]))
            marks.append(bool(stability[k + 1]))
    x, amp, flags = np.array(xs), np.array(amps), np.array(marks, dtype=bool)
    color = line_kwargs.pop("color", None)
    first = True
    for start, stop, stable in _runs(flags):
        (line,) = ax.plot(
            x[start : stop + 1],
            amp[start : stop + 1],
            linestyle="-" if stable else "--",
            color=color,
            label=label if first else None,
            **line_kwargs,
        )
        color = line.get_color()
        first = False
    eq = branch.equilibrium
    for start, stop, stable in _runs(eq[:, 1] < 0.0):
        ax.plot(
            eq[start : stop + 1, 0],
            np.zeros(stop + 1 - start),
            linestyle="-" if stable else "--",
            color="0.3",
            linewidth=1.0,
        )
    ax.plot([branch.hopf], [0.0], "o", color=color, markersize=5)
    for fold in branch.folds:
        ax.plot([fold.parameter], [fold.amplitude_deg[body - 1]], "x", color=color, markersize=7)
    ax.set_xlabel(SYMBOL_LABELS.get(branch.name, branch.name))
    ax.set_ylabel(f"{('parachute', 'riser', 'payload')[body - 1]} pitch amplitude (deg)")
    ax.grid(True, alpha=0.3)
    return ax


__all__.append("bifurcation")
