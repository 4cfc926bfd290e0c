"""The dense output of a simulation, ``SimulationResult.sol``, in a form that pickles.

The interpolants (one quartic per step) live in the extension. A :class:`DenseSolution`
evaluates them there; it pickles as its system and the quartics' coefficients, from which
the extension rebuilds the same interpolants bit for bit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._errors import ParameterError, check_real_array

if TYPE_CHECKING:
    from .system import System

__all__ = ["DenseSolution"]

FloatArray = NDArray[np.float64]


class DenseSolution:
    """The continuous solution of a simulation: ``sol(t) -> (len(STATE_NAMES), len(t))``.

    Call it at times within :attr:`t_span`. Like the steps, its states are projected onto
    the riser constraint. It pickles and compares by value.
    """

    __slots__ = ("_attitude", "_core", "_system")

    def __init__(self, core: _core.DenseOutput, system: System, attitude: str = "euler") -> None:
        self._core = core
        self._system = system
        self._attitude = attitude

    @classmethod
    def _from_parts(
        cls, system: System, parts: tuple[Any, ...], attitude: str = "euler"
    ) -> DenseSolution:
        core = system._core if attitude == "euler" else system._core.with_attitude(attitude)
        return cls(_core.DenseOutput.from_parts(core, *parts), system, attitude)

    @property
    def t_span(self) -> tuple[float, float]:
        """(t0, t_end), the span it covers."""
        first, last = self._core.t_span
        return (float(first), float(last))

    def __call__(self, t: ArrayLike) -> FloatArray:
        """The states at ``t`` (times within :attr:`t_span`), shape (len(STATE_NAMES), len(t))."""
        times = np.atleast_1d(check_real_array("t", t))
        if times.ndim != 1:
            raise ParameterError(f"t has shape {times.shape}; it must be 1-D")
        y = np.asarray(self._core(times.tolist()), dtype=np.float64)
        if self._attitude == "quaternion":
            from . import _attitude

            return _attitude.to_euler(y, _attitude.quaternion_names(self._system.state_names))
        return y

    def __reduce__(self) -> tuple[Any, ...]:
        parts = (self._system, self._core.to_parts(), self._attitude)
        return (DenseSolution._from_parts, parts)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DenseSolution):
            return NotImplemented
        mine, theirs = self._core.to_parts(), other._core.to_parts()
        return (
            self._system == other._system
            and self._attitude == other._attitude
            and all(
                np.array_equal(np.asarray(a), np.asarray(b))
                for a, b in zip(mine, theirs, strict=True)
            )
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        t0, t1 = self.t_span
        return f"<DenseSolution over [{t0!r}, {t1!r}]>"
