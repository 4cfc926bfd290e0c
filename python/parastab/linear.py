"""Linear stability about steady vertical descent (Eqs. 26–35), computed in Rust.

``parastab.reference.linear`` is the pure-Python twin the tests check this against.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _attitude, _core, _layout, _sample
from ._errors import (
    ParameterError,
    SimulationError,
    check_bool,
    check_choice,
    check_finite,
    check_int,
    check_real_array,
)
from .model import STATE_NAMES, _core_for, _finite_model, _run_state, _system
from .system import I1Convention, LagForm, System

if TYPE_CHECKING:
    import pandas as pd

    from .wind import WindPart

__all__ = [
    "LINEAR_STATE_NAMES",
    "DelayAnalysis",
    "GeneralSolution",
    "LinearAnalysis",
    "ModeTerm",
    "delay_analysis",
    "jacobian",
    "lambda_p",
    "linear_analysis",
    "polynomial_roots",
    "roots_batch",
]

#: The states of the pitch-plane equations (Eq. 29), in the order of ``state_matrix``.
LINEAR_STATE_NAMES: tuple[str, ...] = ("u1", "th1", "q1", "u3", "th3", "q3", "th2")

#: The largest thread pool a sweep may ask for.
MAX_THREADS = 256

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


def _readonly(a: Any) -> Any:
    arr = np.asarray(a)
    arr.setflags(write=False)
    return arr


def _x0(x0: ArrayLike, names: tuple[str, ...] = LINEAR_STATE_NAMES) -> list[float]:
    arr = check_real_array("x0", x0)
    shapes = {(len(LINEAR_STATE_NAMES),), (len(names),)}
    if arr.shape not in shapes:
        allowed = " or ".join(str(s) for s in sorted(shapes))
        raise ParameterError(
            f"x0 has shape {arr.shape}; it must have shape {allowed}, ordered as {names}"
        )
    return [float(v) for v in arr]


def _times(t: ArrayLike) -> list[float]:
    arr = np.atleast_1d(check_real_array("t", t))
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise ParameterError("t must be a 1-D array of finite times")
    return [float(v) for v in arr]


def _finite_response(
    x: Any, t: list[float], x0: list[float], names: tuple[str, ...] = LINEAR_STATE_NAMES
) -> FloatArray:
    """``x`` (n, len(t)), or a ParameterError if it overflowed double precision."""
    out: FloatArray = np.asarray(x)
    bad = np.argwhere(~np.isfinite(out))
    if bad.size:
        i, j = (int(v) for v in bad[0])
        raise ParameterError(
            f"the linear response at t[{j}] = {t[j]!r} from x0 = {x0!r} is "
            f"{float(out[i, j])!r} in {names[i]}, past double precision; "
            "t or x0 is out of range: use a shorter time or a smaller initial state"
        )
    return out


#: One row of a modes table: Re λ, Im λ, natural frequency, damping ratio, period,
#: time to half and time to double amplitude (the core's ``LinearCore.modes`` rows).
ModeRow = tuple[float, float, float, float, float, float, float]


def _mode_rows(roots: ArrayLike) -> list[ModeRow]:
    """The modes-table rows of ``roots``, by the same formulas as the core's ``Mode::new``
    (so that :class:`parastab.Linearization` and :class:`LinearAnalysis` agree)."""
    rows: list[ModeRow] = []
    for z in np.asarray(roots, dtype=np.complex128):
        sigma, omega = float(z.real), abs(float(z.imag))
        wn = abs(complex(z))
        rows.append(
            (
                sigma,
                float(z.imag),
                wn,
                -sigma / wn if wn > 0.0 else math.nan,
                2.0 * math.pi / omega if omega > 0.0 else math.inf,
                math.log(2.0) / -sigma if sigma < 0.0 else math.inf,
                math.log(2.0) / sigma if sigma > 0.0 else math.inf,
            )
        )
    return rows


def _modes_frame(rows: Sequence[Sequence[float]]) -> pd.DataFrame:
    """The modes table of :attr:`LinearAnalysis.modes` from rows as :func:`_mode_rows`'."""
    import pandas as pd

    columns = ["natural_frequency", "damping_ratio", "period", "time_to_half"]
    frame: pd.DataFrame = pd.DataFrame(
        [tuple(r[2:]) for r in rows], columns=[*columns, "time_to_double"]
    )
    frame.insert(0, "root", [complex(r[0], r[1]) for r in rows])
    return frame


def _damp(
    rows: Sequence[Sequence[float]], roots: ArrayLike
) -> tuple[FloatArray, FloatArray, ComplexArray]:
    """(wn, zeta, poles) of :meth:`LinearAnalysis.damp` from modes-table rows."""
    modes = np.array(rows, dtype=np.float64).reshape(-1, 7)
    return modes[:, 2].copy(), modes[:, 3].copy(), np.array(roots, dtype=np.complex128)


def _sort_roots(roots: ArrayLike) -> ComplexArray:
    """Roots in the order of :attr:`LinearAnalysis.roots` (the core's ``sort_roots``):
    the non-real ones first by decreasing |Im|, then decreasing Re, each +Im root followed
    by its nearest −Im partner; the real ones last, by decreasing Re."""
    z = [complex(w) for w in np.asarray(roots, dtype=np.complex128).ravel()]
    z.sort(key=lambda w: (w.imag == 0.0, -abs(w.imag), -w.real, -w.imag))
    complex_count = sum(1 for w in z if w.imag != 0.0)
    k = 0
    while k + 1 < complex_count:
        if z[k].imag > 0.0:
            target = z[k].conjugate()
            best = k + 1
            for j in range(k + 1, complex_count):
                if z[j].imag < 0.0 and abs(z[j] - target) < abs(z[best] - target):
                    best = j
            z[k + 1], z[best] = z[best], z[k + 1]
        k += 2
    return np.array(z, dtype=np.complex128)


class ModeTerm(NamedTuple):
    """One mode's part of one state, e^{σt}(A cos ωt + B sin ωt) (Eq. 35).

    A real root has ω = 0 and B = 0; A is its coefficient.
    """

    sigma: float
    omega: float
    A: float
    B: float


@dataclass(frozen=True, eq=False)
class GeneralSolution:
    """x(t*) = Σ_k c_k v_k e^{λ_k t*} for one initial state (Eq. 35).

    Attributes
    ----------
    roots : ndarray, shape (n,)
        The roots λ_k, ordered as ``LinearAnalysis.roots`` (n = 7, or 7 + the number of
        lagged bodies).
    amplitudes : ndarray, shape (n, n), complex
        ``amplitudes[i, k]`` = c_k v_k[i], the part of state i carried by root k.
    x0 : ndarray, shape (n,)
        The initial state, lag states included (``LinearAnalysis.state_names``).
    """

    roots: ComplexArray
    amplitudes: ComplexArray
    x0: FloatArray
    _terms: tuple[tuple[ModeTerm, ...], ...]
    _analysis: LinearAnalysis

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuilt from the analysis (which pickles) and the initial state.
        return (_general_solution, (self._analysis, self.x0.tolist()))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GeneralSolution):
            return NotImplemented
        return (
            self._analysis == other._analysis
            and np.array_equal(self.x0, other.x0)
            and np.array_equal(self.roots, other.roots)
            and np.array_equal(self.amplitudes, other.amplitudes)
            and self._terms == other._terms
        )

    __hash__ = None  # type: ignore[assignment]

    def terms(self, state: str | int) -> list[ModeTerm]:
        """The Eq. 35 terms of ``state`` (a name of ``LinearAnalysis.state_names`` or an
        index): one per complex pair (its +Im root) and one per real root, in the order of
        ``roots``."""
        names = self._analysis.state_names
        if isinstance(state, str) and state in names:
            index = names.index(state)
        elif (
            isinstance(state, numbers.Integral)
            and not isinstance(state, (bool, np.bool_))
            and 0 <= int(state) < len(names)
        ):
            index = int(state)
        else:
            raise ParameterError(
                f"state = {state!r} is out of range; it must be one of {names} "
                f"or an index in [0, {len(names)})"
            )
        return list(self._terms[index])

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """The modal response at times ``t``, shape (n, len(t))."""
        times, x0 = _times(t), self.x0.tolist()
        names = self._analysis.state_names
        return _finite_response(self._analysis._core.evaluate(x0, times), times, x0, names)

    __call__ = evaluate


class LinearAnalysis:
    """The small-disturbance analysis of one system about steady vertical descent.

    Build it with :func:`linear_analysis`. The members follow api.md: ``G`` (G1..G15),
    ``polynomial`` (8 coefficients, highest power first, monic), ``roots`` (7, conjugate
    pairs adjacent, pairs by decreasing |Im| with +Im first, real roots last by decreasing
    real part), ``lambda_p``, ``state_matrix`` (7×7), ``axial_root`` (−G15, Eq. 30).

    With first-order lags (``system.tau1`` or ``tau3`` > 0, docs/theory.md §5.6) each
    lagged body adds a state, its lagged crossflow ``a1`` (of u1) or ``a3`` (of
    u3 + r4 q3), after the seven of ``LINEAR_STATE_NAMES``: ``state_names`` lists them,
    the polynomial has 8 + n coefficients, and there are 7 + n roots. G is unchanged.

    >>> import parastab as ps
    >>> lin = ps.linear_analysis(ps.paper_sample(CNa1=1.0, tau1=0.6))
    >>> lin.state_names
    ('u1', 'th1', 'q1', 'u3', 'th3', 'q3', 'th2', 'a1')
    >>> len(lin.polynomial), len(lin.roots)
    (9, 8)
    """

    __slots__ = (
        "G",
        "_core",
        "_system",
        "axial_root",
        "lambda_p",
        "polynomial",
        "roots",
        "state_matrix",
        "state_names",
    )

    G: FloatArray
    polynomial: FloatArray
    roots: ComplexArray
    lambda_p: float
    state_matrix: FloatArray
    axial_root: float
    state_names: tuple[str, ...]

    def __init__(self, core: Any, system: System) -> None:
        self._core = core
        self._system = system
        self.G = _readonly(core.g)
        self.polynomial = _readonly(core.polynomial)
        self.roots = _readonly(core.roots)
        self.lambda_p = float(core.lambda_p)
        self.state_matrix = _readonly(core.state_matrix)
        self.axial_root = float(core.axial_root)
        self.state_names = tuple(core.state_names)

    def damp(self) -> tuple[FloatArray, FloatArray, ComplexArray]:
        """(wn, zeta, poles) as python-control's ``damp``: wn = |λ|, ζ = −Re λ / |λ|.

        A root exactly at 0 has ζ = −1 (python-control gives nan): the limit of a real root
        from the right, since it does not decay."""
        return _damp(self._core.modes(), self.roots)

    @property
    def modes(self) -> pd.DataFrame:
        """One row per root: root, natural_frequency, damping_ratio (−1 at λ = 0, as in
        :meth:`damp`), period (2π/|Im λ|,
        inf for a real root), time_to_half and time_to_double (ln 2/|Re λ|, inf where the
        amplitude never halves or doubles)."""
        return _modes_frame(self._core.modes())

    def general_solution(self, x0: ArrayLike) -> GeneralSolution:
        """The coefficients of Eq. 35 for the initial state ``x0`` (LINEAR_STATE_NAMES).

        With lags ``x0`` may also give the lag states (``state_names``); with the seven
        alone each lag state starts at its input (a1 = u1, a3 = u3 + r4 q3), the lag's
        past being the present."""
        x = _x0(x0, self.state_names)
        amplitudes, terms, full = self._core.general_solution(x)
        if not np.all(np.isfinite(amplitudes)):
            raise ParameterError(
                f"x0 = {x!r} is out of range: its modal amplitudes overflow double "
                "precision; use a smaller initial state"
            )
        return GeneralSolution(
            roots=self.roots,
            amplitudes=_readonly(amplitudes),
            x0=_readonly(np.array(full)),
            _terms=tuple(tuple(ModeTerm(*term) for term in state) for state in terms),
            _analysis=self,
        )

    def response(self, t: ArrayLike, x0: ArrayLike) -> FloatArray:
        """The linear response from ``x0`` at times ``t``, shape (n, len(t)), by the matrix
        exponential (so it holds for defective matrices too); n and ``x0`` as in
        :meth:`general_solution`."""
        times, x = _times(t), _x0(x0, self.state_names)
        return _finite_response(self._core.response(times, x), times, x, self.state_names)

    @property
    def system(self) -> System:
        """The system analysed."""
        return self._system

    def __reduce__(self) -> tuple[Any, ...]:
        # The analysis is a deterministic function of the system, which pickles.
        return (linear_analysis, (self._system,))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LinearAnalysis):
            return NotImplemented
        return self._system == other._system and all(
            np.array_equal(getattr(self, k), getattr(other, k))
            for k in ("G", "polynomial", "roots", "lambda_p", "state_matrix", "axial_root")
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"LinearAnalysis(lambda_p={self.lambda_p:+.6g}, roots={np.round(self.roots, 6)})"


def _general_solution(analysis: LinearAnalysis, x0: list[float]) -> GeneralSolution:
    return analysis.general_solution(x0)


def linear_analysis(system: System) -> LinearAnalysis:
    """The linear stability analysis of ``system`` about steady vertical descent.

    Uses the slopes C_Nα and the values C_T at α = 0 of the system's coefficient models,
    and the system's first-order lags (``tau1``, ``tau3``; docs/theory.md §5.6) if it has
    any. A delay (``lag="delay"``) has no finite polynomial or state matrix: it is a
    ParameterError here, and :func:`delay_analysis` gives its roots and λp.
    """
    system = _system(system)
    if system.inputs.get("equilibrium", True) is False:
        raise ParameterError(
            "system was built with equilibrium = False: steady vertical descent is not an "
            "equilibrium of it, so the linear analysis about it does not apply"
        )
    try:
        core = _core.linear_analysis(system._lagged)
    except SimulationError as exc:
        raise _out_of_range(system, exc) from None
    return LinearAnalysis(core, system)


def _out_of_range(system: System, exc: SimulationError) -> ParameterError:
    """Finite inputs whose G coefficients or polynomial leave double precision's range:
    the inputs are out of range for the analysis, not a failure of it."""
    symbols = ", ".join(f"{k} = {v!r}" for k, v in system.symbols.items())
    return ParameterError(
        f"system is out of range for the linear analysis ({symbols}, Fr = {system.Fr!r}): "
        f"{exc}; its coefficients are too large or too small for double precision"
    )


@dataclass(frozen=True, eq=False)
class DelayAnalysis:
    """The linear analysis with pure delays a_j(t) = χ_j(t − τ_j) (docs/theory.md §5.6).

    The characteristic function is a quasi-polynomial with infinitely many roots; these are
    the ones nearest the imaginary axis, found by Newton's method from the first-order and
    Padé(2,2) roots. λp is certified by the argument principle: ``zeros_in_box`` zeros of
    the characteristic function lie in the box Re λ ∈ ``box_re``, |Im λ| ≤ ``box_im``, which
    holds every zero with Re λ ≥ ``box_re[0]``, and exactly that many of ``roots`` are in it.

    Attributes
    ----------
    G : ndarray, shape (15,)
        G1..G15, as without the delay.
    roots : ndarray of complex
        The roots found, by decreasing real part, conjugate pairs adjacent (+Im first).
    lambda_p : float
        The largest real part of all the roots.
    box_re : (float, float)
        The certificate box's real extent: its left edge lies just left of λp.
    box_im : float
        The box's half-height.
    zeros_in_box : int
        The argument principle's count of zeros in the box.

    >>> import parastab as ps
    >>> d = ps.delay_analysis(ps.paper_sample(CNa1=1.0, tau1=0.6, lag="delay"))
    >>> d.zeros_in_box == int(sum(d.roots.real > d.box_re[0]))
    True
    """

    G: FloatArray
    roots: ComplexArray
    lambda_p: float
    box_re: tuple[float, float]
    box_im: float
    zeros_in_box: int
    system: System

    @property
    def modes(self) -> pd.DataFrame:
        """One row per root found, as :attr:`LinearAnalysis.modes`."""
        return _modes_frame(_mode_rows(self.roots))

    def damp(self) -> tuple[FloatArray, FloatArray, ComplexArray]:
        """(wn, zeta, poles) of the roots found, as :meth:`LinearAnalysis.damp`."""
        return _damp(_mode_rows(self.roots), self.roots)


#: What the core's message says when the argument principle's count disagrees (the
#: error ``LinearError::DelayUncertified``).
_UNCERTIFIED = "λp is not certified"


def delay_analysis(system: System) -> DelayAnalysis:
    """The roots nearest the imaginary axis and λp of ``system`` with pure delays of its
    ``tau1`` and ``tau3`` (in t*), whatever its ``lag``: see :class:`DelayAnalysis`.

    Raises
    ------
    ParameterError
        For a system out of range, as :func:`linear_analysis`.
    SimulationError
        If the argument principle's count disagrees with the roots found (a root was
        missed), so that λp is not certified.
    """
    system = _system(system)
    core = system._lagged
    if system.lag != "delay":
        core = core.with_lag(system.tau1, system.tau3, "delay")
    try:
        g, roots, lp, box_re, box_im, zeros = _core.delay_analysis(core)
    except SimulationError as exc:
        if _UNCERTIFIED in str(exc):
            raise
        # The seeds' polynomial roots failed: out of range, as for linear_analysis.
        raise _out_of_range(system, exc) from None
    return DelayAnalysis(
        G=_readonly(g),
        roots=_readonly(roots),
        lambda_p=float(lp),
        box_re=(float(box_re[0]), float(box_re[1])),
        box_im=float(box_im),
        zeros_in_box=int(zeros),
        system=system,
    )


def jacobian(
    system: System,
    y: ArrayLike,
    *,
    t: float = 0.0,
    wind: WindPart | None = None,
    full: bool | None = None,
    attitude: str = "euler",
) -> FloatArray:
    """The exact Jacobian ∂(dy/dt*)/∂y at time ``t`` and state ``y``.

    Computed with dual numbers through the right-hand side itself, so it is exact to
    rounding at any state, not only at steady descent.

    In still air, a uniform wind or a gust triggered by time, the motion does not depend on
    the position, and the Jacobian is over the other states (``DYNAMIC_NAMES`` of
    ``parastab.linearization``), a square array over them. In a wind that varies with
    altitude (a profile, a sounding, a gust triggered by altitude) each body's load depends
    on where it is, so the position feeds back and the default is the Jacobian over every
    state of ``STATE_NAMES``. ``full=True`` or ``False`` asks for one of the two whatever the
    wind (the smaller is then the derivative with the position held). With first-order lags
    (docs/theory.md §5.2) the states are ``system.state_names``, the lag states last, and
    ``y`` may be Wolf's states alone (``STATE_NAMES``), each lag then settled.

    ``wind`` and ``t`` as in :func:`parastab.rhs` (SI parts for a physical system,
    dimensionless ones otherwise).

    With ``attitude="quaternion"`` (docs/theory.md §5.3) it is the Jacobian in the tangent
    space of the quaternion model, valid at any attitude, past 90° too: the Euler layout
    with each body's (ψ, θ, φ) replaced by its small rotation (δz, δy, δx) in body axes,
    δq = ½ q ⊗ (0, δθ), the quaternion model's exact Jacobian projected by
    δθ = 2 vec(q̄ ⊗ δq). At zero attitude it is the Euler Jacobian; at any equilibrium it
    has the Euler Jacobian's eigenvalues. ``y`` is in the Euler layout, with any angles.

    >>> import parastab as ps
    >>> s = ps.paper_sample()
    >>> y = ps.reference_state(s)
    >>> n = len(ps.STATE_NAMES)
    >>> ps.jacobian(s, y).shape == (n - 3, n - 3)  # without the position
    True
    >>> shear = ps.wind.PowerLaw(0.1, h_ref=10.0, exponent=1 / 7)
    >>> y[ps.STATE_NAMES.index("z")] = -50.0  # 50 L up
    >>> ps.jacobian(s, y, wind=shear).shape == (n, n)
    True
    """
    form = _attitude.check_attitude(attitude)
    chosen = _system(system)
    core = _core_for(chosen, wind)
    t = check_finite("t", t)
    state = _run_state(chosen, core, y, "y", t)
    whole = core.wind_varies_in_space if full is None else check_bool("full", full)
    if form == "quaternion":
        quat = _attitude.quaternion_names(chosen.state_names)
        yq = np.ascontiguousarray(_attitude.to_quaternion(state, chosen.state_names))
        ambient = _core.jacobian(core.with_attitude("quaternion"), yq, t, True)
        e, p = _attitude.tangent_maps(yq, quat)
        tangent: FloatArray = p @ ambient @ e
        if not whole:
            keep = [i for i in range(len(chosen.state_names)) if i not in _layout.POSITION]
            tangent = tangent[np.ix_(keep, keep)]
        if not np.all(np.isfinite(tangent)):
            _finite_model(chosen, state, t, wind)
        return tangent
    out: FloatArray = _core.jacobian(core, state, t, whole)
    if len(chosen.state_names) != len(STATE_NAMES) and not whole:
        # The lagged model's Jacobian is over all its states; drop the position's.
        keep = [i for i in range(len(chosen.state_names)) if i not in _layout.POSITION]
        out = out[np.ix_(keep, keep)]
    if not np.all(np.isfinite(out)):
        # Where the model itself is not finite, y is out of range: rhs names it.
        _finite_model(chosen, state, t, wind)
    return out


_SYMBOLS: tuple[str, ...] = tuple(_core.SWEEP_SYMBOLS)


def _sweep_columns(arrays: dict[str, ArrayLike]) -> tuple[list[FloatArray], bool, tuple[int, ...]]:
    """The sweep columns (the paper symbols, tau1 and tau3, then Fr or Fr_ratio), flattened:
    length n, or length 1 for a constant."""
    unknown = sorted(set(arrays) - {*_SYMBOLS, "Fr", "Fr_ratio"})
    if unknown:
        raise ParameterError(
            f"unknown paper symbol(s) {unknown}; accepted: {[*_SYMBOLS, 'Fr', 'Fr_ratio']}"
        )
    if "Fr" in arrays and "Fr_ratio" in arrays:
        raise ParameterError("give at most one of Fr and Fr_ratio")
    froude_key = "Fr_ratio" if "Fr_ratio" in arrays else "Fr"
    values: dict[str, FloatArray] = {
        name: np.asarray(v, dtype=np.float64) for name, v in _sample.PAPER_SAMPLE_RATIOS.items()
    }
    values[froude_key] = np.asarray(_sample.PAPER_SAMPLE_FR)  # replaced below when given
    for name in ("tau1", "tau3"):
        values[name] = np.asarray(0.0)  # no lag unless given
    for name, value in arrays.items():
        arr = check_real_array(name, value)
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            index = [int(i) for i in np.unravel_index(bad[0], arr.shape)]
            raise ParameterError(
                f"{name}{index} = {float(arr.flat[bad[0]])!r} is not finite; "
                "every value must be a finite real number"
            )
        if name in ("tau1", "tau3") and np.any(arr < 0.0):
            bad_tau = int(np.flatnonzero(arr.reshape(-1) < 0.0)[0])
            index = [int(i) for i in np.unravel_index(bad_tau, arr.shape)]
            raise ParameterError(
                f"{name}{index} = {float(arr.flat[bad_tau])!r} is out of range; it must be >= 0 "
                "(a time lag in t*)"
            )
        values[name] = arr
    names = [*_SYMBOLS, froude_key]
    try:
        shape = np.broadcast_shapes(*(values[n].shape for n in names))
    except ValueError:
        shapes = {n: np.shape(arrays[n]) for n in arrays}
        raise ParameterError(f"the arrays do not broadcast together: shapes {shapes}") from None
    # Constants travel as one value; only the varying columns are materialised.
    columns = [
        values[n].reshape(1)
        if values[n].size == 1
        else np.ascontiguousarray(np.broadcast_to(values[n], shape).reshape(-1))
        for n in names
    ]
    return columns, froude_key == "Fr_ratio", shape


def lambda_p(
    *,
    n_threads: int | None = None,
    i1_convention: I1Convention = "paper",
    lag: LagForm = "first_order",
    **arrays: ArrayLike,
) -> FloatArray:
    """λp, the most positive real part of the roots, over a sweep of paper symbols.

    Parameters
    ----------
    n_threads : int, optional
        Threads of the local pool; default all cores. Results do not depend on it.
    i1_convention : {"paper", "consistent"}, default "paper"
        The form of i1, as in :func:`parastab.paper_sample`.
    lag : {"first_order", "delay"}, default "first_order"
        The form of the lags tau1 and tau3; with "delay" each point's λp is certified as
        :func:`delay_analysis`'s (about a millisecond a point).
    **arrays : array_like
        Paper symbols (CNa1, CT1, rA, Bm, Bi, r1g, rD1, r21, CI1, CNa3, CT3, r4T, r3T, rD3,
        CI3), Fr or Fr_ratio, and the lags tau1 and tau3 (in t*, >= 0; docs/theory.md
        §5.6), as arrays that broadcast together. The others take the paper sample's values
        (Eqs. 32–33, Fr = 19.7, no lag).

    Returns
    -------
    ndarray
        λp, of the broadcast shape: over 7 roots where τ1 = τ3 = 0, over 7 + n with n
        lagged bodies.

    Examples
    --------
    >>> import numpy as np, parastab as ps
    >>> lp = ps.lambda_p(CNa1=np.linspace(0.1, 1.0, 10), r1g=[[0.02], [0.05]])
    >>> lp.shape
    (2, 10)
    >>> ps.lambda_p(CNa1=1.0, tau1=[0.0, 0.6]).shape
    (2,)
    """
    columns, is_ratio, shape = _sweep_columns(arrays)
    if 0 in shape:
        return np.empty(shape)
    out = _out_of_range_named(
        _core.lambda_p_batch,
        arrays,
        columns,
        is_ratio,
        _check_convention(i1_convention),
        _threads(n_threads),
        check_choice("lag", lag, ("first_order", "delay")),
    )
    return out.reshape(shape)


def roots_batch(
    *, n_threads: int | None = None, i1_convention: I1Convention = "paper", **arrays: ArrayLike
) -> ComplexArray:
    """The 7 sorted roots over a sweep of paper symbols, shape (..., 7); see :func:`lambda_p`.

    Without lags: tau1 and tau3 must be 0 here (a lagged point has 7 + n roots; see
    :func:`linear_analysis`)."""
    columns, is_ratio, shape = _sweep_columns(arrays)
    if 0 in shape:
        return np.empty((*shape, 7), dtype=np.complex128)
    out = _out_of_range_named(
        _core.roots_batch,
        arrays,
        columns,
        is_ratio,
        _check_convention(i1_convention),
        _threads(n_threads),
    )
    return out.reshape((*shape, 7))


def _out_of_range_named(
    sweep: Any, arrays: dict[str, ArrayLike], columns: list[FloatArray], is_ratio: bool, *args: Any
) -> NDArray[Any]:
    """Run a Rust sweep; a point whose polynomial leaves double precision's range (its
    roots do not converge) is an input out of range, as in :func:`linear_analysis`: a
    ParameterError naming the swept values at that point, not a SimulationError."""
    try:
        return np.asarray(sweep(columns, is_ratio, *args))
    except SimulationError as exc:
        found = re.match(r"point (\d+)", str(exc))
        if found is None or "not certified" in str(exc):
            raise  # a delayed λp the argument principle could not certify: no input error
        k = int(found.group(1))
        names = [*_SYMBOLS, "Fr_ratio" if is_ratio else "Fr"]
        at = {n: float(c[0] if c.size == 1 else c[k]) for n, c in zip(names, columns, strict=True)}
        swept = ", ".join(f"{n} = {at[n]!r}" for n in arrays)
        raise ParameterError(
            f"the sweep's {swept} (point {k} of the flattened sweep) is out of range for the "
            f"linear analysis: {str(exc)[found.end() :].lstrip(': ')}; its coefficients are "
            "too large or too small for double precision"
        ) from None


def polynomial_roots(coefficients: ArrayLike, *, n_threads: int | None = None) -> ComplexArray:
    """The 7 roots of each real degree-7 polynomial, shape (..., 7).

    The same solver as :attr:`LinearAnalysis.roots` (Aberth's iteration, then exact
    conjugate symmetry and a compensated-Horner Newton polish), for characteristic
    polynomials of your own.

    Parameters
    ----------
    coefficients : array_like, shape (..., 8)
        Coefficients, highest power first, as :attr:`LinearAnalysis.polynomial`. The
        leading one must be nonzero; zero trailing ones give exact zero roots.
    n_threads : int, optional
        Threads of the local pool; default all cores. Results do not depend on it.

    Returns
    -------
    ndarray of complex, shape (..., 7)
        Each polynomial's roots, sorted as :attr:`LinearAnalysis.roots`: conjugate pairs
        adjacent (+Im first) by decreasing |Im|, then real roots by decreasing real part.
        Every root z is checked after the fact: its relative backward error
        |p(z)| / Σ |a_k| |z|^k is at most 2^-40 ≈ 9.1e-13, however widely the
        coefficients are graded; otherwise the call raises.

    Raises
    ------
    ParameterError
        For a shape other than (..., 8), a coefficient that is not finite, a zero
        leading coefficient, or a polynomial for which no method (Aberth's iteration,
        scaled evaluation, the companion matrix) finds roots within that bound (a ratio
        a_k/a_0 past the range of double precision, for one), naming the polynomial.
    """
    # No copy of an array that is already float64 and contiguous.
    a = np.atleast_1d(check_real_array("coefficients", coefficients))
    if a.shape[-1] != 8:
        raise ParameterError(f"coefficients has shape {a.shape}; it must be (..., 8)")
    shape = a.shape[:-1]
    flat = np.ascontiguousarray(a.reshape(-1, 8))
    out = _core.polynomial_roots(flat, _threads(n_threads))
    return out.reshape((*shape, 7))


def _check_convention(value: object) -> str:
    return check_choice("i1_convention", value, ("paper", "consistent"))


def _threads(n_threads: object) -> int | None:
    if n_threads is None:
        return None
    return check_int("n_threads", n_threads, minimum=1, maximum=MAX_THREADS)
