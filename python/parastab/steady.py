"""Trims: the steady states of the nonlinear model, by a Newton solve on the exact Jacobian.

A trim is a state at which every integrated state is steady (the position is an output and
drifts at the descent velocity) and the riser constraint (Eq. 8) holds. Steady vertical
descent (Eq. 26) is one; a canopy whose C_N(α) crosses zero at α ≠ 0 has gliding ones,
which :func:`trims` finds over a range of the parachute's angle of attack.

The equations, in the integrated states z (``STATE_NAMES`` less the position), are

    dz/dt*(z) = 0,   c(z) = 0,   z_k = guess_k for the gauge states k,

where c is the constraint residual and the gauge states are those that
:mod:`parastab.linearization` holds against the model's symmetries (the joint heading and
each body's spin about its axis; at θ = 0 these are the headings ψ_j): without them the
trims form a continuum and the Jacobian is singular. The system is overdetermined but
consistent; it is solved by Gauss–Newton with the exact Jacobian (``ps.jacobian`` and the
exact constraint Jacobian) and a backtracking line search on the residual norm, each step
the least-squares (minimum-norm where rank-deficient) solution of the linearised equations.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from . import _layout as layout
from ._attitude import check_attitude
from ._errors import (
    ParameterError,
    SimulationError,
    _short,
    check_finite,
    check_int,
    check_positive,
)
from .linearization import (
    _GAUGE_PREFERENCE,
    DYNAMIC_NAMES,
    Linearization,
    _dynamic,
    _moved_by_wind,
    _orthonormal_columns,
    _pick,
    _winds_at,
    constraint_jacobian,
    gauge_generators,
    linearize,
)
from .model import (
    STATE_NAMES,
    _core_for,
    _finite_state,
    _system,
    _wolfs_state,
    pitched_state,
    reference_state,
)
from .system import System

if TYPE_CHECKING:
    from ._core import CoreSystem
    from .wind import WindPart

__all__ = ["Trim", "TrimError", "trim", "trims"]

FloatArray = NDArray[np.float64]

_FULL = np.array([STATE_NAMES.index(n) for n in DYNAMIC_NAMES], dtype=np.intp)
_INDEX = {name: k for k, name in enumerate(STATE_NAMES)}
_RATES = layout.POSITION

#: Default bound on max(|dz/dt*|, |c|) at a trim. The right-hand side rounds at about
#: 1e-16 of its largest terms (CT0 and the inertia ratios, O(1)–O(100)), so 1e-10 leaves
#: room and Newton's last step usually lands near 1e-15.
DEFAULT_TOL = 1e-10

#: Newton steps taken past tol to polish the trim (not counted in iterations).
_POLISH = 3


class TrimError(SimulationError):
    """:func:`trim` did not converge: the residual stayed above the tolerance.

    Attributes
    ----------
    residual_norm : float
        max(|dz/dt*|, |c|) at the last iterate.
    iterations : int
        The Newton iterations taken.
    state : ndarray
        The last iterate, ordered as STATE_NAMES.
    """

    def __init__(self, message: str, residual_norm: float, iterations: int, state: Any) -> None:
        super().__init__(message)
        self.residual_norm = float(residual_norm)
        self.iterations = int(iterations)
        self.state = np.array(state, dtype=np.float64)

    def __reduce__(self) -> tuple[Any, ...]:
        return (
            TrimError,
            (str(self), self.residual_norm, self.iterations, self.state.tolist()),
        )


def _readonly(a: Any) -> FloatArray:
    arr = np.array(a, dtype=np.float64)
    arr.setflags(write=False)
    return arr


def _tilt(y: FloatArray, body: str) -> float:
    """The angle of body's symmetry axis from the vertical: arccos(B33) = arccos(cφ cθ),
    computed as the atan2 of its horizontal and vertical parts for accuracy near 0."""
    th, phi = float(y[_INDEX["th" + body]]), float(y[_INDEX["phi" + body]])
    vertical = math.cos(phi) * math.cos(th)
    horizontal = math.hypot(math.sin(th), math.sin(phi) * math.cos(th))
    return math.atan2(horizontal, vertical)


def _alpha(u: float, v: float, w: float) -> float:
    return math.atan2(math.hypot(u, v), w)


@dataclass(frozen=True, eq=False)
class Trim:
    """A steady state of a system, as :func:`trim` finds it.

    Speeds are in units of C0 and angles in radians. The position in ``state`` is that of
    the guess: it drifts at ``velocity``.

    Attributes
    ----------
    system : System
        The system trimmed.
    state : ndarray, shape (len(STATE_NAMES),)
        The trim state, ordered as STATE_NAMES.
    residual_norm : float
        max(|dz/dt*|, |c|): the largest derivative of an integrated state and riser
        constraint residual left.
    iterations : int
        Gauss–Newton iterations taken (0 when the guess already was a trim).
    velocity : ndarray, shape (3,)
        The parachute CG's velocity in Earth axes (x, y horizontal, z down): the steady
        (x, y, z)'.
    descent_speed : float
        Its downward component.
    horizontal_speed : float
        Its horizontal magnitude.
    glide_angle : float
        The angle of the flight path from the vertical, atan2(horizontal, descent): 0 in
        vertical descent. The glide ratio is its tangent.
    alpha1, alpha3 : float
        The angles of attack of the parachute (at its CG) and of the payload (at its
        centre of pressure), atan2(√(u² + v²), w).
    tilt1, tilt2, tilt3 : float
        The angle of each body's symmetry axis (parachute, riser, payload) from the
        vertical.
    riser_force : float
        f; negative means the rigid riser pushes, which a real one cannot.
    wind : parastab.wind part or None
        The air it was trimmed in. The velocities in ``state`` are over the ground, so in
        a uniform wind W they are the calm trim's plus each body's Bᵀ W, ``velocity``
        includes the drift W, and α1, α3 are taken from the velocities relative to the
        air.
    """

    system: System
    state: FloatArray
    residual_norm: float
    iterations: int
    velocity: FloatArray
    descent_speed: float
    horizontal_speed: float
    glide_angle: float
    alpha1: float
    alpha3: float
    tilt1: float
    tilt2: float
    tilt3: float
    riser_force: float
    wind: WindPart | None = None

    @property
    def speed(self) -> float:
        """The parachute CG's speed, |velocity|."""
        return float(np.linalg.norm(self.velocity))

    @property
    def glide_ratio(self) -> float:
        """horizontal_speed / descent_speed."""
        return self.horizontal_speed / self.descent_speed

    def linearize(self) -> Linearization:
        """The linearisation about this trim (:func:`parastab.linearize`)."""
        return linearize(self.system, self.state, wind=self.wind)

    def _key(self) -> FloatArray:
        """What the trim is, independent of its heading: for telling trims apart."""
        return np.array(
            [
                self.alpha1,
                self.alpha3,
                self.tilt1,
                self.tilt2,
                self.tilt3,
                self.descent_speed,
                self.horizontal_speed,
            ]
        )

    def __reduce__(self) -> tuple[Any, ...]:
        return (
            _trim_again,
            (self.system, self.state.tolist(), self.residual_norm, self.iterations, self.wind),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trim):
            return NotImplemented
        return (
            self.system == other.system
            and np.array_equal(self.state, other.state)
            and self.residual_norm == other.residual_norm
            and self.iterations == other.iterations
            and self.wind == other.wind
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"Trim(alpha1={math.degrees(self.alpha1):.4g} deg, "
            f"glide_angle={math.degrees(self.glide_angle):.4g} deg, "
            f"descent_speed={self.descent_speed:.6g}, residual_norm={self.residual_norm:.3g})"
        )


def _trim_again(
    system: System, state: Any, residual_norm: float, iterations: int, wind: WindPart | None
) -> Trim:
    core = _core_for(system._quasi_steady(), wind)
    return _trim_from(system, state, residual_norm, iterations, core, wind)


def _relative(core: CoreSystem, system: System, y: FloatArray) -> FloatArray:
    """``y`` with each body's velocity made relative to the air where it meets it."""
    winds = _winds_at(core, system, y, 0.0)
    return y if winds is None else _moved_by_wind(y, winds, -1.0)


def _trim_from(
    system: System,
    state: Any,
    residual_norm: float,
    iterations: int,
    core: CoreSystem | None = None,
    wind: WindPart | None = None,
) -> Trim:
    core = system._core if core is None else core
    y = np.array(state, dtype=np.float64)
    dy, f = _core.rhs(core, y)
    rel = _relative(core, system, y)
    velocity = np.array([dy[k] for k in _RATES])
    horizontal = math.hypot(float(velocity[0]), float(velocity[1]))
    r4 = float(system.dimensionless["r4"])

    def s(name: str) -> float:
        return float(rel[_INDEX[name]])

    return Trim(
        system=system,
        state=_readonly(y),
        residual_norm=float(residual_norm),
        iterations=int(iterations),
        velocity=_readonly(velocity),
        descent_speed=float(velocity[2]),
        horizontal_speed=horizontal,
        glide_angle=math.atan2(horizontal, float(velocity[2])),
        alpha1=_alpha(s("u1"), s("v1"), s("w1")),
        alpha3=_alpha(s("u3") + r4 * s("q3"), s("v3") - r4 * s("p3"), s("w3")),
        tilt1=_tilt(y, "1"),
        tilt2=_tilt(y, "2"),
        tilt3=_tilt(y, "3"),
        riser_force=float(f),
        wind=wind,
    )


def _residuals(core: CoreSystem, y: FloatArray) -> FloatArray | None:
    """[dz/dt*; c] at y, or None where the model is not finite."""
    dy, _ = _core.rhs(core, y)
    out = np.concatenate([_dynamic(np.asarray(dy)), _core.constraint_residual(core, y)])
    return out if np.all(np.isfinite(out)) else None


def _norm(r: FloatArray | None) -> float:
    return math.inf if r is None else float(np.max(np.abs(r)))


def _merit(r: FloatArray | None) -> float:
    """½‖r‖₂², which the Gauss–Newton direction descends (the max norm need not fall)."""
    return math.inf if r is None else 0.5 * float(r @ r)


def trim(
    system: System,
    guess: ArrayLike | None = None,
    *,
    tol: float = DEFAULT_TOL,
    max_iter: int = 200,
    wind: WindPart | None = None,
    attitude: str = "euler",
) -> Trim:
    """A steady state of ``system`` near ``guess``, by Gauss–Newton on the exact Jacobian.

    The integrated states are made steady and the riser constraint is made to hold, with
    the gauge states (the headings, and where the bodies are tilted a roll angle) held at
    the guess's values; the module docstring of ``parastab.steady`` gives the equations.

    Parameters
    ----------
    system : System
        The system.
    guess : array_like, shape (len(STATE_NAMES),), optional
        Where to start, ordered as STATE_NAMES. Default: steady vertical descent
        (:func:`parastab.reference_state`), which is itself a trim of a system built with
        ``equilibrium=True``; for gliding trims start near the glide (e.g. from
        :func:`parastab.pitched_state`, or use :func:`trims`).
    tol : float, default 1e-10
        Convergence when max(|dz/dt*|, |c|) <= tol.
    max_iter : int, default 200
        The most Gauss–Newton iterations. From a guess tens of degrees off, a glide
        can take a hundred damped steps before the quadratic convergence sets in.
    wind : parastab.wind part, optional
        The air, as :func:`parastab.simulate` takes it (SI parts for a
        ``System.from_physical``, dimensionless otherwise). A uniform wind leaves the
        relative equilibrium unchanged: the trim is the calm one with each body's velocity
        over the ground moved by Bᵀ W, drifting with the wind (the default guess is the
        reference state so moved, a trim at once). In a wind that varies with altitude the
        motion is made steady at the guess's position, with the air as it is there (the
        position is held): a steady shear changes the trim, which then holds only
        instantaneously, as the bodies descend through the field. Time (for a gust) is 0.
    attitude : {"euler", "quaternion"}, default "euler"
        The coordinates of the Newton solve (docs/theory.md §5.3). "quaternion" solves in
        the tangent space of the quaternion model (the Jacobian of
        ``ps.jacobian(..., attitude="quaternion")``), its steps rotations of each body, so
        no iterate meets the Euler angles' singularity; the gauge is held by keeping each
        step orthogonal to the symmetries (the joint heading, each body's spin), so the
        trim found may differ from the Euler solve's by such a symmetry. The trim is
        returned in the Euler layout.

    Returns
    -------
    Trim

    Raises
    ------
    ParameterError
        For a bad ``system``, ``guess``, ``tol`` or ``max_iter``.
    TrimError
        (a :class:`parastab.SimulationError`) if the residual is still above ``tol``
        after ``max_iter`` iterations or no step reduces it; the message gives the
        residual and the iterations.

    Examples
    --------
    >>> import parastab as ps
    >>> t = ps.trim(ps.paper_sample())
    >>> t.iterations, t.descent_speed, t.glide_angle
    (0, 1.0, 0.0)

    With CT0 above C_T1 + rA·C_T3 the system is too heavy for descent at C0, and the trim
    descends faster, at √(CT0 / (C_T1 + rA·C_T3)):

    >>> d = dict(ps.paper_sample().dimensionless)
    >>> heavy = ps.System.from_dimensionless(
    ...     **{k: d[k] for k in ("k1", "i1", "k3", "i3", "r1", "r2", "r3", "r4", "rA", "r1g")},
    ...     CNa1=0.1, CT1=1.0, CNa3=1.0, CT3=0.5, CT0=1.5 * 1.21, equilibrium=False)
    >>> round(ps.trim(heavy).descent_speed ** 2, 12)
    1.21

    In a uniform wind the trim is the calm one, drifting with the air (here 0.2 C0 from
    the east, so westward):

    >>> t = ps.trim(ps.paper_sample(), wind=ps.wind.Uniform(0.2, direction=90.0))
    >>> t.iterations, t.alpha1, round(float(t.velocity[1]), 12), t.descent_speed
    (0, 0.0, -0.2, 1.0)
    """
    system = _system(system)
    form = check_attitude(attitude)
    if len(system.state_names) != len(STATE_NAMES):
        # A lagged system's trims are its quasi-steady twin's, each lag settled on its
        # crossflow (docs/theory.md §5.2): linearize settles them from Wolf's states.
        start = None if guess is None else _wolfs_state(system, guess, "guess")
        twin = system._quasi_steady()
        found = trim(twin, start, tol=tol, max_iter=max_iter, wind=wind, attitude=form)
        return replace(found, system=system)
    if form == "quaternion":
        return _quaternion_trim(system, guess, tol, max_iter, wind)
    core = _core_for(system, wind)
    y = reference_state(system) if guess is None else _finite_state(guess, "guess").copy()
    if guess is None:
        y = _in_wind(core, system, y)
    tol = check_positive("tol", tol)
    max_iter = check_int("max_iter", max_iter, minimum=1, maximum=100_000)
    r = _residuals(core, y)
    if r is None:
        raise ParameterError(
            f"guess = {_short(y.tolist())} is out of range: the model is not finite there"
        )
    # Hold the gauge states chosen at the guess (as linearize would choose them there).
    gauge = _pick(
        _orthonormal_columns(gauge_generators(y)),
        [DYNAMIC_NAMES.index(n) for n in _GAUGE_PREFERENCE],
        list(range(len(DYNAMIC_NAMES))),
    )
    fixing = np.zeros((len(gauge), len(DYNAMIC_NAMES)))
    fixing[np.arange(len(gauge)), gauge] = 1.0

    def moved(state: FloatArray, step: FloatArray) -> FloatArray:
        out: FloatArray = state.copy()
        out[_FULL] += step
        return out

    def equations(state: FloatArray, r: FloatArray) -> tuple[FloatArray, FloatArray]:
        jac = _core.jacobian(core, state, 0.0, False)
        matrix: FloatArray = np.vstack([jac, constraint_jacobian(system, state), fixing])
        return matrix, np.concatenate([r, np.zeros(len(gauge))])

    y, norm, iterations = _gauss_newton(
        y,
        r,
        lambda state: _residuals(core, state),
        moved,
        equations,
        lambda state: state,
        tol=tol,
        max_iter=max_iter,
    )
    return _trim_from(system, y, norm, iterations, core, wind)


def _quaternion_trim(
    system: System, guess: ArrayLike | None, tol: float, max_iter: int, wind: WindPart | None
) -> Trim:
    """:func:`trim` in the tangent space of the quaternion model (docs/theory.md §5.3)."""
    from . import _attitude

    core = _core_for(system, wind)
    y = reference_state(system) if guess is None else _finite_state(guess, "guess").copy()
    if guess is None:
        y = _in_wind(core, system, y)
    tol = check_positive("tol", tol)
    max_iter = check_int("max_iter", max_iter, minimum=1, maximum=100_000)
    quat = _attitude.QUAT_NAMES
    qcore = core.with_attitude("quaternion")
    yq = _attitude.to_quaternion(y, STATE_NAMES)

    def residuals(state: FloatArray) -> FloatArray | None:
        # The tangent derivative (velocities' and rates' rates, each body's rates (p, q, 0)
        # from 2 vec(q̄ ⊗ q')) and the constraint, which reads B only.
        dy, _ = _core.rhs(qcore, np.ascontiguousarray(state))
        _, p = _attitude.tangent_maps(state, quat)
        c = _core.constraint_residual(core, _attitude.to_euler(state, quat))
        out = np.concatenate([(p @ np.asarray(dy))[_FULL], c])
        return out if np.all(np.isfinite(out)) else None

    def moved(state: FloatArray, step: FloatArray) -> FloatArray:
        # Velocities and rates add; each body turns by its rotation vector, q ⊗ exp(δθ/2).
        e, _ = _attitude.tangent_maps(state, quat)
        full = np.zeros(len(STATE_NAMES))
        full[_FULL] = step
        out = state + e @ full  # first order, then exactly on the sphere:
        for j in "123":
            rows = [quat.index(f"q{c}{j}") for c in "wxyz"]
            delta = np.array([full[STATE_NAMES.index(a + j)] for a in ("phi", "th", "psi")])
            angle = float(np.linalg.norm(delta))
            turn = np.concatenate(
                ([math.cos(0.5 * angle)], np.sinc(angle / (2 * math.pi)) * 0.5 * delta)
            )
            out[rows] = _attitude._left(state[rows]) @ turn
            out[rows] /= np.linalg.norm(out[rows])
        return out

    def constraint_jacobian_tangent(state: FloatArray) -> FloatArray:
        # c is smooth in the rotation vectors: central differences (h = 1e-7; the Newton
        # iteration needs a Jacobian, its residual is exact).
        h = 1e-7
        out = np.zeros((3, len(DYNAMIC_NAMES)))
        for k in range(len(DYNAMIC_NAMES)):
            step = np.zeros(len(DYNAMIC_NAMES))
            step[k] = h
            up = _core.constraint_residual(core, _attitude.to_euler(moved(state, step), quat))
            down = _core.constraint_residual(core, _attitude.to_euler(moved(state, -step), quat))
            out[:, k] = (np.asarray(up) - np.asarray(down)) / (2 * h)
        return out

    def gauge(state: FloatArray) -> FloatArray:
        # The symmetries as tangent directions: the joint heading (each body's rotation
        # vector Bᵀ e_z), and each body's spin about its axis (e_z, with its body-axis
        # velocity and rates turned: (u, v)' = (v, −u), (p, q)' = (q, −p)).
        e_state = _attitude.to_euler(state, quat)
        heading = np.zeros(len(STATE_NAMES))
        spins = []
        for j in "123":
            rows = [quat.index(f"q{c}{j}") for c in "wxyz"]
            b = _core_rotation(state[rows])
            for a, k in (("phi", 0), ("th", 1), ("psi", 2)):
                heading[STATE_NAMES.index(a + j)] = b[2, k]
            spin = np.zeros(len(STATE_NAMES))
            spin[STATE_NAMES.index("psi" + j)] = 1.0
            pairs = [("p", "q")] + ([("u", "v")] if j != "2" else [])
            for x, yname in pairs:
                spin[STATE_NAMES.index(x + j)] = e_state[STATE_NAMES.index(yname + j)]
                spin[STATE_NAMES.index(yname + j)] = -e_state[STATE_NAMES.index(x + j)]
            spins.append(spin)
        g = np.array([heading, *spins]).T[_FULL]
        fixing: FloatArray = _orthonormal_columns(g).T
        return fixing

    r = residuals(yq)
    if r is None:
        raise ParameterError(
            f"guess = {_short(y.tolist())} is out of range: the model is not finite there"
        )

    def equations(state: FloatArray, r: FloatArray) -> tuple[FloatArray, FloatArray]:
        e, p = _attitude.tangent_maps(state, quat)
        ambient = _core.jacobian(qcore, np.ascontiguousarray(state), 0.0, True)
        jac = (p @ ambient @ e)[np.ix_(_FULL, _FULL)]
        fixing = gauge(state)
        matrix = np.vstack([jac, constraint_jacobian_tangent(state), fixing])
        return matrix, np.concatenate([r, np.zeros(fixing.shape[0])])

    yq, norm, iterations = _gauss_newton(
        yq,
        r,
        residuals,
        moved,
        equations,
        lambda state: _attitude.to_euler(state, quat),
        tol=tol,
        max_iter=max_iter,
    )
    y = _attitude.to_euler(yq, quat)
    return _trim_from(system, y, norm, iterations, core, wind)


def _core_rotation(q: FloatArray) -> FloatArray:
    """B of the quaternion q (w, x, y, z), any norm."""
    w, x, y, z = (float(v) for v in q / np.linalg.norm(q))
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _in_wind(core: CoreSystem, system: System, y: FloatArray) -> FloatArray:
    """``y`` with each body's velocity over the ground moved by the wind where it meets
    it, so that its velocity relative to the air is ``y``'s."""
    winds = _winds_at(core, system, y, 0.0)
    return y if winds is None else _moved_by_wind(y, winds)


def _gauss_newton(
    y: FloatArray,
    r: FloatArray,
    residuals: Callable[[FloatArray], FloatArray | None],
    moved: Callable[[FloatArray, FloatArray], FloatArray],
    equations: Callable[[FloatArray, FloatArray], tuple[FloatArray, FloatArray]],
    reported: Callable[[FloatArray], FloatArray],
    *,
    tol: float,
    max_iter: int,
) -> tuple[FloatArray, float, int]:
    """Gauss–Newton from ``y`` (residuals ``r``) to a residual max norm ≤ ``tol``: the last
    iterate, its norm and the iterations taken. ``equations(y, r)`` is the least-squares
    system (the Jacobian with its gauge rows) of the step, ``moved(y, step)`` takes it, and
    ``reported(y)`` is the iterate a TrimError reports (ordered as STATE_NAMES)."""
    norm, iterations, polish = _norm(r), 0, 0
    # Past tol, up to _POLISH more steps while each at least halves the residual: the
    # residual bounds the state's error only through the Jacobian's scale (a heavy body's
    # w' moves by 2 C_T δw / (k r)), and Newton's next step costs little.
    while norm > tol or (0.0 < norm and polish < _POLISH):
        if norm <= tol:
            polish += 1
        elif iterations == max_iter:
            raise _not_converged(norm, iterations, tol, reported(y), "max_iter reached")
        matrix, rhs = equations(y, r)
        if not np.all(np.isfinite(matrix)):
            raise _not_converged(
                norm, iterations, tol, reported(y), "the Jacobian is not finite there"
            )
        step = np.asarray(-np.linalg.lstsq(matrix, rhs, rcond=None)[0], dtype=np.float64)
        if polish:
            trial = moved(y, step)
            r_trial = residuals(trial)
            if r_trial is None or not _norm(r_trial) <= 0.5 * norm:
                break
            y, r, norm = trial, r_trial, _norm(r_trial)
            continue
        iterations += 1
        # Backtrack until the residual falls (a step that overshoots a trim, or crosses
        # θ = ±90° where the model is not finite, is halved).
        t, merit = 1.0, _merit(r)
        while True:
            trial = moved(y, t * step)
            r_trial = residuals(trial)
            # Armijo's condition on ½‖r‖², whose slope along the step is −‖r‖² where the
            # linearised equations are solved exactly.
            if r_trial is not None and _merit(r_trial) <= (1.0 - 1e-4 * t) * merit:
                break
            t *= 0.5
            if t < 1e-10:
                raise _not_converged(
                    norm,
                    iterations,
                    tol,
                    reported(y),
                    "no step along the Gauss–Newton direction reduces it",
                )
        y, r = trial, r_trial
        norm = _norm(r)
    return y, norm, iterations


def _not_converged(norm: float, iterations: int, tol: float, y: FloatArray, why: str) -> TrimError:
    return TrimError(
        f"trim did not converge: the residual max(|dz/dt*|, |c|) is {norm:.3g} > tol = "
        f"{tol:.3g} after {iterations} iterations ({why}); the last iterate is "
        f"{_short(y.tolist())}. Start from another guess (trims() tries many)",
        norm,
        iterations,
        y,
    )


def _guesses(system: System, alpha: float) -> list[FloatArray]:
    """Starting states with the parachute at angle of attack ``alpha``: every body pitched
    by it with the velocity vertical (below 80°), and the bodies upright with the velocity
    slanted by it."""
    out: list[FloatArray] = []
    if alpha < math.radians(80.0):
        out.append(pitched_state(system, math.degrees(alpha)))
    y = reference_state(system)
    for body in ("1", "3"):
        y[_INDEX["u" + body]] = math.sin(alpha)
        y[_INDEX["w" + body]] = math.cos(alpha)
    out.append(y)
    return out


def trims(
    system: System,
    alpha1: tuple[float, float] = (0.0, math.pi / 2),
    *,
    n_starts: int = 19,
    tol: float = DEFAULT_TOL,
    max_iter: int = 200,
    distinct: float = 1e-6,
    wind: WindPart | None = None,
) -> tuple[Trim, ...]:
    """All the trims of ``system`` whose parachute angle of attack lies in ``alpha1``.

    Multi-start: :func:`trim` from ``n_starts`` parachute angles of attack spread evenly
    over the range, two guesses each (every body pitched by it with the velocity vertical,
    and the bodies upright with the velocity slanted by it). Starts that do not converge
    are dropped; trims that differ by less than ``distinct`` in every one of α1, α3, the
    three tilts and the two speeds are the same trim (a glide and its mirror image in
    another heading are one); those with α1 outside the range are left out.

    The starts vary the parachute's angle only, so a trim is found only if some start in
    the range converges to it: one whose payload hangs far from the parachute's attitude
    may be reached only from starts beyond it. Widen the range (the default) to be sure.

    Parameters
    ----------
    system : System
        The system.
    alpha1 : (float, float), default (0, π/2)
        The range of the parachute's angle of attack, radians, within [0, π].
    n_starts : int, default 19
        The angles of attack to start from (the ends of the range included).
    tol, max_iter
        As :func:`trim`.
    distinct : float, default 1e-6
        How far apart two trims must be to count as two.
    wind : parastab.wind part, optional
        As :func:`trim`; the guesses' velocities are relative to the air.

    Returns
    -------
    tuple of Trim
        Sorted by increasing α1; empty if none was found.

    Examples
    --------
    >>> import parastab as ps
    >>> [round(t.alpha1, 12) for t in ps.trims(ps.paper_sample(), n_starts=3)]
    [0.0]
    """
    system = _system(system)
    lo, hi = _range(alpha1)
    n_starts = check_int("n_starts", n_starts, minimum=1, maximum=10_000)
    distinct = check_positive("distinct", distinct)
    tol = check_positive("tol", tol)
    max_iter = check_int("max_iter", max_iter, minimum=1, maximum=100_000)
    found: list[Trim] = []
    starts = [0.5 * (lo + hi)] if n_starts == 1 else np.linspace(lo, hi, n_starts).tolist()
    for alpha in starts:
        for guess in _guesses(system, alpha):
            try:
                start = guess if wind is None else _in_wind(_core_for(system, wind), system, guess)
                t = trim(system, start, tol=tol, max_iter=max_iter, wind=wind)
            except TrimError:
                continue
            if not lo - distinct <= t.alpha1 <= hi + distinct:
                continue
            key = t._key()
            same = [k for k, u in enumerate(found) if np.all(np.abs(u._key() - key) < distinct)]
            if not same:
                found.append(t)
            elif t.residual_norm < found[same[0]].residual_norm:
                found[same[0]] = t
    return tuple(sorted(found, key=lambda t: (t.alpha1, t.glide_angle)))


def _range(alpha1: object) -> tuple[float, float]:
    lo_raw: object
    hi_raw: object
    try:
        lo_raw, hi_raw = alpha1  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ParameterError(
            f"alpha1 = {_short(alpha1)} is out of range; it must be a pair (low, high) of "
            "angles of attack in radians, 0 <= low <= high <= pi"
        ) from None
    lo = check_finite("alpha1[0]", lo_raw)
    hi = check_finite("alpha1[1]", hi_raw)
    if not 0.0 <= lo <= hi <= math.pi:
        raise ParameterError(
            f"alpha1 = ({lo!r}, {hi!r}) is out of range; it must satisfy "
            "0 <= low <= high <= pi (radians)"
        )
    return lo, hi
