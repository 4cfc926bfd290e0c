"""The linear model driven by wind: its input matrix and its response (docs/theory.md §5.1.10).

The wind W(t, r) enters the model only through each body's velocity relative to the air at
its own centre of pressure, V_rel,j = V_j − B_jᵀ W(t, r_cp,j) (§5.1). About a steady state
a small change w of the wind each body meets therefore adds a forcing term:

    x' = A x + E w,   w = (Wx1, Wy1, Wz1, Wx3, Wy3, Wz3)

(north, east, down at the parachute's CG, then at the payload's centre of pressure, in
units of C0; t* is the time). :func:`wind_jacobian` is the exact ∂f/∂W of the nonlinear
right-hand side (dual numbers in the core), :attr:`parastab.Linearization.input_matrix`
the same read on the linearisation's kept states, and :func:`pitch_input_matrix` the
paper's pitch-plane E in G coefficients: about vertical descent the north wind drives
Eq. 29 through the G1 term of u1' and the G5 and G9 terms of u3' and q3' only,

    u1' += G1 Wx1,   u3' += G5 Wx3,   q3' += G9 Wx3.

:func:`linear_response` integrates x' = A x + E w(t) for a wind history.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from . import _layout as layout
from ._errors import ParameterError, _short, check_finite, check_positive, check_real_array
from .linear import LINEAR_STATE_NAMES, LinearAnalysis
from .linearization import WIND_INPUT_NAMES, Linearization, _body_axes
from .model import _core_for, _finite_state, _system, reference_state, rhs
from .system import System
from .wind import WindPart, _scales

__all__ = [
    "PITCH_INPUT_NAMES",
    "WIND_INPUT_NAMES",
    "linear_response",
    "pitch_input_matrix",
    "wind_jacobian",
]

FloatArray = NDArray[np.float64]

#: The inputs of :func:`pitch_input_matrix`, its columns: the north wind (units of C0) at
#: the parachute's CG and at the payload's centre of pressure.
PITCH_INPUT_NAMES: tuple[str, ...] = ("Wx1", "Wx3")


def wind_jacobian(
    system: System, y: ArrayLike, *, t: float = 0.0, wind: WindPart | None = None
) -> FloatArray:
    """∂(dy/dt*)/∂W: the exact derivative of :func:`parastab.rhs` with respect to the wind
    each body meets, at time ``t`` and state ``y``, shape (len(STATE_NAMES), 6).

    The columns are :data:`WIND_INPUT_NAMES`: the wind's north, east and down components
    (Earth axes) at the parachute's CG, then at the payload's centre of pressure, each per
    unit of C0 (for a ``System.from_physical``, divide by C0 for the derivative per m/s).
    The wind enters only through each body's velocity relative to the air (docs/theory.md
    §5.1), so the core seeds a dual-number offset on the air's velocity at one body and
    one component per column: exact to rounding, about any state. The position rows are
    zero: the states are velocities over the ground. The sum of a component's two columns
    is the derivative with respect to a uniform wind.

    Parameters
    ----------
    system : System
        The system.
    y : array_like, shape (len(STATE_NAMES),)
        The state, ordered as ``STATE_NAMES``.
    t : float, default 0
        The time t*.
    wind : parastab.wind part, optional
        The air the derivative is taken in, as :func:`parastab.rhs` takes it (SI parts for a
        ``System.from_physical``); None is still air.

    Returns
    -------
    ndarray, shape (len(STATE_NAMES), 6)

    Raises
    ------
    ParameterError
        If ``system`` is not a System, ``y`` has the wrong shape or is not finite, ``t`` is
        not finite, or the model is not finite there.

    Examples
    --------
    About vertical descent a north wind at the parachute pushes it north with G1, and one
    at the payload's centre of pressure drives u3' with G5 and q3' with G9:

    >>> import numpy as np, parastab as ps
    >>> s = ps.paper_sample(CNa1=1.0)
    >>> d = ps.wind_jacobian(s, ps.reference_state(s))
    >>> G = ps.linear_analysis(s).G
    >>> row = ps.STATE_NAMES.index
    >>> bool(np.isclose(d[row("u1"), 0], G[0]) and np.isclose(d[row("u3"), 3], G[4]))
    True
    >>> bool(np.isclose(d[row("q3"), 3], G[8]))
    True
    """
    system = _system(system)
    state = _finite_state(y)
    t = check_finite("t", t)
    out: FloatArray = np.asarray(_core.wind_jacobian(_core_for(system, wind), state, t))
    if not np.all(np.isfinite(out)):
        raise ParameterError(
            f"y = {_short(state.tolist())} is out of range: the model is not finite there"
        )
    return out


def pitch_input_matrix(analysis: LinearAnalysis) -> FloatArray:
    """E of Eq. 29 driven by wind, x' = A x + E w, shape (7, 2) (docs/theory.md §5.1.10).

    The rows are ``LINEAR_STATE_NAMES`` (u1, th1, q1, u3, th3, q3, th2), the rows of
    ``analysis.state_matrix``; the columns :data:`PITCH_INPUT_NAMES`, the north wind (units
    of C0, time t*) at the parachute's CG and at the payload's centre of pressure. At
    vertical descent u and the tilt of θ point north, and the body's lateral air velocity
    is u1 − Wx1 and u3 + r4 q3 − Wx3: the three nonzero entries are G1 (u1', Wx1), G5
    (u3', Wx3) and G9 (q3', Wx3), the coefficients of the air velocity in Eq. 29. (The east
    wind drives the yaw plane with G1, G5 and −G9 on v1, v3, p3, and the vertical wind the
    axial set: see :attr:`parastab.Linearization.input_matrix`.)

    Parameters
    ----------
    analysis : LinearAnalysis
        The paper's analysis of a system (:func:`parastab.linear_analysis`).

    Returns
    -------
    ndarray, shape (7, 2)

    Raises
    ------
    ParameterError
        If ``analysis`` is not a LinearAnalysis of the seven states of Eq. 29.

    Examples
    --------
    >>> import numpy as np, parastab as ps
    >>> lin = ps.linear_analysis(ps.paper_sample())
    >>> E = ps.pitch_input_matrix(lin)
    >>> E.shape, [ps.LINEAR_STATE_NAMES[i] for i in np.flatnonzero(E.any(axis=1))]
    ((7, 2), ['u1', 'u3', 'q3'])
    >>> bool(E[0, 0] == lin.G[0] and E[3, 1] == lin.G[4] and E[5, 1] == lin.G[8])
    True
    """
    a = _analysis(analysis)
    row = LINEAR_STATE_NAMES.index
    g = a.G
    out = np.zeros((len(LINEAR_STATE_NAMES), len(PITCH_INPUT_NAMES)))
    out[row("u1"), 0] = g[0]  # G1: the parachute's normal force, C_Nα1/(k1 r1)
    out[row("u3"), 1] = g[4]  # G5: the payload's normal force, C_Nα3/(k3 r3)
    out[row("q3"), 1] = g[8]  # G9: its moment about the payload CG, C_Nα3 r4/(i3 r3³)
    return out


def _analysis(analysis: object) -> LinearAnalysis:
    if not isinstance(analysis, LinearAnalysis):
        raise ParameterError(
            f"linear must be a parastab.LinearAnalysis or Linearization, got "
            f"{type(analysis).__name__}"
        )
    shape = np.shape(analysis.state_matrix)
    if shape != (len(LINEAR_STATE_NAMES), len(LINEAR_STATE_NAMES)):
        raise ParameterError(
            f"linear.state_matrix has shape {shape}; the pitch-plane input matrix is that of "
            "the seven states of Eq. 29 (use ps.linearize for any other model)"
        )
    return analysis


def linear_response(
    linear: LinearAnalysis | Linearization,
    wind: WindPart | ArrayLike,
    t: ArrayLike,
    *,
    x0: ArrayLike | None = None,
    position: ArrayLike | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-14,
) -> FloatArray:
    """The linear response to a wind history: x' = A x + E w(t) integrated from ``x0`` at
    ``t[0]`` (docs/theory.md §5.1.10), shape (number of states, len(t)).

    For a :class:`parastab.LinearAnalysis` the states are ``LINEAR_STATE_NAMES`` and E is
    :func:`pitch_input_matrix` (the north wind at each body); for a
    :class:`parastab.Linearization` they are its ``state_names`` and E its
    ``input_matrix`` (all six of :data:`WIND_INPUT_NAMES`). The wind is the change from
    the air the analysis was made in (still air for a LinearAnalysis, ``linear.wind``
    for a Linearization).

    Parameters
    ----------
    linear : LinearAnalysis or Linearization
        The linear model.
    wind : parastab.wind part, or array_like of shape (len(t), number of inputs)
        A part (or sum) in the units :func:`parastab.simulate` takes for the system (SI for
        a ``System.from_physical``), evaluated where each body meets it along the steady
        motion: the parachute's CG moving from ``position`` at t[0] with the steady state's
        velocity over the ground, the payload's centre of pressure at its steady offset
        from it. Or the inputs' samples at ``t``, in units of C0 (columns
        :data:`PITCH_INPUT_NAMES` or :data:`WIND_INPUT_NAMES`), taken linear between
        samples (as a first-order hold).
    t : array_like, shape (n,)
        Strictly increasing times t*; the response is given at each, from ``x0`` at t[0].
    x0 : array_like, optional
        The initial state, ordered as the model's states; zero (the steady state) by
        default.
    position : array_like, shape (3,), optional
        The parachute CG's position at t[0] (x north, y east, z down, in units of L, as the
        states): for a wind that varies with altitude or a gust triggered by altitude. By
        default the linearisation's state's position, or the origin for a LinearAnalysis.
    rtol, atol : float
        The integration's tolerances (scipy's DOP853).

    Returns
    -------
    ndarray, shape (number of states, len(t))

    Raises
    ------
    ParameterError
        If any input is of the wrong type, shape or range, naming it.

    Examples
    --------
    A 1−cosine gust of 0.1 C0 blowing north (from the south, 180°) at t* = 10, rising
    over 5, holding 5 and falling over 5, on the paper's sample: the parachute is pushed
    north before the payload follows, so the system leans north (θ < 0):

    >>> import numpy as np, parastab as ps
    >>> s = ps.paper_sample(CNa1=1.0)
    >>> gust = ps.wind.CosineGust(0.1, 180.0, onset=10.0, rise=5.0, hold=5.0, fall=5.0)
    >>> t = np.linspace(0.0, 40.0, 401)
    >>> x = ps.linear_response(ps.linear_analysis(s), gust, t)
    >>> x.shape
    (7, 401)
    >>> th3 = x[ps.LINEAR_STATE_NAMES.index("th3")]
    >>> bool(th3[:100].max() == 0.0 and th3.min() < 0.0)
    True
    """
    if isinstance(linear, Linearization):
        a, e = np.asarray(linear.state_matrix), np.asarray(linear.input_matrix)
        names: tuple[str, ...] = linear.state_names
        steady, system = np.asarray(linear.state), linear.system
    else:
        analysis = _analysis(linear)
        a, e = np.asarray(analysis.state_matrix), pitch_input_matrix(analysis)
        names, system = LINEAR_STATE_NAMES, analysis.system
        steady = reference_state(system)
    times = _times(t)
    x_init = _initial(x0, len(names))
    if position is not None:
        where = check_real_array("position", position)
        if where.shape != (3,) or not np.all(np.isfinite(where)):
            raise ParameterError(
                f"position = {_short(where.tolist())} must be 3 finite reals (x, y, z in L)"
            )
        steady = steady.copy()
        steady[list(layout.POSITION)] = where
    rtol = check_positive("rtol", rtol)
    atol = check_positive("atol", atol)
    if isinstance(wind, WindPart):
        forcing = _along_steady_motion(wind, linear, system, steady, times[0], e.shape[1])
    else:
        forcing = _sampled("wind", wind, times, e.shape[1])
    out = np.empty((len(names), times.size))
    out[:, 0] = x_init
    if times.size > 1:
        from scipy.integrate import solve_ivp  # `import parastab` leaves scipy for later

        sol = solve_ivp(
            lambda s, x: a @ x + e @ forcing(s),
            (float(times[0]), float(times[-1])),
            x_init,
            method="DOP853",
            t_eval=times,
            rtol=rtol,
            atol=atol,
        )
        if not sol.success:
            raise ParameterError(f"the linear response failed: {sol.message}")
        out = np.asarray(sol.y)
    if not np.all(np.isfinite(out)):
        raise ParameterError(
            "the linear response overflowed double precision: t, x0 or the wind is out of range"
        )
    return out


def _times(t: ArrayLike) -> FloatArray:
    arr = np.atleast_1d(check_real_array("t", t))
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ParameterError(f"t = {_short(arr.tolist())} must be a 1-D array of finite times")
    if np.any(np.diff(arr) <= 0.0):
        raise ParameterError(f"t = {_short(arr.tolist())} must be strictly increasing")
    return arr


def _initial(x0: ArrayLike | None, n: int) -> FloatArray:
    if x0 is None:
        return np.zeros(n)
    arr = check_real_array("x0", x0)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ParameterError(
            f"x0 = {_short(arr.tolist())} must be {n} finite reals, ordered as the model's states"
        )
    return np.array(arr, dtype=np.float64)


def _sampled(name: str, value: object, times: FloatArray, n: int) -> Callable[[float], FloatArray]:
    """Samples (len(t), n) of the inputs as a function of time, linear between them."""
    arr = check_real_array(name, value, what="a parastab.wind part or an array of samples")
    if arr.shape != (times.size, n) or not np.all(np.isfinite(arr)):
        raise ParameterError(
            f"{name} has shape {arr.shape}; samples must be finite, of shape "
            f"(len(t), {n}) = ({times.size}, {n})"
        )
    columns = [arr[:, k].copy() for k in range(n)]

    def forcing(s: float) -> FloatArray:
        return np.array([np.interp(s, times, c) for c in columns])

    return forcing


def _along_steady_motion(
    wind: WindPart,
    linear: LinearAnalysis | Linearization,
    system: System,
    steady: FloatArray,
    t0: float,
    n: int,
) -> Callable[[float], FloatArray]:
    """w(t*) of ``wind`` (the system's units) where each body meets it along the steady
    motion through ``steady`` at ``t0``: the pitch plane's north components (n = 2) or all
    of WIND_INPUT_NAMES (n = 6), in units of C0."""
    part = wind.nondimensional(_scales(system))
    d = system.dimensionless
    axis = {body: _body_axes(steady, body)[:, 2] for body in ("1", "2", "3")}
    offset = d["r1"] * axis["1"] + d["r2"] * axis["2"] + (d["r3"] + d["r4"]) * axis["3"]
    x1 = steady[list(layout.POSITION)]
    if isinstance(linear, Linearization):
        ground = rhs(system, steady, t=linear.t, wind=linear.wind)[list(layout.POSITION)]
    else:
        ground = np.array([0.0, 0.0, 1.0])  # vertical descent at C0
    columns = [0, 3] if n == len(PITCH_INPUT_NAMES) else list(range(len(WIND_INPUT_NAMES)))

    def forcing(s: float) -> FloatArray:
        here = x1 + ground * (s - t0)
        w = part.velocity(np.array([s, s]), np.array([here, here + offset]))
        out: FloatArray = np.concatenate([w[0], w[1]])[columns]
        return out

    return forcing
