"""The dense output of a simulation, ``SimulationResult.sol``, in a form that pickles.

The Rust interpolants (one quartic per step) live in the extension and do not pickle. A
:class:`DenseSolution` evaluates them there while it holds them; it pickles as each step's
quartic sampled at five equally spaced points, which determine it, and a copy rebuilt from
those samples evaluates the same quartics by Lagrange interpolation in numpy: equal to
the original to rounding (and exactly at the samples, the step nodes among them).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import ParameterError, check_real_array

__all__ = ["DenseSolution"]

FloatArray = NDArray[np.float64]

#: Where each step's quartic is sampled, as fractions of the step.
_S = np.linspace(0.0, 1.0, 5)


def _lagrange(s: FloatArray) -> FloatArray:
    """The five Lagrange basis polynomials on ``_S`` at ``s``: shape (len(s), 5)."""
    basis = np.ones((s.size, _S.size))
    for j, sj in enumerate(_S):
        for m, sm in enumerate(_S):
            if m != j:
                basis[:, j] *= (s - sm) / (sj - sm)
    return basis


class DenseSolution:
    """The continuous solution of a simulation: ``sol(t) -> (24, len(t))``.

    Call it at times within :attr:`t_span`. It pickles and compares by value.
    """

    __slots__ = ("_core", "_nodes", "_samples")

    def __init__(self, core: Any) -> None:
        self._core: Any = core
        self._nodes: FloatArray | None = None
        self._samples: FloatArray | None = None

    @classmethod
    def _from_samples(cls, nodes: FloatArray, samples: FloatArray) -> DenseSolution:
        self = cls(None)
        self._nodes = np.asarray(nodes, dtype=np.float64)
        self._samples = np.asarray(samples, dtype=np.float64)
        return self

    def _state(self) -> tuple[FloatArray, FloatArray]:
        """The step nodes (k + 1,) and each step's samples, shape (k, 5, 24)."""
        if self._nodes is None or self._samples is None:
            nodes = np.asarray(self._core.nodes, dtype=np.float64)
            t0, t1 = nodes[:-1, None], nodes[1:, None]
            times = (t0 + (t1 - t0) * _S).ravel()
            # Inside [t0, t_end] for certain, despite the rounding of t0 + (t1 - t0).
            times = np.clip(times, nodes[0], nodes[-1])
            values = np.asarray(self._core(times.tolist()), dtype=np.float64)
            self._nodes = nodes
            self._samples = values.T.reshape(nodes.size - 1, _S.size, values.shape[0])
        return self._nodes, self._samples

    @property
    def t_span(self) -> tuple[float, float]:
        """(t0, t_end), the span it covers."""
        if self._core is not None:
            first, last = self._core.t_span
            return (float(first), float(last))
        nodes, _ = self._state()
        return (float(nodes[0]), float(nodes[-1]))

    def __call__(self, t: ArrayLike) -> FloatArray:
        """The states at ``t`` (times within :attr:`t_span`), shape (24, len(t))."""
        times = np.atleast_1d(check_real_array("t", t))
        if times.ndim != 1:
            raise ParameterError(f"t has shape {times.shape}; it must be 1-D")
        if self._core is not None:
            return np.asarray(self._core(times.tolist()), dtype=np.float64)
        nodes, samples = self._state()
        t0, t1 = float(nodes[0]), float(nodes[-1])
        for tj in times.tolist():
            if not t0 <= tj <= t1:  # NaN too
                raise ParameterError(f"t = {tj!r} is out of range; it must lie in [{t0!r}, {t1!r}]")
        # The last step that starts at or before t, as the Rust evaluation picks it.
        step = np.clip(np.searchsorted(nodes, times, side="right") - 1, 0, nodes.size - 2)
        start, end = nodes[step], nodes[step + 1]
        width = np.where(end > start, end - start, 1.0)
        basis = _lagrange((times - start) / width)
        out: FloatArray = np.einsum("nj,njk->kn", basis, samples[step])
        return out

    def __reduce__(self) -> tuple[Any, ...]:
        nodes, samples = self._state()
        return (DenseSolution._from_samples, (nodes, samples))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DenseSolution):
            return NotImplemented
        a, b = self._state(), other._state()
        return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        t0, t1 = self.t_span
        return f"<DenseSolution over [{t0!r}, {t1!r}]>"
