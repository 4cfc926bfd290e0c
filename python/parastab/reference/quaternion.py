"""Quaternion attitudes (docs/theory.md §5.3), written apart from the core's: each body's
attitude a unit quaternion q = (w, x, y, z), its direction cosines from Hamilton products
(the body axes rotated, q e_k q̄), its kinematics q' = ½ q ⊗ (0, p, q, 0), and the model's
13×13 solve (:mod:`parastab.reference.model`) fed those direction cosines.

The layout (27 states): u1 … q3 as ``STATE_NAMES``, then ``qw1 qx1 qy1 qz1``, ``qw2 …``,
``qw3 …``, then x, y, z.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from . import model as _model

__all__ = [
    "QUATERNION_STATE_NAMES",
    "direction_cosines",
    "euler_state",
    "quaternion_state",
    "rhs",
    "simulate",
]

FloatArray = NDArray[np.float64]

QUATERNION_STATE_NAMES: Final = (
    *_model.STATE_NAMES[:12],
    "qw1", "qx1", "qy1", "qz1", "qw2", "qx2", "qy2", "qz2", "qw3", "qx3", "qy3", "qz3",
    "x", "y", "z",
)  # fmt: skip
"""The 27 state names, in state-vector order."""

_N: Final = 27
_EULER_AT: Final = (12, 15, 18)
_QUAT_AT: Final = (12, 16, 20)


def _product(a: FloatArray, b: FloatArray) -> FloatArray:
    """The Hamilton product a ⊗ b of (w, x, y, z) quaternions."""
    aw, av = a[0], a[1:]
    bw, bv = b[0], b[1:]
    return np.concatenate(([aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)))


def _conjugate(q: FloatArray) -> FloatArray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def direction_cosines(q: ArrayLike) -> FloatArray:
    """B, body to Earth axes, of the attitude q/|q|: column k is q e_k q̄ / |q|²."""
    quat = np.asarray(q, dtype=np.float64)
    n2 = float(quat @ quat)
    if not n2 > 0.0:
        raise ParameterError(f"q = {quat.tolist()!r} is out of range; it must be non-zero")
    columns = [
        _product(_product(quat, np.concatenate(([0.0], e))), _conjugate(quat))[1:] / n2
        for e in np.eye(3)
    ]
    return np.column_stack(columns)


def _from_euler(psi: float, theta: float, phi: float) -> FloatArray:
    """q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ): the rotations of Eq. 2, one axis at a time."""

    def about(axis: int, angle: float) -> FloatArray:
        q = np.zeros(4)
        q[0] = math.cos(0.5 * angle)
        q[1 + axis] = math.sin(0.5 * angle)
        return q

    return _product(_product(about(2, psi), about(1, theta)), about(0, phi))


def quaternion_state(y: ArrayLike) -> FloatArray:
    """The 27-state quaternion form of the 24-state Euler state ``y``."""
    arr = _model._state(y)
    out = np.empty(_N)
    out[:12] = arr[:12]
    for e, q in zip(_EULER_AT, _QUAT_AT, strict=True):
        out[q : q + 4] = _from_euler(*(float(v) for v in arr[e : e + 3]))
    out[24:27] = arr[21:24]
    return out


def euler_state(y: ArrayLike) -> FloatArray:
    """The 24-state Euler form of the 27-state quaternion state ``y``: θ in [−90°, 90°]
    from B31 = −sin θ, φ from B32 : B33 and ψ from B21 : B11."""
    arr = _model._state(y, (_N,))
    out = np.empty(_model.N_STATES)
    out[:12] = arr[:12]
    for e, q in zip(_EULER_AT, _QUAT_AT, strict=True):
        b = direction_cosines(arr[q : q + 4])
        out[e] = math.atan2(b[1, 0], b[0, 0])
        out[e + 1] = math.atan2(-b[2, 0], math.hypot(b[2, 1], b[2, 2]))
        out[e + 2] = math.atan2(b[2, 1], b[2, 2])
    out[21:24] = arr[24:27]
    return out


def rhs(system: _model.SystemLike, y: ArrayLike, *, t: float = 0.0) -> FloatArray:
    """dy/dt* of the 27 quaternion states in still air: the reference model's solve with
    B from the quaternions, and q' = ½ q ⊗ (0, p, q, 0) for each body."""
    m = _model._prepare(system)
    arr = _model._state(y, (_N,))
    frames = tuple(direction_cosines(arr[q : q + 4]) for q in _QUAT_AT)
    carrier = np.zeros(_model.N_STATES)
    carrier[:12] = arr[:12]
    carrier[21:24] = arr[24:27]
    sol = _model._solve(m, carrier, t, None, frames=frames)  # type: ignore[arg-type]
    euler_rates = _model._derivative(carrier, sol)
    out = np.empty(_N)
    out[:12] = euler_rates[:12]
    rates = ((6, 7), (8, 9), (10, 11))
    for q, (ip, iq) in zip(_QUAT_AT, rates, strict=True):
        omega = np.array([0.0, arr[ip], arr[iq], 0.0])
        out[q : q + 4] = 0.5 * _product(arr[q : q + 4], omega)
    out[24:27] = frames[0] @ arr[0:3]  # Eq. 1
    return out


def simulate(
    system: _model.SystemLike,
    t_span: tuple[float, float],
    y0: ArrayLike,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    t_eval: ArrayLike | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The quaternion model integrated by ``scipy.integrate.solve_ivp`` (DOP853) from the
    Euler (24) or quaternion (27) state ``y0``; each quaternion normalised at the outputs
    only. Returns (t, y) with y (27, len(t))."""
    from scipy.integrate import solve_ivp

    arr = np.asarray(y0, dtype=np.float64)
    start = quaternion_state(arr) if arr.shape == (_model.N_STATES,) else _model._state(arr, (_N,))
    sol = solve_ivp(
        lambda t, y: rhs(system, y, t=t),
        t_span,
        start,
        method="DOP853",
        rtol=rtol,
        atol=atol,
        t_eval=None if t_eval is None else np.asarray(t_eval, dtype=np.float64),
    )
    y = np.array(sol.y)
    for q in _QUAT_AT:
        y[q : q + 4] /= np.linalg.norm(y[q : q + 4], axis=0)
    return np.asarray(sol.t), y
