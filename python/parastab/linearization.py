"""The linearisation of the nonlinear model at any state, from its exact Jacobian.

:func:`linearize` turns ``ps.jacobian`` (dual numbers through the right-hand side) into a
state-space matrix over the states the motion depends on, with its eigenvalues, modes table
and ``damp()`` in the form of :class:`parastab.LinearAnalysis`. At steady vertical descent
it reproduces Eq. 29 (docs/theory.md §2.3): the seven roots twice (pitch and yaw planes) and the
axial root −G15; at any other trim (:func:`parastab.trim`) it is the analysis the paper's
G coefficients cannot give.

The reduction
-------------
The integrated states z (``STATE_NAMES`` without the position x, y, z, which is an output:
nothing feeds back from it) carry three kinds of direction that are not motion:

1. **The constraint invariants.** The right-hand side enforces the riser constraint
   (Eq. 8) only in its differentiated form, so its residual c(z) (3 components, Earth
   axes) is a first integral: C = ∂c/∂z satisfies C·J = 0 at a trim. The motion lives on
   the level set c = const, whose tangent space T = null(C) J leaves invariant. These are
   the "axial constraint on w1 − w3 and the two invariants" of docs/theory.md §2.7 item 5.
2. **The gauge (symmetry) directions.** The model is unchanged by turning the whole
   system about the vertical (the joint heading: every ψ_j by the same angle) and by
   spinning any body about its own symmetry axis, its body-axis components turning with
   it (the bodies are axisymmetric and have no roll rate, R_j ≡ 0). At a trim each of
   these generators g is a right null vector of J. At vertical descent the spins are the
   headings ψ1, ψ2, ψ3 and the joint heading is their sum (3 directions); at a glide they
   are 4.
3. **The position**, dropped as above.

The linearisation is the operator J induces on the quotient T / span(G), in named
coordinates rather than an abstract basis:

- the gauge is fixed by holding k_g states at their values (preferring the headings ψ,
  then the roll angles φ, then θ: any k_g states on which the generators are
  independent);
- the riser constraint is solved for k_c states (preferring the riser's rates q2, p2 and
  then the payload's w3, u3, v3, which is Wolf's own elimination in Eq. 29): a
  perturbation of the kept states x determines δz = S x in T;
- the state matrix is A = P J S, where P reads the kept states of a vector of T after
  removing its component along the generators (P g = 0 for g in span(G), P S = I).

Each choice is made greedily from the preference lists on orthonormalised generators and
constraint rows, accepting a state only when it is well conditioned (its row's component
new to the rows already chosen at least 0.3 of the row); states left over are chosen by
pivoting. The eigenvalues of A do not depend on these choices (they are those of the
induced operator); the matrix's entries do, and with the default choice they are
readable: at vertical descent the kept states are
u1 v1 w1 u3 v3 p1 q1 p3 q3 th1 phi1 th2 phi2 th3 phi3, and the rows and columns of
(u1, th1, q1, u3, th3, q3, th2) are Eq. 29's matrix itself.

C is the exact derivative of the core's residual: c is affine in each velocity and rate
(a central difference of step 1 is exact for it) and, through B = Rz(ψ)Ry(θ)Rx(φ), a
first-degree trigonometric polynomial in each Euler angle (the shift rule
[c(a + π/2) − c(a − π/2)]/2 is exact for it).

Away from a trim, J does not leave T invariant and the generators are not null vectors;
A = P J S is then still the Jacobian of the reduced coordinates' rates, but its eigenvalues
describe no steady motion. :attr:`Linearization.residual` says how far the state is from
one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from . import _layout as layout
from ._errors import ParameterError, _short, check_finite
from .linear import _damp, _mode_rows, _modes_frame, _sort_roots
from .model import STATE_NAMES, _core_for, _run_state, _state, _system
from .system import System

if TYPE_CHECKING:
    import pandas as pd

    from ._core import CoreSystem
    from .wind import WindPart

__all__ = ["WIND_INPUT_NAMES", "Linearization", "linearize"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: The position: an output of the model that nothing feeds back from (api.md).
POSITION_NAMES: tuple[str, ...] = tuple(STATE_NAMES[i] for i in layout.POSITION)

#: The integrated states, in the order of the rows and columns of ``ps.jacobian``.
DYNAMIC_NAMES: tuple[str, ...] = tuple(n for n in STATE_NAMES if n not in POSITION_NAMES)

_INDEX = {name: k for k, name in enumerate(DYNAMIC_NAMES)}
_FULL = np.array([STATE_NAMES.index(n) for n in DYNAMIC_NAMES], dtype=np.intp)

#: Every state name of any layout: Wolf's, then the lag states (Wolf's come first in each).
_ALL_NAMES: tuple[str, ...] = layout.LAGGED_NAMES

#: The inputs of :attr:`Linearization.input_matrix`, its columns: the wind (x north, y east,
#: z down, Earth axes, in units of C0) at the parachute's CG (1) and at the payload's centre
#: of pressure (3), where each body meets it (docs/theory.md §5.1, §5.1.10).
WIND_INPUT_NAMES: tuple[str, ...] = ("Wx1", "Wy1", "Wz1", "Wx3", "Wy3", "Wz3")

#: Bodies with Euler angles, named by their digit (parachute 1, riser 2, payload 3).
_BODIES: tuple[str, ...] = tuple(n[3:] for n in DYNAMIC_NAMES if n.startswith("psi"))


#: Preferred states to hold fixed against the gauge: headings, then roll, then pitch.
_GAUGE_PREFERENCE: tuple[str, ...] = tuple(
    f"{angle}{body}" for angle in ("psi", "phi", "th") for body in _BODIES
)

#: Preferred states to solve the riser constraint for: the riser's rates, then the
#: payload's velocity (Wolf's elimination); then any, last states first.
_CONSTRAINT_PREFERENCE: tuple[str, ...] = ("q2", "p2", "w3", "u3", "v3")

#: A preferred state is accepted for a choice when its row's new component (orthogonal to
#: the rows already chosen) is at least this fraction of the row itself, and the row is
#: at least _NEGLIGIBLE of the largest. The chosen block is then well conditioned up to
#: a scaling of its columns, which Gaussian elimination does not mind.
_ACCEPT = 0.3
_NEGLIGIBLE = 1e-6

#: |Im λ| <= this · |λ| counts as a real root (the core's REAL_TOL).
_REAL_TOL = 1e-12

#: Singular values below this, relative to the largest, count as zero in ranks.
_RANK_TOL = 1e-8


def _is_angle(name: str) -> bool:
    return name in layout.ANGLE_NAMES


def _dynamic(y: FloatArray) -> FloatArray:
    out: FloatArray = y[_FULL]
    return out


def constraint_jacobian(system: System, y: ArrayLike) -> FloatArray:
    """∂c/∂z, the exact Jacobian of the riser-constraint residual (Eq. 8) with respect to
    the integrated states, shape (3, len(DYNAMIC_NAMES)).

    c is affine in each velocity and rate, and a first-degree trigonometric polynomial in
    each Euler angle, so the central difference of step 1 and the shift rule of step π/2
    are exact for it, up to rounding.
    """
    system = _system(system)
    state = _state(y)
    core = system._core
    out = np.empty((3, len(DYNAMIC_NAMES)))
    for k, name in enumerate(DYNAMIC_NAMES):
        step = math.pi / 2 if _is_angle(name) else 1.0
        up, down = state.copy(), state.copy()
        up[_FULL[k]] += step
        down[_FULL[k]] -= step
        diff = _core.constraint_residual(core, up) - _core.constraint_residual(core, down)
        out[:, k] = diff / (2.0 * math.sin(step) if _is_angle(name) else 2.0)
    if not np.all(np.isfinite(out)):
        raise ParameterError(
            f"y = {_short(state.tolist())} is out of range: the riser constraint's "
            "derivative is not finite there"
        )
    return out


def gauge_generators(y: ArrayLike) -> FloatArray:
    """The symmetry directions of the model at ``y``, one column each, shape
    (len(DYNAMIC_NAMES), 1 + number of bodies): the joint heading (every ψ_j + 1), then
    the spin of each body about its own symmetry axis.

    The spin of body j, B_j → B_j Rz(γ), moves its Euler angles at the rates of a body
    rate (0, 0, 1): (ψ, θ, φ)' = (cos φ / cos θ, −sin φ, cos φ tan θ), and turns its
    body-axis components: (u, v)' = (v, −u), (p, q)' = (q, −p).
    """
    return _generators(_state(y), DYNAMIC_NAMES, None)


def _generators(
    state: FloatArray, names: tuple[str, ...], winds: dict[str, FloatArray] | None
) -> FloatArray:
    """:func:`gauge_generators` over ``names``, in the air whose velocity at each body
    (``winds``, by body digit, Earth axes) is given (None: still air).

    In a uniform wind the joint heading turns the bodies but not the air, so it is a
    symmetry only with each body's velocity over the ground moved to keep its velocity
    relative to the air: δv_j = −B_jᵀ(e_z × W_j), and the relative equilibrium is the calm
    one. The spins turn the relative velocity with the body and stay as they are. Where
    the names include the position (a wind that varies in space), the heading is no
    symmetry (the field's direction does not turn) and is left out, and x and y are
    symmetries: no part of a wind depends on the horizontal position.
    """
    index = {name: k for k, name in enumerate(names)}
    z = state[[_ALL_NAMES.index(n) for n in names]]
    horizontal = [n for n in POSITION_NAMES[:2] if n in index]
    out = np.zeros((len(names), 1 + len(_BODIES) + len(horizontal)))
    for body in _BODIES:
        out[index["psi" + body], 0] = 0.0 if horizontal else 1.0
    if winds is not None and not horizontal:
        for body, w in winds.items():
            frame = _body_axes(state, body)
            shift = -frame.T @ np.cross([0.0, 0.0, 1.0], w)
            for i, axis in enumerate("uvw"):
                out[index[axis + body], 0] += shift[i]
    for col, body in enumerate(_BODIES, start=1):
        th, phi = float(z[index["th" + body]]), float(z[index["phi" + body]])
        out[index["psi" + body], col] = math.cos(phi) / math.cos(th)
        out[index["th" + body], col] = -math.sin(phi)
        out[index["phi" + body], col] = math.cos(phi) * math.tan(th)
        # Body-axis pairs turn with the spin: the velocity, the rates, and a lagged
        # crossflow (a_jx, a_jy, docs/theory.md §5.2) where the system has one.
        for a, b in (
            (f"u{body}", f"v{body}"),
            (f"p{body}", f"q{body}"),
            (f"a{body}x", f"a{body}y"),
        ):
            if a in index and b in index:
                ia, ib = index[a], index[b]
                out[ia, col] = z[ib]
                out[ib, col] = -z[ia]
    for k, name in enumerate(horizontal, start=1 + len(_BODIES)):
        out[index[name], k] = 1.0
    return out[:, 1:] if horizontal else out


def _moved_by_wind(
    state: FloatArray, winds: Mapping[str, FloatArray], sign: float = 1.0
) -> FloatArray:
    """A copy of ``state`` with each body's velocity over the ground moved by ``sign``
    times the wind ``winds[body]`` (Earth axes) in its own axes, B_jᵀ W: +1 carries a
    motion relative to the air into it, −1 takes it back out."""
    out: FloatArray = state.copy()
    for body, w in winds.items():
        k = [STATE_NAMES.index(a + body) for a in "uvw"]
        out[k] += sign * (_body_axes(state, body).T @ w)
    return out


def _body_axes(state: FloatArray, body: str) -> FloatArray:
    """B_j, body to Earth axes, from the Euler angles of body ``body``."""
    psi, th, phi = (float(state[STATE_NAMES.index(a + body)]) for a in ("psi", "th", "phi"))
    # B = Rz(ψ) Ry(θ) Rx(φ) (Eq. 2, corrected; docs/theory.md §1.3).
    c, s = math.cos, math.sin
    rz = np.array([[c(psi), -s(psi), 0.0], [s(psi), c(psi), 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[c(th), 0.0, s(th)], [0.0, 1.0, 0.0], [-s(th), 0.0, c(th)]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c(phi), -s(phi)], [0.0, s(phi), c(phi)]])
    out: FloatArray = rz @ ry @ rx
    return out


def _winds_at(
    core: CoreSystem, system: System, state: FloatArray, t: float
) -> dict[str, FloatArray] | None:
    """The air's velocity where each body with velocity states meets it: the parachute at
    its CG, the payload at its centre of pressure (None in still air)."""
    if not core.windy:
        return None
    d = system.dimensionless
    x1 = state[list(layout.POSITION)]
    axis = {body: _body_axes(state, body)[:, 2] for body in _BODIES}
    cp3 = x1 + d["r1"] * axis["1"] + d["r2"] * axis["2"] + (d["r3"] + d["r4"]) * axis["3"]
    where = {"1": x1, "3": cp3}
    return {
        body: np.array(core.wind_velocity(t, [float(c) for c in where[body]]))
        for body in where
        if "u" + body in STATE_NAMES
    }


def _orthonormal_columns(m: FloatArray) -> FloatArray:
    """An orthonormal basis of the column space of ``m`` (rank by :data:`_RANK_TOL`)."""
    u, s, _ = np.linalg.svd(m, full_matrices=False)
    if s.size == 0 or s[0] == 0.0:
        return np.zeros((m.shape[0], 0))
    out: FloatArray = u[:, s > _RANK_TOL * s[0]]
    return out


def _pick(rows: FloatArray, preference: Sequence[int], allowed: Sequence[int]) -> list[int]:
    """Indices i (from ``allowed``) whose rows of ``rows`` (n × k, orthonormal columns)
    form an invertible k × k block: greedily in ``preference`` order where each brings a
    new component of at least :data:`_ACCEPT` of its own norm, then by largest new
    component."""
    k = rows.shape[1]
    chosen: list[int] = []
    basis = np.zeros((0, k))

    def residual(i: int) -> FloatArray:
        r: FloatArray = rows[i] - basis.T @ (basis @ rows[i])
        return r

    def take(i: int) -> None:
        nonlocal basis
        r = residual(i)
        basis = np.vstack([basis, r / np.linalg.norm(r)])
        chosen.append(i)

    norms = np.linalg.norm(rows, axis=1)
    scale = max((float(norms[i]) for i in allowed), default=0.0)
    for i in preference:
        if len(chosen) == k:
            break
        if (
            i in allowed
            and i not in chosen
            and norms[i] >= _NEGLIGIBLE * scale
            and np.linalg.norm(residual(i)) >= _ACCEPT * norms[i]
        ):
            take(i)
    while len(chosen) < k:
        rest = [i for i in allowed if i not in chosen]
        take(max(rest, key=lambda i: float(np.linalg.norm(residual(i)))))
    return chosen


@dataclass(frozen=True)
class _Reduction:
    kept: list[int]
    gauge: list[int]
    solved: list[int]
    basis: FloatArray  # S, n × m: δz = S x
    reader: FloatArray  # P, m × n: x' = P δz'


def _reduction(
    system: System,
    y: FloatArray,
    names: tuple[str, ...] = DYNAMIC_NAMES,
    winds: dict[str, FloatArray] | None = None,
) -> _Reduction:
    n = len(names)
    index = {name: k for k, name in enumerate(names)}
    everything = list(range(n))
    gauge_basis = _orthonormal_columns(_generators(y, names, winds))
    first = [*POSITION_NAMES[:2], *_GAUGE_PREFERENCE]
    gauge = _pick(gauge_basis, [index[s] for s in first if s in index], everything)
    # The constraint's rows, orthonormalised: the same null space, better conditioned. The
    # constraint does not involve the position.
    dynamic = constraint_jacobian(system, y[: layout.N_STATES])
    full = np.zeros((3, n))
    full[:, [index[name] for name in DYNAMIC_NAMES]] = dynamic
    rows = _orthonormal_columns(full.T)
    free = [i for i in everything if i not in gauge]
    preference = [index[s] for s in _CONSTRAINT_PREFERENCE if s in index] + free[::-1]
    solved = _pick(rows, preference, free)
    kept = [i for i in free if i not in solved]
    m = len(kept)
    basis = np.zeros((n, m))
    basis[kept, np.arange(m)] = 1.0
    if solved:
        constraint = rows.T  # k_c × n
        basis[solved, :] = -np.linalg.solve(constraint[:, solved], constraint[:, kept])
    reader = np.zeros((m, n))
    reader[np.arange(m), kept] = 1.0
    if gauge:
        # P = E_kept − G_kept G_gauge⁻¹ E_gauge for a basis G of the generators' span.
        g = gauge_basis
        reader[:, gauge] = -np.linalg.solve(g[gauge].T, g[kept].T).T
    return _Reduction(kept, gauge, solved, basis, reader)


def _readonly(a: Any) -> Any:
    arr = np.array(a)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Linearization:
    """The linearisation of a system at one state; build it with :func:`linearize`.

    The members that :class:`parastab.LinearAnalysis` has mean the same here: ``roots``,
    ``lambda_p``, ``state_matrix``, ``modes`` and ``damp()``.

    Attributes
    ----------
    system : System
        The system linearised.
    state : ndarray, shape (len(STATE_NAMES),)
        The state it was linearised at.
    state_names : tuple of str
        The kept states, the rows and columns of ``state_matrix``, in STATE_NAMES order.
    state_matrix : ndarray, shape (m, m)
        A of x' = A x over ``state_names`` (the module docstring says how it is reduced).
    roots : ndarray of complex, shape (m,)
        The eigenvalues of A, sorted as :attr:`LinearAnalysis.roots` (pairs adjacent, +Im
        first, by decreasing |Im|; real roots last by decreasing real part).
    eigenvectors : ndarray of complex, shape (m, m)
        Column k is a unit eigenvector of A for ``roots[k]``, over ``state_names``.
    basis : ndarray, shape (len(DYNAMIC_NAMES), m)
        S: a perturbation x of the kept states is δz = S x of the integrated states
        (DYNAMIC_NAMES order; STATE_NAMES order, every state, in a wind that varies in
        space), satisfying the linearised riser constraint.
    input_matrix : ndarray, shape (m, 6)
        E of x' = A x + E w (docs/theory.md §5.1.10): w is a small change of the wind each
        body meets, ordered as :data:`WIND_INPUT_NAMES` (north, east, down at the
        parachute's CG, then at the payload's centre of pressure, in units of C0; t* is
        the time). It is P ∂f/∂W, the exact derivative of the right-hand side with respect
        to those winds (:func:`parastab.wind_jacobian`) read on the kept states as
        ``state_matrix`` is. :func:`parastab.linear_response` integrates the response.
    gauge_states : tuple of str
        The states held fixed against the symmetries (the joint heading, the body spins).
    constraint_states : tuple of str
        The states the riser constraint is solved for.
    residual : float
        max |dz/dt*| at ``state`` over DYNAMIC_NAMES: 0 (to rounding) at a trim, where the
        eigenvalues are those of the motion about it.
    t : float
        The time it was linearised at.
    wind : parastab.wind part or None
        The air it was linearised in.
    """

    system: System
    state: FloatArray
    state_names: tuple[str, ...]
    state_matrix: FloatArray
    roots: ComplexArray
    eigenvectors: ComplexArray
    basis: FloatArray
    input_matrix: FloatArray
    gauge_states: tuple[str, ...]
    constraint_states: tuple[str, ...]
    residual: float
    _rows: list[tuple[float, ...]] = field(repr=False)
    t: float = 0.0
    wind: WindPart | None = None

    @property
    def lambda_p(self) -> float:
        """The largest real part among the roots: > 0 means unstable."""
        return float(np.max(self.roots.real)) if self.roots.size else -math.inf

    @property
    def input_names(self) -> tuple[str, ...]:
        """The columns of ``input_matrix``: :data:`WIND_INPUT_NAMES`."""
        return WIND_INPUT_NAMES

    def damp(self) -> tuple[FloatArray, FloatArray, ComplexArray]:
        """(wn, zeta, poles) as python-control's ``damp``: wn = |λ|, ζ = −Re λ / |λ|."""
        return _damp(self._rows, self.roots)

    @property
    def modes(self) -> pd.DataFrame:
        """One row per root, as :attr:`LinearAnalysis.modes`: root, natural_frequency,
        damping_ratio, period, time_to_half and time_to_double."""
        return _modes_frame(self._rows)

    def __reduce__(self) -> tuple[Any, ...]:
        # A deterministic function of the system (which pickles) and the state.
        return (_linearize_again, (self.system, self.state.tolist(), self.t, self.wind))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Linearization):
            return NotImplemented
        return (
            self.system == other.system
            and np.array_equal(self.state, other.state)
            and self.state_names == other.state_names
            and np.array_equal(self.state_matrix, other.state_matrix)
            and np.array_equal(self.roots, other.roots)
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"Linearization(lambda_p={self.lambda_p:+.6g}, {len(self.state_names)} states, "
            f"residual={self.residual:.3g})"
        )


def linearize(
    system: System, y: ArrayLike, *, t: float = 0.0, wind: WindPart | None = None
) -> Linearization:
    """The state-space matrix of ``system`` at the state ``y``, from the exact Jacobian,
    reduced to the states the motion depends on.

    The position, the constraint invariants and the symmetry directions (the joint
    heading, each body's spin about its axis) are removed as the module docstring of
    ``parastab.linearization`` describes; what is left is the operator the Jacobian
    induces on the rest, in named states. At a trim (:func:`parastab.trim`) its
    eigenvalues are the roots of the motion about it.

    Parameters
    ----------
    system : System
        The system.
    y : array_like, shape (len(STATE_NAMES),)
        The state, ordered as ``STATE_NAMES``; the position does not matter, unless the
        wind varies with altitude.
    t : float, default 0
        The time t*, for a gust triggered by time.
    wind : parastab.wind part, optional
        The air, as :func:`parastab.simulate` takes it (SI parts for a
        ``System.from_physical``, dimensionless otherwise). In a uniform wind the joint
        heading's symmetry moves the velocities over the ground with it (see
        ``_generators``), and at the relative trim (:func:`parastab.trim` with the same
        wind) the roots are the calm ones. In a wind that varies with altitude the position
        feeds back: the Jacobian is over every state, x and y are symmetries (no part
        depends on them) and z is kept, as ``state_names`` shows; the roots describe the
        motion frozen at that instant, since the bodies descend through the field.

    Returns
    -------
    Linearization

    Raises
    ------
    ParameterError
        If ``system`` is not a System, or ``y`` has the wrong shape or is not finite, or
        the model is not finite there.

    Examples
    --------
    At steady vertical descent it gives Eq. 29's roots, twice, and the axial root −G15
    (Eq. 34 for the sample with C_Nα1 = 1):

    >>> import numpy as np, parastab as ps
    >>> s = ps.paper_sample(CNa1=1.0)
    >>> lin = ps.linearize(s, ps.reference_state(s))
    >>> len(lin.state_names), lin.gauge_states, lin.constraint_states
    (15, ('psi1', 'psi2', 'psi3'), ('q2', 'p2', 'w3'))
    >>> eq29 = ps.linear_analysis(s)
    >>> expected = np.concatenate([eq29.roots, eq29.roots, [eq29.axial_root]])
    >>> bool(max(np.min(np.abs(lin.roots - z)) / abs(z) for z in expected) < 1e-10)
    True
    >>> [round(float(z.imag), 3) for z in lin.roots[::4]]
    [1.743, 0.208, 0.059, 0.0]
    >>> pitch = [lin.state_names.index(n) for n in ps.LINEAR_STATE_NAMES]
    >>> bool(np.allclose(lin.state_matrix[np.ix_(pitch, pitch)], eq29.state_matrix))
    True

    A north wind at the payload's centre of pressure drives Eq. 29's u3' and q3' with G5
    and G9 (``input_matrix``, docs/theory.md §5.1.10):

    >>> E = lin.input_matrix[pitch, lin.input_names.index("Wx3")]
    >>> bool(np.allclose(E, [0, 0, 0, eq29.G[4], 0, eq29.G[8], 0]))
    True
    """
    system = _system(system)
    t = check_finite("t", t)
    core = _core_for(system, wind)
    state = _run_state(system, core, y, "y", t, finite=True)
    full = core.wind_varies_in_space
    every = system.state_names
    # A body without a lag carries its two lag states unused (docs/theory.md §5.2): they
    # are no part of the motion, so they are left out with the position's outputs.
    unused = {
        f"a{j}{c}"
        for j, tau in (("1", system.tau1), ("3", system.tau3))
        if tau == 0.0
        for c in "xy"
    }
    names = tuple(n for n in every if n not in unused and (full or n not in POSITION_NAMES))
    rows = [every.index(n) for n in names]
    jac = np.asarray(_core.jacobian(core, state, t, full))
    if len(every) != layout.N_STATES:  # the lagged model's, over every state
        jac = jac[np.ix_(rows, rows)]
    if not np.all(np.isfinite(jac)):
        raise ParameterError(
            f"y = {_short(state.tolist())} is out of range: the model is not finite there"
        )
    dy, _ = _core.rhs(core, state, t)
    red = _reduction(system, state, names, _winds_at(core, system, state, t))
    a = red.reader @ jac @ red.basis
    # The wind moves only the loads (docs/theory.md §5.1.10); its derivative's rows are read
    # on the kept states by the same P as the Jacobian's.
    dwind = np.asarray(_core.wind_jacobian(core, state, t))[rows]
    if not np.all(np.isfinite(dwind)):
        raise ParameterError(
            f"y = {_short(state.tolist())} is out of range: the model is not finite there"
        )
    values, vectors = np.linalg.eig(a)
    # A root within rounding of the real axis is real, as the core's roots are (the
    # double real root of the two planes comes out of eig as a pair ± 1e-17i).
    values = np.where(np.abs(values.imag) <= _REAL_TOL * np.abs(values), values.real, values)
    roots = _sort_roots(values)
    order = _match(values, roots)
    kept = tuple(names[i] for i in red.kept)
    return Linearization(
        system=system,
        state=_readonly(state),
        state_names=kept,
        state_matrix=_readonly(a),
        roots=_readonly(roots),
        eigenvectors=_readonly(np.asarray(vectors, dtype=np.complex128)[:, order]),
        basis=_readonly(red.basis),
        input_matrix=_readonly(red.reader @ dwind),
        gauge_states=tuple(names[i] for i in red.gauge),
        constraint_states=tuple(names[i] for i in red.solved),
        residual=float(
            np.max(
                np.abs(np.asarray(dy)[[every.index(n) for n in names if n not in POSITION_NAMES]])
            )
        ),
        _rows=[tuple(r) for r in _mode_rows(roots)],
        t=t,
        wind=wind,
    )


def _linearize_again(system: System, state: Any, t: float, wind: WindPart | None) -> Linearization:
    return linearize(system, state, t=t, wind=wind)


def _match(values: ComplexArray, roots: ComplexArray) -> list[int]:
    """The permutation of ``values`` that gives ``roots`` (the same numbers, sorted)."""
    left = list(range(values.size))
    order = []
    for z in roots:
        k = min(left, key=lambda i: abs(values[i] - z))
        left.remove(k)
        order.append(k)
    return order
