"""Linear stability of steady vertical descent, in pure Python (Eqs. 29–31, 35).

The analysis is in docs/theory.md §2.1–2.5.

The pitch-plane disturbance equations (Eq. 29) are written in first-order form for
x = (u1, θ1, q1, u3, θ3, q3, θ2); the yaw plane gives the same polynomial and the axial set
(Eq. 30) has the single root −G15. Times are dimensionless, t* = C0 t / L.

Two routes are kept apart on purpose, so that each checks the other:

- the characteristic polynomial, by cofactor expansion of the 5×5 polynomial matrix of
  Eq. 29 (the oracle for the Rust core's Faddeev–LeVerrier);
- the roots, from the eigenvalues of the 7×7 state matrix.

Likewise, the modal solution (eigenvectors) and the time response (matrix exponential) are
computed independently.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import TYPE_CHECKING, Any, Final, NamedTuple, Protocol, TypeVar

import numpy as np
import scipy.linalg
from numpy.polynomial import Polynomial
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError, check_finite

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "LINEAR_STATE_NAMES",
    "GeneralSolution",
    "LaggedReference",
    "LinearAnalysis",
    "ModeTerm",
    "characteristic_polynomial",
    "delay_characteristic",
    "g_coefficients",
    "lagged_analysis",
    "lagged_state_matrix",
    "linear_analysis",
    "pade_state_matrix",
    "sort_roots",
    "state_matrix",
]

LINEAR_STATE_NAMES: Final = ("u1", "th1", "q1", "u3", "th3", "q3", "th2")
"""The states of the pitch-plane linear system, in the order of the state matrix."""

_N: Final = len(LINEAR_STATE_NAMES)
_N_G: Final = 15
#: |Im λ| ≤ this · max(1, |λ|) counts as a real root.
_REAL_TOL: Final = 1e-12
#: Partners further apart than this (relative) are not a conjugate pair.
_PAIR_TOL: Final = 1e-6
#: Above this eigenvector condition number the modal form is numerically meaningless.
_MAX_COND: Final = 1e10
#: Times per batched expm call, to bound memory.
_EXPM_CHUNK: Final = 2048

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


class _AeroLike(Protocol):
    @property
    def cn_alpha0(self) -> float: ...

    @property
    def ct0(self) -> float: ...


class _SystemLike(Protocol):
    @property
    def dimensionless(self) -> Mapping[str, float]: ...

    @property
    def aero_parachute(self) -> _AeroLike: ...

    @property
    def aero_payload(self) -> _AeroLike: ...


_Arr = TypeVar("_Arr", bound=NDArray[Any])


def _readonly(a: _Arr) -> _Arr:
    a.setflags(write=False)
    return a


def _real_array(name: str, value: object, expected: str) -> FloatArray:
    """``value`` as a finite float array (any shape), or ParameterError naming ``name``."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # e.g. ragged nested lists
        raise ParameterError(f"{name} must be {expected}, got {value!r}") from None
    if arr.dtype.kind == "O":  # e.g. Fractions; anything non-numeric fails below
        with contextlib.suppress(TypeError, ValueError):
            arr = arr.astype(np.float64)
    # Complex, bool and strings are refused rather than silently cast.
    if arr.dtype.kind not in "iuf":
        raise ParameterError(f"{name} must be {expected}, got {value!r}")
    out = arr.astype(np.float64)
    if not np.all(np.isfinite(out)):
        raise ParameterError(f"{name} = {out.tolist()!r} is not finite; it must be {expected}")
    return out


# Masses, inertias, lengths and the area ratio: every G divides by some of them.
_POSITIVE_KEYS: Final = ("k1", "i1", "k3", "i3", "r1", "r2", "r3", "rA")
_FINITE_KEYS: Final = ("r4", "r1g", "CT0")


def g_coefficients(system: _SystemLike) -> FloatArray:
    """The dimensionless groups G1..G15 of Eq. 31 (docs/theory.md §2.2).

    Parameters
    ----------
    system : System-like
        Anything with ``dimensionless`` (a mapping with the keys k1 i1 k3 i3 r1 r2 r3 r4 rA
        r1g CT0), ``aero_parachute`` and ``aero_payload`` (each with ``cn_alpha0`` and
        ``ct0``), such as ``parastab.System`` or a ``ReferenceSystem``.

    Returns
    -------
    numpy.ndarray
        Shape (15,), read-only; element 0 is G1.

    Raises
    ------
    ParameterError
        If a needed value is missing or not finite, or a divisor (k1 i1 k3 i3 r1 r2 r3 rA)
        is not positive.
    """
    d = system.dimensionless
    v: dict[str, float] = {}
    for key in _POSITIVE_KEYS + _FINITE_KEYS:
        if key not in d:
            raise ParameterError(f"system.dimensionless has no {key!r}; it needs {key!r}")
        v[key] = check_finite(f"dimensionless[{key!r}]", d[key])
    for key in _POSITIVE_KEYS:
        if not v[key] > 0.0:
            raise ParameterError(
                f"dimensionless[{key!r}] = {v[key]!r} is out of range; it must be > 0"
            )
    cn1 = check_finite("aero_parachute.cn_alpha0", system.aero_parachute.cn_alpha0)
    ct1 = check_finite("aero_parachute.ct0", system.aero_parachute.ct0)
    cn3 = check_finite("aero_payload.cn_alpha0", system.aero_payload.cn_alpha0)
    ct3 = check_finite("aero_payload.ct0", system.aero_payload.ct0)
    k1, i1, k3, i3 = v["k1"], v["i1"], v["k3"], v["i3"]
    r1, r2, r3, r4, ra = v["r1"], v["r2"], v["r3"], v["r4"], v["rA"]
    ct0 = v["CT0"]
    # T is the reference riser force f0 (docs/theory.md §1.10).
    t = ct1 - v["r1g"] * ct0
    g = np.array(
        [
            cn1 / (k1 * r1),
            ct1 / (k1 * r1),
            t / (k1 * r1),
            t / (i1 * r1**2),
            cn3 / (k3 * r3),
            1.0 + cn3 * r4 / (k3 * r3),
            ct3 / (k3 * r3),
            t / (k3 * r3 * ra),
            cn3 * r4 / (i3 * r3**3),
            cn3 * r4**2 / (i3 * r3**3),
            t / (i3 * r3**2 * ra),
            1.0 / r2,
            r1 / r2,
            r3 / r2,
            2.0 * ct0 / (k1 * r1 + k3 * r3 * ra),
        ],
        dtype=np.float64,
    )
    return _readonly(g)


def _check_g(G: ArrayLike) -> tuple[float, ...]:
    g = _real_array("G", G, "15 finite real numbers, G1..G15")
    if g.shape != (_N_G,):
        raise ParameterError(f"G must have shape (15,), G1..G15; got shape {g.shape}")
    return tuple(float(x) for x in g)


def state_matrix(G: ArrayLike) -> FloatArray:
    """The 7×7 matrix A of x' = A x, the first-order form of Eq. 29 (docs/theory.md §2.3).

    Parameters
    ----------
    G : array_like
        G1..G15, as from `g_coefficients`.

    Returns
    -------
    numpy.ndarray
        Shape (7, 7), rows and columns ordered as `LINEAR_STATE_NAMES`.
    """
    g1, g2, g3, g4, g5, g6, g7, g8, g9, g10, g11, g12, g13, g14, _ = _check_g(G)
    a = np.array(
        [
            # columns: u1, th1, q1, u3, th3, q3, th2
            [-g1, -g2, -1.0, 0.0, 0.0, 0.0, g3],
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, -g4, 0.0, 0.0, 0.0, 0.0, g4],
            [0.0, 0.0, 0.0, -g5, -g7, -g6, -g8],
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, -g9, -g11, -g10, g11],
            [-g12, -g12, -g13, g12, g12, -g14, 0.0],
        ],
        dtype=np.float64,
    )
    return a


def _determinant(m: Sequence[Sequence[Polynomial]]) -> Polynomial:
    """Cofactor expansion along the top row, memoised on the remaining columns."""
    n = len(m)

    @cache
    def minor(cols: tuple[int, ...]) -> Polynomial:
        if not cols:
            return Polynomial([1.0])
        row = m[n - len(cols)]
        total = Polynomial([0.0])
        for j, c in enumerate(cols):
            if not np.any(row[c].coef):
                continue
            term = row[c] * minor(cols[:j] + cols[j + 1 :])
            total = total + term if j % 2 == 0 else total - term
        return total

    return minor(tuple(range(n)))


def characteristic_polynomial(G: ArrayLike) -> FloatArray:
    """The characteristic polynomial of Eq. 29, by expanding its determinant.

    The 5×5 matrix of polynomials in λ (the operator D* replaced by λ, unknowns u1, θ1, u3,
    θ3, θ2) is expanded by cofactors, multiplying and adding coefficient arrays. No roots or
    eigenvalues are involved, so this is an independent check on `state_matrix`.

    Parameters
    ----------
    G : array_like
        G1..G15, as from `g_coefficients`.

    Returns
    -------
    numpy.ndarray
        The 8 real coefficients of the degree-7 polynomial, highest power first, monic.
    """
    g1, g2, g3, g4, g5, g6, g7, g8, g9, g10, g11, g12, g13, g14, _ = _check_g(G)

    def p(*coef: float) -> Polynomial:  # coefficients lowest power first
        return Polynomial(coef)

    zero = p(0.0)
    m = [
        [p(g1, 1.0), p(g2, 1.0), zero, zero, p(-g3)],
        [zero, p(g4, 0.0, 1.0), zero, zero, p(-g4)],
        [zero, zero, p(g5, 1.0), p(g7, g6), p(g8)],
        [zero, zero, p(g9), p(g11, g10, 1.0), p(-g11)],
        [p(g12), p(g12, g13), p(-g12), p(-g12, g14), p(0.0, 1.0)],
    ]
    coef = np.zeros(_N + 1, dtype=np.float64)
    low_first = np.asarray(_determinant(m).coef, dtype=np.float64)
    coef[: low_first.size] = low_first
    # Only the diagonal reaches λ⁷, with coefficient 1; normalising keeps that explicit.
    monic: FloatArray = coef[::-1] / coef[-1]
    return monic


def _sorted_order(roots: ArrayLike) -> tuple[ComplexArray, NDArray[np.intp]]:
    """Sorted, cleaned roots and the permutation of the input that gives them."""
    try:
        z = np.asarray(roots, dtype=np.complex128)
    except (TypeError, ValueError):
        raise ParameterError(f"roots must be 1-D complex numbers, got {roots!r}") from None
    if z.ndim != 1:
        raise ParameterError(f"roots must be 1-D, got shape {z.shape}")
    if not np.all(np.isfinite(z)):
        raise ParameterError(f"roots = {z.tolist()!r} is not finite")
    is_real = np.abs(z.imag) <= _REAL_TOL * np.maximum(1.0, np.abs(z))
    upper = [int(i) for i in np.flatnonzero(~is_real & (z.imag > 0.0))]
    lower = [int(i) for i in np.flatnonzero(~is_real & (z.imag < 0.0))]
    if len(upper) != len(lower):
        raise ParameterError(
            f"roots are not closed under conjugation: {len(upper)} with Im > 0, "
            f"{len(lower)} with Im < 0"
        )
    # Decreasing Im, then decreasing Re, for a deterministic order.
    upper.sort(key=lambda i: (-z[i].imag, -z[i].real))
    order: list[int] = []
    values: list[complex] = []
    for i in upper:
        j = min(lower, key=lambda k: abs(z[i] - np.conj(z[k])))
        if abs(z[i] - np.conj(z[j])) > _PAIR_TOL * max(1.0, abs(z[i])):
            raise ParameterError(f"roots: {z[i]!r} has no conjugate partner (nearest {z[j]!r})")
        lower.remove(j)
        mean = complex(0.5 * (z[i] + np.conj(z[j])))
        order += [i, j]
        values += [mean, mean.conjugate()]
    reals = sorted((int(i) for i in np.flatnonzero(is_real)), key=lambda i: -z[i].real)
    order += reals
    values += [complex(z[i].real, 0.0) for i in reals]
    return np.array(values, dtype=np.complex128), np.array(order, dtype=np.intp)


def sort_roots(roots: ArrayLike) -> ComplexArray:
    """Order roots as ``LinearAnalysis.roots`` does.

    Conjugate pairs come first and adjacent, by decreasing |Im|, the +Im root first; real
    roots follow, by decreasing real part. A root with |Im| ≤ 1e-12·max(1, |λ|) counts as real
    and is made exactly real; each pair is made an exact conjugate pair (the mean of the two).

    Parameters
    ----------
    roots : array_like
        1-D complex roots of a real polynomial.

    Returns
    -------
    numpy.ndarray
        The sorted roots, complex.

    Raises
    ------
    ParameterError
        If the roots are not finite, or are not closed under conjugation (partners further
        apart than 1e-6 relative).
    """
    return _sorted_order(roots)[0]


def _state_vector(x0: ArrayLike) -> FloatArray:
    x = _real_array("x0", x0, f"7 finite real numbers ordered as {LINEAR_STATE_NAMES}")
    if x.shape != (_N,):
        raise ParameterError(
            f"x0 must have shape (7,), ordered as {LINEAR_STATE_NAMES}; got shape {x.shape}"
        )
    return x


def _times(t: ArrayLike) -> FloatArray:
    s = _real_array("t", t, "finite real times t*, a scalar or 1-D")
    if s.ndim > 1:
        raise ParameterError(f"t must be a scalar or 1-D, got shape {s.shape}")
    return np.atleast_1d(s)


class ModeTerm(NamedTuple):
    """One mode's contribution to one state, e^{σt}(A cos ωt + B sin ωt) (Eq. 35).

    A real root has ω = 0 and B = 0, and A is its real coefficient.
    """

    sigma: float
    """Real part of the root: the growth (> 0) or decay (< 0) rate."""
    omega: float
    """Imaginary part of the +Im root of the pair; 0 for a real root."""
    A: float
    """Cosine coefficient (the coefficient of a real root)."""
    B: float
    """Sine coefficient; 0 for a real root."""

    @property
    def is_oscillatory(self) -> bool:
        """Whether the term comes from a complex pair."""
        return self.omega != 0.0

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """The term at times ``t`` (scalar or 1-D), as a 1-D array."""
        s = _times(t)
        w = self.omega * s
        return np.exp(self.sigma * s) * (self.A * np.cos(w) + self.B * np.sin(w))


@dataclass(frozen=True, eq=False)
class GeneralSolution:
    """The modal solution x(t*) = Σ_k c_k v_k e^{λ_k t*} for one initial state.

    Attributes
    ----------
    roots : numpy.ndarray
        The 7 roots λ_k, ordered as ``LinearAnalysis.roots``.
    amplitudes : numpy.ndarray
        Shape (7, 7), complex: ``amplitudes[i, k]`` = c_k v_k[i], the part of state i
        carried by root k. It does not depend on how the eigenvectors are scaled.
    x0 : numpy.ndarray
        The initial state, ordered as `LINEAR_STATE_NAMES`.
    """

    roots: ComplexArray
    amplitudes: ComplexArray
    x0: FloatArray

    def terms(self, state: str | int) -> tuple[ModeTerm, ...]:
        """The terms of Eq. 35 for one state, one per pair and one per real root.

        A pair λ = σ ± iω with amplitude a on its +Im root gives
        e^{σt}(A cos ωt + B sin ωt), A = 2 Re a, B = −2 Im a. The terms follow the order
        of `roots`: pairs by decreasing ω, then real roots.

        Parameters
        ----------
        state : str or int
            A name from `LINEAR_STATE_NAMES` or its index.
        """
        i = _state_index(state)
        out: list[ModeTerm] = []
        for k, lam in enumerate(self.roots):
            a = complex(self.amplitudes[i, k])
            sigma, omega = float(lam.real), float(lam.imag)
            if omega > 0.0:
                out.append(ModeTerm(sigma, omega, 2.0 * a.real, -2.0 * a.imag))
            elif omega == 0.0:
                out.append(ModeTerm(sigma, 0.0, a.real, 0.0))
        return tuple(out)

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """The response at times ``t`` (scalar or 1-D), shape (7, len(t))."""
        s = _times(t)
        x = self.amplitudes @ np.exp(np.outer(self.roots, s))
        # The imaginary parts cancel pairwise; what remains is round-off.
        return np.ascontiguousarray(x.real)

    __call__ = evaluate


def _state_index(state: str | int) -> int:
    if isinstance(state, str):
        if state in LINEAR_STATE_NAMES:
            return LINEAR_STATE_NAMES.index(state)
    elif isinstance(state, (int, np.integer)) and not isinstance(state, bool) and 0 <= state < _N:
        return int(state)
    raise ParameterError(
        f"state = {state!r} is not a linear state; expected one of {LINEAR_STATE_NAMES} "
        "or an index 0..6"
    )


@dataclass(frozen=True, eq=False)
class LinearAnalysis:
    """Linear stability of the steady vertical descent of one system (docs/theory.md §2).

    Build it with `linear_analysis`. Arrays are read-only.

    Attributes
    ----------
    G : numpy.ndarray
        G1..G15 (Eq. 31); ``G[0]`` is G1.
    polynomial : numpy.ndarray
        The 8 coefficients of the characteristic polynomial of Eq. 29, highest power
        first, monic, from the determinant expansion.
    roots : numpy.ndarray
        The 7 eigenvalues of `state_matrix`, ordered by `sort_roots`.
    state_matrix : numpy.ndarray
        The 7×7 A of x' = A x, ordered as `LINEAR_STATE_NAMES`.
    axial_root : float
        −G15, the single root of the axial equations (Eq. 30).
    """

    G: FloatArray
    polynomial: FloatArray
    roots: ComplexArray
    state_matrix: FloatArray
    axial_root: float
    _eigenvectors: ComplexArray = field(repr=False)

    @property
    def lambda_p(self) -> float:
        """The largest real part among the 7 roots: > 0 means unstable."""
        return float(np.max(self.roots.real))

    def damp(self) -> tuple[FloatArray, FloatArray, ComplexArray]:
        """Natural frequencies, damping ratios and poles, as python-control's ``damp``.

        Returns
        -------
        wn : numpy.ndarray
            |λ| for each root.
        zeta : numpy.ndarray
            −Re λ / |λ|; −1 for a root at 0 (the limit of a real root from the right: it
            does not decay), where python-control's ``damp`` gives nan.
        poles : numpy.ndarray
            The roots, in the order of `roots`.
        """
        poles = self.roots.copy()
        wn = np.abs(poles)
        zeta = np.full_like(wn, -1.0)
        np.divide(-poles.real, wn, out=zeta, where=wn > 0.0)
        return wn, zeta, poles

    @property
    def modes(self) -> pd.DataFrame:
        """One row per root, in the order of `roots`, times in units of t*.

        Columns: ``root``; ``natural_frequency`` |λ|; ``damping_ratio`` −Re λ/|λ| (−1 at
        λ = 0);
        ``period`` 2π/|Im λ| (inf for a real root); ``time_to_half`` ln 2/(−Re λ) and
        ``time_to_double`` ln 2/Re λ, each inf when the amplitude never halves (Re λ ≥ 0)
        or never doubles (Re λ ≤ 0).
        """
        import pandas as pd

        wn, zeta, poles = self.damp()
        sigma = poles.real
        omega = np.abs(poles.imag)
        ln2 = math.log(2.0)
        with np.errstate(divide="ignore"):
            period = np.where(omega > 0.0, 2.0 * math.pi / omega, np.inf)
            half = np.where(sigma < 0.0, ln2 / -sigma, np.inf)
            double = np.where(sigma > 0.0, ln2 / sigma, np.inf)
        table: pd.DataFrame = pd.DataFrame(
            {
                "root": poles,
                "natural_frequency": wn,
                "damping_ratio": zeta,
                "period": period,
                "time_to_half": half,
                "time_to_double": double,
            }
        )
        return table

    def general_solution(self, x0: ArrayLike) -> GeneralSolution:
        """The modal solution (Eq. 35) from the initial state ``x0``.

        Parameters
        ----------
        x0 : array_like
            Shape (7,), ordered as `LINEAR_STATE_NAMES`. The system is linear, so any
            consistent units (e.g. degrees for every angle and u) carry through.

        Raises
        ------
        ParameterError
            If ``x0`` has the wrong shape or is not finite, or the state matrix is
            (nearly) defective, so that it has no well-conditioned modal form.
        """
        x = _state_vector(x0)
        v = self._eigenvectors
        cond = float(np.linalg.cond(v))
        if not cond <= _MAX_COND:
            raise ParameterError(
                f"system: the state matrix is nearly defective (eigenvector condition number "
                f"{cond:.3g} > {_MAX_COND:.0e}), so the modal form is unreliable; use response()"
            )
        c = np.linalg.solve(v, x.astype(np.complex128))
        # x0 is real and v conjugate-structured, so c is too, up to round-off; make it exact.
        for k, lam in enumerate(self.roots):
            if lam.imag > 0.0:
                c[k + 1] = np.conj(c[k])
            elif lam.imag == 0.0:
                c[k] = c[k].real
        amplitudes = v * c[np.newaxis, :]
        return GeneralSolution(
            roots=self.roots,
            amplitudes=_readonly(amplitudes),
            x0=_readonly(x),
        )

    def response(self, t: ArrayLike, x0: ArrayLike) -> FloatArray:
        """The linear time response x(t*) = exp(A t*) x0, by the matrix exponential.

        Independent of the eigenvectors, so it cross-checks `general_solution`.

        Parameters
        ----------
        t : array_like
            Times t* (scalar or 1-D).
        x0 : array_like
            Shape (7,), ordered as `LINEAR_STATE_NAMES`.

        Returns
        -------
        numpy.ndarray
            Shape (7, len(t)).
        """
        x = _state_vector(x0)
        s = _times(t)
        out = np.empty((_N, s.size), dtype=np.float64)
        for start in range(0, s.size, _EXPM_CHUNK):
            chunk = s[start : start + _EXPM_CHUNK]
            phi = scipy.linalg.expm(self.state_matrix[np.newaxis] * chunk[:, None, None])
            out[:, start : start + chunk.size] = (phi @ x).T
        return out


def linear_analysis(system: _SystemLike) -> LinearAnalysis:
    """The linear stability analysis of ``system`` about steady vertical descent.

    Parameters
    ----------
    system : System-like
        See `g_coefficients`.

    Returns
    -------
    LinearAnalysis
    """
    g = g_coefficients(system)
    a = _readonly(state_matrix(g))
    eigenvalues, eigenvectors = np.linalg.eig(a)
    roots, order = _sorted_order(eigenvalues)
    v = np.asarray(eigenvectors, dtype=np.complex128)[:, order]
    # Match the exact conjugate structure of the sorted roots.
    for k, lam in enumerate(roots):
        if lam.imag > 0.0:
            v[:, k + 1] = np.conj(v[:, k])
        elif lam.imag == 0.0:
            v[:, k] = v[:, k].real
    return LinearAnalysis(
        G=g,
        polynomial=_readonly(characteristic_polynomial(g)),
        roots=_readonly(roots),
        state_matrix=a,
        axial_root=-float(g[14]),
        _eigenvectors=_readonly(v),
    )


# --- equivalent time lags, first order (docs/theory.md §5.6) -------------------------------


def _lag_value(name: str, value: object) -> float:
    tau = check_finite(name, value)
    if not tau >= 0.0:
        raise ParameterError(f"{name} = {tau!r} is out of range; it must be >= 0 (a time lag)")
    return tau


@dataclass(frozen=True, eq=False)
class LaggedReference:
    """The reference's linear analysis with first-order lags.

    Attributes
    ----------
    state_names : tuple of str
        ``LINEAR_STATE_NAMES``, then "a1" if τ1 > 0 and "a3" if τ3 > 0.
    state_matrix : numpy.ndarray, shape (7 + n, 7 + n)
    polynomial : numpy.ndarray, shape (8 + n,)
        det(λI − A), highest power first, monic, by cofactor expansion (no eigenvalues).
    roots : numpy.ndarray, shape (7 + n,)
        The eigenvalues of ``state_matrix``, sorted by `sort_roots`.
    lambda_p : float
        The largest real part of the roots.
    """

    state_names: tuple[str, ...]
    state_matrix: FloatArray
    polynomial: FloatArray
    roots: ComplexArray
    lambda_p: float

    def response(self, t: ArrayLike, x0: ArrayLike) -> FloatArray:
        """exp(A t) x0 by scipy's ``expm``, shape (7 + n, len(t)); ``x0`` has 7 + n states."""
        times = np.atleast_1d(np.asarray(t, dtype=np.float64))
        x = np.asarray(x0, dtype=np.float64)
        return np.stack([scipy.linalg.expm(self.state_matrix * tk) @ x for tk in times], axis=1)


def lagged_state_matrix(system: _SystemLike, tau1: float = 0.0, tau3: float = 0.0) -> FloatArray:
    """The state matrix of Eq. 29 with first-order lags on the normal forces.

    Built apart from the core's row-by-row form: the quasi-steady normal force of body j is a
    rank-one term b_j c_jᵀ of `state_matrix` (b_j the force's rows, c_j its crossflow:
    c1 = u1, c3 = u3 + r4 q3). With a lag that term is removed, the force reads the lag
    state a_j instead (column b_j), and a_j' = (c_jᵀ x − a_j)/τ_j.
    """
    t1, t3 = _lag_value("tau1", tau1), _lag_value("tau3", tau3)
    g = g_coefficients(system)
    r4 = float(system.dimensionless["r4"])
    base = state_matrix(g)
    idx = {name: k for k, name in enumerate(LINEAR_STATE_NAMES)}
    forces = []
    if t1 > 0.0:
        b = np.zeros(_N)
        b[idx["u1"]] = -g[0]
        c = np.zeros(_N)
        c[idx["u1"]] = 1.0
        forces.append((b, c, t1))
    if t3 > 0.0:
        b = np.zeros(_N)
        b[idx["u3"]], b[idx["q3"]] = -g[4], -g[8]
        c = np.zeros(_N)
        c[idx["u3"]], c[idx["q3"]] = 1.0, r4
        forces.append((b, c, t3))
    n = _N + len(forces)
    a = np.zeros((n, n))
    a[:_N, :_N] = base
    for k, (b, c, tau) in enumerate(forces):
        a[:_N, :_N] -= np.outer(b, c)
        a[:_N, _N + k] = b
        a[_N + k, :_N] = c / tau
        a[_N + k, _N + k] = -1.0 / tau
    return a


def lagged_analysis(
    system: _SystemLike, *, tau1: float = 0.0, tau3: float = 0.0
) -> LaggedReference:
    """The linear analysis of ``system`` with first-order lags τ1, τ3 (in t*).

    Roots are the eigenvalues of `lagged_state_matrix`; the polynomial is its
    det(λI − A), expanded by cofactors of the matrix of polynomials.
    """
    a = lagged_state_matrix(system, tau1, tau3)
    n = a.shape[0]
    m = [
        [Polynomial([-a[i, j], 1.0]) if i == j else Polynomial([-a[i, j]]) for j in range(n)]
        for i in range(n)
    ]
    coef = np.zeros(n + 1)
    low_first = np.asarray(_determinant(m).coef, dtype=np.float64)
    coef[: low_first.size] = low_first
    roots = sort_roots(np.linalg.eigvals(a))
    names = list(LINEAR_STATE_NAMES)
    if _lag_value("tau1", tau1) > 0.0:
        names.append("a1")
    if _lag_value("tau3", tau3) > 0.0:
        names.append("a3")
    return LaggedReference(
        state_names=tuple(names),
        state_matrix=_readonly(a),
        polynomial=_readonly(coef[::-1] / coef[-1]),
        roots=_readonly(roots),
        lambda_p=float(np.max(roots.real)),
    )


# --- pure delays (docs/theory.md §5.6) -----------------------------------------------------


def _normal_forces(system: _SystemLike, tau1: float, tau3: float) -> list[tuple[Any, Any, float]]:
    """(b_j, c_j, τ_j) of each lagged body: the normal force's rows and its crossflow."""
    g = g_coefficients(system)
    r4 = float(system.dimensionless["r4"])
    idx = {name: k for k, name in enumerate(LINEAR_STATE_NAMES)}
    out = []
    if _lag_value("tau1", tau1) > 0.0:
        b, c = np.zeros(_N), np.zeros(_N)
        b[idx["u1"]], c[idx["u1"]] = -g[0], 1.0
        out.append((b, c, float(tau1)))
    if _lag_value("tau3", tau3) > 0.0:
        b, c = np.zeros(_N), np.zeros(_N)
        b[idx["u3"]], b[idx["q3"]] = -g[4], -g[8]
        c[idx["u3"]], c[idx["q3"]] = 1.0, r4
        out.append((b, c, float(tau3)))
    return out


def delay_characteristic(
    system: _SystemLike, lam: complex, *, tau1: float = 0.0, tau3: float = 0.0
) -> complex:
    """det(λI − A(λ)) with pure delays: each normal force b_j c_jᵀ x of `state_matrix` reads
    its crossflow τ_j earlier, A(λ) = A − Σ_j b_j c_jᵀ (1 − e^{−λτ_j}). Its zeros are the
    delayed system's roots."""
    a = state_matrix(g_coefficients(system)).astype(np.complex128)
    for b, c, tau in _normal_forces(system, tau1, tau3):
        a -= np.outer(b, c) * (1.0 - np.exp(-lam * tau))
    return complex(np.linalg.det(lam * np.eye(_N) - a))


def pade_state_matrix(system: _SystemLike, *, tau1: float = 0.0, tau3: float = 0.0) -> FloatArray:
    """The state matrix with each delay replaced by its Padé(2,2) approximant,
    e^{−sτ} ≈ (12 − 6sτ + s²τ²)/(12 + 6sτ + s²τ²) = 1 − 12sτ/(s²τ² + 6sτ + 12), realised
    with two states per body (x'' + 6x'/τ + 12x/τ² = c_jᵀx, a_j = c_jᵀx − 12x'/τ)."""
    forces = _normal_forces(system, tau1, tau3)
    n = _N + 2 * len(forces)
    m = np.zeros((n, n))
    m[:_N, :_N] = state_matrix(g_coefficients(system))
    for k, (b, c, tau) in enumerate(forces):
        i = _N + 2 * k
        m[i, i + 1] = 1.0
        m[i + 1, i] = -12.0 / tau**2
        m[i + 1, i + 1] = -6.0 / tau
        m[i + 1, :_N] += c
        m[:_N, i + 1] += -12.0 / tau * b
    return m
