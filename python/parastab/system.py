"""Parachute–payload systems: the three ways in, and the dimensionless set they share.

The conversions and range checks run in the Rust core (``parastab-core``'s ``params``);
``parastab.reference.params`` computes the same numbers in pure Python for the tests.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any, Literal, cast

from . import _core, _layout, _sample
from ._core import CoreSystem as _CoreSystem
from ._errors import (
    ParameterError,
    check_bool,
    check_choice,
    check_finite,
    check_real,
    check_slope,
)
from .aero import AeroModel, Linear, Polynomial, Table, aero_from_dict, as_model

__all__ = ["I1Convention", "LagForm", "System", "lag_in_tstar", "paper_sample"]

I1Convention = Literal["paper", "consistent"]
LagForm = Literal["first_order", "delay"]
LagUnit = Literal["tstar", "seconds", "diameters"]

_Kind = Literal["ratios", "physical", "dimensionless"]

_RATIO_KEYS = ("rA", "Bm", "Bi", "r1g", "rD1", "r21", "CI1", "r4T", "r3T", "rD3", "CI3")
_PHYSICAL_KEYS = (
    "m1",
    "m3",
    "I1",
    "I3",
    "ma",
    "Ia",
    "D1",
    "D3",
    "L1",
    "L2",
    "L3",
    "L4",
    "rho",
    "g",
)
_DIMENSIONLESS_KEYS = ("k1", "i1", "k3", "i3", "r1", "r2", "r3", "r4", "rA", "r1g")
_AERO_SYMBOLS = ("CNa1", "CT1", "CNa3", "CT3")

#: Standard gravity, m/s², the default of ``System.from_physical``.
STANDARD_GRAVITY = 9.80665


def _as_float(name: str, value: object) -> float:
    # Only the conversion (no bools, no complex): finiteness and ranges are checked once,
    # in the Rust core.
    return check_real(name, value)


def _check_derived(values: Mapping[str, float], origin: str) -> None:
    """A system that is accepted evaluates to finite numbers: reject one whose derived
    values overflow (or underflow into a division by zero), naming the value."""
    for key, value in values.items():
        if not math.isfinite(value):
            raise ParameterError(
                f"the {origin} value {key} = {value!r} is not finite; the inputs are finite "
                "but too large or too small for double precision"
            )


def _with_linear_terms(
    body: str, model: AeroModel | None, cn_alpha: float | None, ct: float | None
) -> AeroModel:
    """The body's model, with its slope C_Nα and its C_T(0) set where given.

    The symbols are checked here so that errors name CNa1 or CT3, not the model's fields.
    """
    sym_n, sym_t = ("CNa1", "CT1") if body == "parachute" else ("CNa3", "CT3")
    if cn_alpha is not None:
        cn_alpha = check_slope(sym_n, cn_alpha)
    if model is None:
        if cn_alpha is None or ct is None:
            raise ParameterError(f"the {body} needs either aero_{body} or both {sym_n} and {sym_t}")
        return Linear(cn_alpha, check_finite(sym_t, ct))
    model = as_model(f"aero_{body}", model)
    if cn_alpha is None and ct is None:
        return model
    if isinstance(model, Linear):
        return Linear(
            model.cn_alpha if cn_alpha is None else cn_alpha,
            model.ct if ct is None else check_finite(sym_t, ct),
        )
    if isinstance(model, Polynomial):
        cn = model.cn if cn_alpha is None else (cn_alpha, *model.cn[1:])
        ctc = model.ct if ct is None else (check_finite(sym_t, ct), *model.ct[1:])
        return Polynomial(cn=cn, ct=ctc)
    raise ParameterError(
        f"{sym_n} and {sym_t} cannot be set on a tabulated model; pass a new aero_{body}"
    )


class System:
    """A parachute and payload joined by a riser: Wolf's model with its parameters.

    Build one with :func:`paper_sample`, :meth:`from_ratios`, :meth:`from_physical` or
    :meth:`from_dimensionless`. Systems are immutable; :meth:`replace` returns a changed
    copy. They pickle, compare by value and round-trip through :meth:`to_dict`.

    Attributes
    ----------
    dimensionless : Mapping[str, float]
        The set of Eq. 14, keys ``k1 i1 k3 i3 r1 r2 r3 r4 rA r1g r3g CT0``.
    Fr, Fr_m : float
        The descent Froude number C0/√(gL) and the minimum of Eq. 25.
    aero_parachute, aero_payload : AeroModel
        The coefficient models C_N1, C_T1 and C_N3, C_T3.
    kind : {"ratios", "physical", "dimensionless"}
        The entry point it was built from; ``inputs`` holds what it was given.
    i1_convention : {"paper", "consistent"}
        The form of i1 (docs/theory.md §3.6): "paper" is the printed Eq. 22, "consistent" is
        Eq. 14 with I1 = C_I1 m1 D1². Physical and dimensionless inputs are "consistent"
        by construction.
    C0 : float or None
        The descent speed in m/s, known only for physical input.
    tau1, tau3 : float
        The equivalent time lags of the parachute's and the payload's crossflow
        (Ericsson and Reding; docs/theory.md §5.2, §5.6), in t* = C0 t / L; 0 is none.
    lag : {"first_order", "delay"}
        Their form: τ a' = x − a, or a(t) = x(t − τ). First-order lags run everywhere:
        the nonlinear model then has four more states (:attr:`state_names`), and
        :func:`parastab.linear_analysis` the polynomial of degree 7 + n. Delays are in the
        linear analysis only so far (:func:`parastab.delay_analysis`,
        :func:`parastab.lambda_p`, :func:`parastab.stability_boundary`); the nonlinear
        model raises a ParameterError for them.
    """

    __slots__ = (
        "C0",
        "Fr",
        "Fr_m",
        "_derived",
        "_lagged",
        "aero_parachute",
        "aero_payload",
        "dimensionless",
        "i1_convention",
        "inputs",
        "kind",
        "lag",
        "tau1",
        "tau3",
    )

    dimensionless: Mapping[str, float]
    aero_parachute: AeroModel
    aero_payload: AeroModel
    kind: _Kind
    inputs: Mapping[str, Any]
    i1_convention: I1Convention
    C0: float | None
    Fr: float
    Fr_m: float
    tau1: float
    tau3: float
    lag: LagForm
    _derived: Mapping[str, float]
    _lagged: _CoreSystem

    def __init__(self) -> None:
        raise TypeError(
            "build a System with paper_sample(), System.from_ratios(), "
            "System.from_physical() or System.from_dimensionless()"
        )

    @classmethod
    def _build(
        cls,
        kind: _Kind,
        inputs: dict[str, Any],
        dimensionless: Mapping[str, float],
        aero_parachute: AeroModel,
        aero_payload: AeroModel,
        i1_convention: I1Convention,
        c0: float | None,
        check_equilibrium: bool = True,
        lags: tuple[float, float, LagForm] = (0.0, 0.0, "first_order"),
    ) -> System:
        core = _core.CoreSystem(
            dict(dimensionless),
            aero_parachute.to_dict(),
            aero_payload.to_dict(),
            check_equilibrium,
        )
        tau1, tau3, lag = lags
        lagged = core.with_lag(tau1, tau3, lag) if (tau1, tau3) != (0.0, 0.0) else core
        derived = core.derived()
        _check_derived(dimensionless, "dimensionless")
        _check_derived(derived, "derived")
        self = object.__new__(cls)
        values = {
            "kind": kind,
            "inputs": MappingProxyType(inputs),
            "dimensionless": MappingProxyType(dict(dimensionless)),
            "aero_parachute": aero_parachute,
            "aero_payload": aero_payload,
            "i1_convention": i1_convention,
            "C0": c0,
            "Fr": derived["Fr"],
            "Fr_m": derived["Fr_m"],
            "_derived": MappingProxyType(derived),
            "_lagged": lagged,
            "tau1": tau1,
            "tau3": tau3,
            "lag": lag,
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)
        return self

    @property
    def _core(self) -> _CoreSystem:
        """The core of the nonlinear model: with first-order lags if it has any. A
        ParameterError for pure delays, which the nonlinear model does not take yet, so
        that no nonlinear path ignores them silently."""
        if self.lag == "delay" and (self.tau1 != 0.0 or self.tau3 != 0.0):
            raise ParameterError(
                f"tau1 = {self.tau1!r}, tau3 = {self.tau3!r} with lag = 'delay': the "
                "nonlinear model (simulate, simulate_batch, monte_carlo, rhs, jacobian, trim, "
                "linearize, ...) does not take a pure delay yet; it must be "
                "lag = 'first_order' there (or tau1 = tau3 = 0). The linear analysis "
                "(delay_analysis, lambda_p, stability_boundary) takes delays"
            )
        return self._lagged

    def _quasi_steady(self) -> System:
        """The same system without its lags: the quasi-steady model, whose steady states
        a lagged system shares with its lags settled (docs/theory.md §5.2)."""
        if self.tau1 == 0.0 and self.tau3 == 0.0:
            return self
        twin = object.__new__(System)
        for name in System.__slots__:
            object.__setattr__(twin, name, getattr(self, name))
        inputs = {k: v for k, v in self.inputs.items() if k not in ("tau1", "tau3", "lag")}
        values = {
            "inputs": MappingProxyType(inputs),
            "tau1": 0.0,
            "tau3": 0.0,
            "lag": "first_order",
            "_lagged": self._lagged.with_lag(0.0, 0.0, "first_order"),
        }
        for name, value in values.items():
            object.__setattr__(twin, name, value)
        return twin

    @property
    def state_names(self) -> tuple[str, ...]:
        """The names of the nonlinear model's states for this system, in order:
        ``parastab.STATE_NAMES``, then, with first-order lags (``tau1`` or ``tau3`` > 0),
        each body's lagged crossflow ``a1x, a1y, a3x, a3y`` (docs/theory.md §5.2).

        >>> import parastab as ps
        >>> ps.paper_sample().state_names[-1], ps.paper_sample(tau1=0.1).state_names[-1]
        ('z', 'a3y')
        """
        if self.lag == "delay" or (self.tau1 == 0.0 and self.tau3 == 0.0):
            return _layout.NAMES
        return _layout.LAGGED_NAMES

    # --- entry points ---------------------------------------------------------------

    @classmethod
    def from_ratios(
        cls,
        *,
        rA: float,
        Bm: float,
        Bi: float,
        r1g: float,
        rD1: float,
        r21: float,
        CI1: float,
        r4T: float,
        r3T: float,
        rD3: float,
        CI3: float,
        i1_convention: I1Convention,
        Fr: float | None = None,
        Fr_ratio: float | None = None,
        CNa1: float | None = None,
        CT1: float | None = None,
        CNa3: float | None = None,
        CT3: float | None = None,
        aero_parachute: AeroModel | None = None,
        aero_payload: AeroModel | None = None,
        tau1: float = 0.0,
        tau3: float = 0.0,
        lag: LagForm = "first_order",
    ) -> System:
        """A system from the paper's convenient parameters (Eqs. 18–25).

        Parameters
        ----------
        rA : float
            Area ratio A3/A1, > 0.
        Bm, Bi : float
            Apparent mass and inertia coefficients of Eq. 19, >= 0.
        r1g : float
            Parachute mass fraction m1/(m1 + m3), in (0, 1).
        rD1, r21, CI1 : float
            D1/L1, L2/L1 and I1/(m1 D1²), each > 0.
        r4T : float
            L4/L3T. Negative puts the payload's centre of pressure behind its CG, which
            makes the payload statically stable.
        r3T, rD3, CI3 : float
            L3/L3T, D3/L3T and I3/(m3 L3T²), each > 0.
        i1_convention : {"paper", "consistent"}
            Required. "paper" uses the printed Eq. 22 (rD1 to the first power), which
            reproduces the paper's roots; "consistent" squares rD1, as Eq. 14 with
            I1 = C_I1 m1 D1² implies. See docs/theory.md §3.6.
        Fr, Fr_ratio : float
            Exactly one: the descent Froude number, or its ratio to Fr_m (Eq. 25).
        CNa1, CT1, CNa3, CT3 : float, optional
            Linear coefficients (Eq. 28). They build ``Linear`` models, or set the linear
            terms of the models given.
        aero_parachute, aero_payload : AeroModel, optional
            Coefficient models; CT1 and CT3 are their values at α = 0.
        tau1, tau3 : float, default 0
            The parachute's and the payload's equivalent time lags, in t* = C0 t / L, >= 0
            (see :class:`System`; :func:`lag_in_tstar` converts seconds or diameters).
        lag : {"first_order", "delay"}, default "first_order"
            The lags' form.

        Raises
        ------
        ParameterError
            If a value is out of range, naming it and the range.
        """
        chute = _with_linear_terms("parachute", aero_parachute, CNa1, CT1)
        payload = _with_linear_terms("payload", aero_payload, CNa3, CT3)
        given = {"rA": rA, "Bm": Bm, "Bi": Bi, "r1g": r1g, "rD1": rD1, "r21": r21, "CI1": CI1}
        given.update({"r4T": r4T, "r3T": r3T, "rD3": rD3, "CI3": CI3})
        params = {k: _as_float(k, v) for k, v in given.items()}
        if (Fr is None) == (Fr_ratio is None):
            raise ParameterError(
                f"give exactly one of Fr and Fr_ratio, got Fr={Fr!r} and Fr_ratio={Fr_ratio!r}"
            )
        froude = {"Fr": Fr} if Fr is not None else {"Fr_ratio": Fr_ratio}
        params.update({k: _as_float(k, v) for k, v in froude.items()})
        convention = _check_convention(i1_convention)
        d = _core.dimensionless_from_ratios(
            {**params, "CT1": chute.ct0, "CT3": payload.ct0}, convention
        )
        inputs: dict[str, Any] = {**params, "i1_convention": convention}
        inputs.update(aero_parachute=chute, aero_payload=payload)
        lags = _lags(inputs, tau1, tau3, lag)
        return cls._build("ratios", inputs, d, chute, payload, convention, None, lags=lags)

    @classmethod
    def from_physical(
        cls,
        *,
        m1: float,
        m3: float,
        I1: float,
        I3: float,
        ma: float,
        Ia: float,
        D1: float,
        D3: float,
        L1: float,
        L2: float,
        L3: float,
        L4: float,
        rho: float,
        g: float = STANDARD_GRAVITY,
        CNa1: float | None = None,
        CT1: float | None = None,
        CNa3: float | None = None,
        CT3: float | None = None,
        aero_parachute: AeroModel | None = None,
        aero_payload: AeroModel | None = None,
        tau1: float = 0.0,
        tau3: float = 0.0,
        lag: LagForm = "first_order",
        tau_unit: LagUnit = "tstar",
    ) -> System:
        """A system from physical quantities in SI units (Eq. 14).

        The descent speed C0 follows from the equilibrium
        (m1 + m3) g = ½ ρ C0² (A1 C_T1 + A3 C_T3), with A = π D²/4. i1 is computed
        straight from Eq. 14, so it is the "consistent" convention.

        Parameters
        ----------
        m1, m3 : float
            Parachute and payload masses, kg, > 0.
        I1, I3 : float
            Their transverse moments of inertia about their CGs, kg m², > 0.
        ma, Ia : float
            The parachute's apparent mass (kg) and apparent inertia (kg m²), >= 0.
        D1, D3 : float
            Reference diameters, m, > 0.
        L1, L2, L3 : float
            Parachute CG to riser attachment, riser length, payload attachment to payload
            CG, m, each > 0.
        L4 : float
            Payload CG to its centre of pressure, m, positive ahead of the CG (toward the
            direction of descent), negative behind it.
        rho : float
            Air density, kg/m³, > 0.
        g : float, default 9.80665
            Gravitational acceleration, m/s², > 0.
        CNa1, CT1, CNa3, CT3, aero_parachute, aero_payload
            The aerodynamics, as in :meth:`from_ratios`.
        tau1, tau3 : float, default 0
            The equivalent time lags of the parachute and the payload, >= 0, in the unit
            ``tau_unit``.
        lag : {"first_order", "delay"}, default "first_order"
            The lags' form.
        tau_unit : {"tstar", "seconds", "diameters"}, default "tstar"
            The unit of tau1 and tau3: dimensionless t* = C0 t / L; seconds; or body
            diameters travelled, τj = k Dj / C0 s, the usual way of quoting a lag. Stored
            as given; ``system.tau1`` and ``system.tau3`` are in t* (:func:`lag_in_tstar`).

        Examples
        --------
        A canopy lag of one diameter travelled:

        >>> import parastab as ps
        >>> s = ps.System.from_physical(m1=10.0, m3=100.0, I1=5.0, I3=20.0, ma=5.0, Ia=2.0,
        ...     D1=8.0, D3=0.5, L1=4.0, L2=10.0, L3=0.5, L4=0.2, rho=1.2, CNa1=0.5, CT1=0.8,
        ...     CNa3=1.0, CT3=0.5, tau1=1.0, tau_unit="diameters")
        >>> round(s.tau1, 6)  # k D1 / L = 8 / 14.5
        0.551724
        """
        chute = _with_linear_terms("parachute", aero_parachute, CNa1, CT1)
        payload = _with_linear_terms("payload", aero_payload, CNa3, CT3)
        given = {"m1": m1, "m3": m3, "I1": I1, "I3": I3, "ma": ma, "Ia": Ia, "D1": D1}
        given.update({"D3": D3, "L1": L1, "L2": L2, "L3": L3, "L4": L4, "rho": rho, "g": g})
        params = {k: _as_float(k, v) for k, v in given.items()}
        d, c0 = _core.dimensionless_from_physical({**params, "CT1": chute.ct0, "CT3": payload.ct0})
        inputs: dict[str, Any] = {**params, "aero_parachute": chute, "aero_payload": payload}
        unit = cast("LagUnit", check_choice("tau_unit", tau_unit, _LAG_UNITS))
        t1, t3, form = _lags(inputs, tau1, tau3, lag)
        if unit != "tstar":
            inputs["tau_unit"] = unit
            length = params["L1"] + params["L2"] + params["L3"]
            t1 = lag_in_tstar(t1, unit, C0=c0, L=length, D=params["D1"], name="tau1")
            t3 = lag_in_tstar(t3, unit, C0=c0, L=length, D=params["D3"], name="tau3")
        lags = (t1, t3, form)
        return cls._build("physical", inputs, d, chute, payload, "consistent", c0, lags=lags)

    @classmethod
    def from_dimensionless(
        cls,
        *,
        k1: float,
        i1: float,
        k3: float,
        i3: float,
        r1: float,
        r2: float,
        r3: float,
        r4: float,
        rA: float,
        r1g: float,
        CT0: float | None = None,
        CNa1: float | None = None,
        CT1: float | None = None,
        CNa3: float | None = None,
        CT3: float | None = None,
        aero_parachute: AeroModel | None = None,
        aero_payload: AeroModel | None = None,
        equilibrium: bool = True,
        tau1: float = 0.0,
        tau3: float = 0.0,
        lag: LagForm = "first_order",
    ) -> System:
        """A system from the dimensionless set of Eq. 14 itself.

        r1 + r2 + r3 must be 1, and r3g = 1 − r1g. CT0 defaults to C_T1(0) + rA C_T3(0),
        the value steady vertical descent requires; if given it must equal that, unless
        ``equilibrium=False``: then CT0 is free, steady descent is no longer an equilibrium
        and the linear analysis does not apply (free fall, studies of other trims).
        ``tau1``, ``tau3`` and ``lag`` as in :meth:`from_ratios`.
        """
        equilibrium = check_bool("equilibrium", equilibrium)
        chute = _with_linear_terms("parachute", aero_parachute, CNa1, CT1)
        payload = _with_linear_terms("payload", aero_payload, CNa3, CT3)
        given = {"k1": k1, "i1": i1, "k3": k3, "i3": i3, "r1": r1, "r2": r2, "r3": r3}
        given.update({"r4": r4, "rA": rA, "r1g": r1g})
        params = {k: _as_float(k, v) for k, v in given.items()}
        inputs: dict[str, Any] = dict(params)
        if CT0 is None:
            ct0 = chute.ct0 + params["rA"] * payload.ct0
        else:
            ct0 = inputs["CT0"] = _as_float("CT0", CT0)
        d = {**params, "r3g": 1.0 - params["r1g"], "CT0": ct0}
        inputs.update(aero_parachute=chute, aero_payload=payload)
        if not equilibrium:
            inputs["equilibrium"] = False
        lags = _lags(inputs, tau1, tau3, lag)
        return cls._build(
            "dimensionless", inputs, d, chute, payload, "consistent", None, equilibrium, lags
        )

    # --- derived values -------------------------------------------------------------

    @property
    def reference_riser_force(self) -> float:
        """f0 = C_T1 − r1g·CT0, the riser force in steady vertical descent."""
        return self._derived["f0"]

    @property
    def symbols(self) -> Mapping[str, float]:
        """The aerodynamic paper symbols CNa1, CT1, CNa3, CT3 (slopes and values at α = 0)."""
        return MappingProxyType({k: self._derived[k] for k in _AERO_SYMBOLS})

    # --- copies and serialisation ---------------------------------------------------

    def replace(self, **changes: Any) -> System:
        """A copy with some inputs changed, through the same entry point.

        Accepts the keyword arguments of that entry point. CNa1, CT1, CNa3 and CT3 set the
        linear terms of the current models. Giving Fr drops Fr_ratio, and vice versa.
        """
        accepted = inspect.signature(_ENTRY[self.kind]).parameters
        unknown = sorted(set(changes) - set(accepted))
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {unknown} for System.from_{self.kind}; "
                f"replace accepts {sorted(accepted)}"
            )
        inputs = dict(self.inputs)
        if "Fr" in changes:
            inputs.pop("Fr_ratio", None)
        if "Fr_ratio" in changes:
            inputs.pop("Fr", None)
        inputs.update(changes)
        return _ENTRY[self.kind](**inputs)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-ready) that :meth:`from_dict` turns back into this system."""
        inputs = {
            k: (v.to_dict() if isinstance(v, (Linear, Polynomial, Table)) else v)
            for k, v in self.inputs.items()
        }
        return {"kind": self.kind, "inputs": inputs}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> System:
        """Rebuild a system from :meth:`to_dict`'s output."""
        if not isinstance(data, Mapping):
            raise ParameterError(
                f"data = {data!r} is out of range; it must be a mapping with 'kind' and "
                "'inputs', as System.to_dict() returns"
            )
        kind = data.get("kind")
        if not isinstance(kind, str) or kind not in _ENTRY:
            raise ParameterError(
                f"kind = {kind!r} is out of range; it must be one of {sorted(_ENTRY)}"
            )
        given = data.get("inputs", {})
        if not isinstance(given, Mapping):
            raise ParameterError(
                f"data['inputs'] = {given!r} is out of range; it must be a mapping of the "
                f"keyword arguments of System.from_{kind}"
            )
        inputs = dict(given)
        for key in ("aero_parachute", "aero_payload"):
            if isinstance(inputs.get(key), Mapping):
                inputs[key] = aero_from_dict(inputs[key])
        try:
            return _ENTRY[kind](**inputs)
        except TypeError as exc:
            raise ParameterError(f"data['inputs'] does not fit System.from_{kind}: {exc}") from None

    def __reduce__(self) -> tuple[Any, ...]:
        return (System.from_dict, (self.to_dict(),))

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"System is immutable; use replace({name}=...) for a changed copy")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("System is immutable")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, System):
            return NotImplemented
        return self.kind == other.kind and dict(self.inputs) == dict(other.inputs)

    def __hash__(self) -> int:
        return hash((self.kind, tuple(sorted(self.inputs.items()))))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.inputs.items())
        return f"System.from_{self.kind}({args})"


_LAG_FORMS = ("first_order", "delay")
_LAG_UNITS = ("tstar", "seconds", "diameters")


def _check_tau(name: str, value: object) -> float:
    tau = check_finite(name, value)
    if not tau >= 0.0:
        raise ParameterError(f"{name} = {tau!r} is out of range; it must be >= 0 (a time lag)")
    return tau


def _lags(
    inputs: dict[str, Any], tau1: object, tau3: object, lag: object
) -> tuple[float, float, LagForm]:
    """The checked lags; recorded in ``inputs`` only where they differ from the defaults,
    so that a system without a lag has the inputs (repr, dict, hash) it always had."""
    t1, t3 = _check_tau("tau1", tau1), _check_tau("tau3", tau3)
    form = cast("LagForm", check_choice("lag", lag, _LAG_FORMS))
    for key, value in (("tau1", t1), ("tau3", t3)):
        if value != 0.0:
            inputs[key] = value
    if form != "first_order":
        inputs["lag"] = form
    return t1, t3, form


def lag_in_tstar(
    tau: float,
    unit: LagUnit,
    *,
    C0: float | None = None,
    L: float | None = None,
    D: float | None = None,
    name: str = "tau",
) -> float:
    """A time lag in t* = C0 t / L from ``unit``: "tstar" (as it is), "seconds"
    (τ* = C0 τ / L, needs C0 in m/s and L in m) or "diameters" (k diameters D travelled,
    τ = k D / C0 s, so τ* = k D / L, needs D and L in m).

    >>> import parastab as ps
    >>> ps.lag_in_tstar(0.5, "seconds", C0=20.0, L=10.0)
    1.0
    >>> ps.lag_in_tstar(2.0, "diameters", D=5.0, L=10.0)
    1.0
    """
    tau = _check_tau(name, tau)
    unit = cast("LagUnit", check_choice("tau_unit", unit, _LAG_UNITS))
    if unit == "tstar":
        return tau
    if L is None or not (check_finite("L", L) > 0.0):
        raise ParameterError(f"L = {L!r} is out of range; converting a lag needs L > 0 (m)")
    if unit == "seconds":
        if C0 is None or not (check_finite("C0", C0) > 0.0):
            raise ParameterError(
                f"C0 = {C0!r} is out of range; converting a lag in seconds needs C0 > 0 (m/s)"
            )
        out = tau * C0 / L
    else:
        if D is None or not (check_finite("D", D) > 0.0):
            raise ParameterError(
                f"D = {D!r} is out of range; converting a lag in diameters needs D > 0 (m)"
            )
        out = tau * D / L
    if not math.isfinite(out):
        raise ParameterError(f"{name} = {tau!r} {unit} is out of range: {out!r} in t*")
    return out


def _check_convention(value: object) -> I1Convention:
    return cast("I1Convention", check_choice("i1_convention", value, ("paper", "consistent")))


_ENTRY: dict[str, Callable[..., System]] = {
    "ratios": System.from_ratios,
    "physical": System.from_physical,
    "dimensionless": System.from_dimensionless,
}


def paper_sample(
    aero: Literal["linear", "cubic"] = "linear",
    *,
    i1_convention: I1Convention = "paper",
    **overrides: Any,
) -> System:
    """Wolf's sample system (Eqs. 32–33) with Fr = 19.7 and the printed i1 formula.

    Parameters
    ----------
    aero : {"linear", "cubic"}
        "linear" (Eq. 28) uses C_Nα1 = 0.1, the paper's baseline. "cubic" uses Eq. 36,
        whose linear terms are the modified parachute's: CNa1 = CT1 = CNa3 = 1.0 and
        CT3 = 0.5; overrides of those symbols set the cubic's linear terms.
    i1_convention : {"paper", "consistent"}, default "paper"
        The form of i1; "paper" reproduces Eq. 34 (docs/theory.md §3.6).
    **overrides : float
        Paper symbols (CNa1, CT1, rA, Bm, Bi, r1g, rD1, r21, CI1, CNa3, CT3, r4T, r3T, rD3,
        CI3) and Fr or Fr_ratio; and the lags tau1, tau3 (in t*) and lag, as in
        :meth:`System.from_ratios`.

    Examples
    --------
    >>> import parastab as ps
    >>> round(ps.paper_sample(CNa1=1.0).Fr, 1)
    19.7
    """
    allowed = {*_sample.PAPER_SAMPLE_RATIOS, "Fr", "Fr_ratio", "tau1", "tau3", "lag"}
    unknown = sorted(set(overrides) - allowed)
    if unknown:
        raise ParameterError(
            f"unknown paper symbol(s) {unknown}; paper_sample accepts {sorted(allowed)}"
        )
    check_choice("aero", aero, ("linear", "cubic"))
    p: dict[str, Any] = dict(_sample.PAPER_SAMPLE_RATIOS)
    if aero == "cubic":
        p.update(_sample.CUBIC_LINEAR_TERMS)
    if "Fr_ratio" not in overrides:
        p["Fr"] = _sample.PAPER_SAMPLE_FR
    p.update(overrides)
    if aero == "cubic":
        # Finite here, so that a bad CNa1 is named, not the polynomial's cn[0].
        sym = {
            k: (check_slope if k.startswith("CNa") else check_finite)(k, p.pop(k))
            for k in _AERO_SYMBOLS
        }
        p["aero_parachute"] = Polynomial(
            cn=(sym["CNa1"], _sample.CUBIC_CN3_PARACHUTE),
            ct=(sym["CT1"], _sample.CUBIC_CT2_PARACHUTE),
        )
        p["aero_payload"] = Polynomial(
            cn=(sym["CNa3"], _sample.CUBIC_CN3_PAYLOAD),
            ct=(sym["CT3"], _sample.CUBIC_CT2_PAYLOAD),
        )
    return System.from_ratios(i1_convention=i1_convention, **p)
