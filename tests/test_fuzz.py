"""A fuzz of every public entry point against the input contract (issue 13).

Whatever it is given, a call either raises ``ps.ParameterError`` with a one-line message
that names the parameter at fault, or returns a result that is finite where finiteness
is promised and, where it is cheap to check, correct (against ``parastab.reference`` or
a residual). No other exception may escape: no TypeError, IndexError, AttributeError,
OverflowError, MemoryError, pyo3 PanicException, and no warning (pytest turns warnings
into errors here).

Each example starts from valid inputs and spoils none, one or two of them with values
drawn from ``BAD``: wrong types (None, strings, bools, complex numbers, lists, arrays of
the wrong shape or dtype, arbitrary objects), numpy scalars, and edge floats (NaN, ±inf,
±0, subnormals, ±1e308) and huge integers. Spans and sizes stay small, so each example
runs in milliseconds, and nothing allocates more than ~10⁴ elements.

Size: ``PARASTAB_FUZZ_EXAMPLES`` examples per test (default 25, the whole file in a few
seconds; the CLI fuzz of tests/test_cli.py reads the same variable). Runs at the default
size are derandomized, so CI sees the same examples every time; a run with the variable
set draws new ones. ``PARASTAB_FUZZ_REPORT=1`` prints the outcome counts per entry point
at the end of the module (``PARASTAB_FUZZ_REPORT=path.json`` writes them there as JSON):

    PARASTAB_FUZZ_EXAMPLES=2000 PARASTAB_FUZZ_REPORT=1 pytest tests/test_fuzz.py -s
"""

from __future__ import annotations

import collections
import contextlib
import json
import math
import os
import sys
import warnings
from collections.abc import Callable, Iterator
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import parastab as ps
from parastab import reference as ref
from parastab.reference import linear as ref_linear

from .strategies import PHYSICAL, aero_models, states, systems

FUZZ_EXAMPLES = int(os.environ.get("PARASTAB_FUZZ_EXAMPLES", "25"))
FUZZ = settings(
    max_examples=FUZZ_EXAMPLES,
    deadline=None,
    derandomize="PARASTAB_FUZZ_EXAMPLES" not in os.environ,
    suppress_health_check=list(HealthCheck),
    print_blob=True,
)

#: (entry point, outcome) -> count, over the module's run; see the module docstring.
OUTCOMES: collections.Counter[tuple[str, str]] = collections.Counter()

SAMPLE = ps.paper_sample()
FIG9 = ps.paper_sample(aero="cubic")
EPS = np.finfo(float).eps


@pytest.fixture(autouse=True, scope="module")
def _report(request: pytest.FixtureRequest) -> Iterator[None]:
    yield
    where = os.environ.get("PARASTAB_FUZZ_REPORT")
    if not where:
        return
    entries = sorted({e for e, _ in OUTCOMES})
    kinds = sorted({k for _, k in OUTCOMES})
    if where.endswith(".json"):
        counts = {e: {k: OUTCOMES[e, k] for k in kinds if OUTCOMES[e, k]} for e in entries}
        with open(where, "w") as fh:
            json.dump({"examples": FUZZ_EXAMPLES, "counts": counts}, fh)
        return
    lines = [f"\nfuzz outcomes ({FUZZ_EXAMPLES} examples per test):"]
    lines.append(f"{'entry point':44s}" + "".join(f"{k:>18s}" for k in kinds))
    for e in entries:
        lines.append(f"{e:44s}" + "".join(f"{OUTCOMES[e, k]:>18d}" for k in kinds))
    total = {k: sum(OUTCOMES[e, k] for e in entries) for k in kinds}
    lines.append(f"{'total':44s}" + "".join(f"{total[k]:>18d}" for k in kinds))
    capture = request.config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled():
        print("\n".join(lines), file=sys.stderr)


# --- the contract ------------------------------------------------------------------------


@contextlib.contextmanager
def contract(entry: str, names: Any = ()) -> Iterator[None]:
    """Run a call and its checks: a ParameterError must be one line naming one of
    ``names`` (the parameters spoilt, or that may be at fault); anything else that escapes
    fails the test. Counts the outcome under ``entry``."""
    names = [names] if isinstance(names, str) else list(names)
    global CURRENT
    CURRENT = entry
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            yield
    except ps.ParameterError as exc:
        message = str(exc)
        OUTCOMES[entry, "ParameterError"] += 1
        assert message and "\n" not in message, message
        assert not names or any(n in message for n in names), (names, message)
    except BaseException as exc:
        OUTCOMES[entry, f"fail:{type(exc).__name__}"] += 1
        raise
    else:
        OUTCOMES[entry, "accepted"] += 1


CURRENT = ""


def note(what: str) -> None:
    """Count a detail of an accepted call (a column "note:..." of the report)."""
    OUTCOMES[CURRENT, f"note:{what}"] += 1


def finite(x: Any) -> bool:
    return bool(np.all(np.isfinite(np.asarray(x))))


# --- inputs ------------------------------------------------------------------------------

EDGE_FLOATS = [
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -0.0,
    5e-324,
    -5e-324,
    1e-308,
    2.2250738585072014e-308,
    1e-300,
    1e300,
    1e308,
    -1e308,
    1.7976931348623157e308,
    -1.0,
    1.0,
]
HUGE_INTS = [0, -1, 1, 2**31, 2**53 + 1, 2**63, 2**64, 10**12, 10**30, -(10**30), 10**400]


class Opaque:
    """An object nothing should accept."""

    def __repr__(self) -> str:
        return "Opaque()"


_BAD_KINDS = st.one_of(
    st.sampled_from(EDGE_FLOATS),
    st.sampled_from(HUGE_INTS),
    st.floats(),
    st.sampled_from(EDGE_FLOATS).map(np.float64),
    st.sampled_from([math.nan, math.inf, 0.0, 1e-45, 3e38, -1.0]).map(np.float32),
    st.integers(-5, 5).map(np.int64),
    st.sampled_from([np.uint8(3), np.int32(-2), np.float16(0.5), np.longdouble(2.0)]),
    st.sampled_from(
        [None, "", "1.0", "nan", b"1", True, False, np.bool_(True), 1j, 1 + 0j, np.complex128(2)]
    ),
    st.sampled_from(
        [[], [1.0], [[1.0]], (1.0, 2.0), {}, {"a": 1}, set(), Opaque(), Fraction(1, 3)]
    ),
    st.sampled_from([np.array([]), np.zeros((2, 2)), np.array(1.0), np.array([1.0, 2.0])]),
    st.sampled_from([np.array(["a"]), np.array([True]), np.array([1 + 1j]), np.array([None])]),
)
BAD = _BAD_KINDS


def mix(*options: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    """One of ``options``, each as likely. Not ``st.one_of``: it flattens a nested one_of
    (BAD) into its branches, whose eleven then outweigh the valid ones (5,000 examples of
    stability_boundary had one valid call that way)."""
    return st.integers(0, len(options) - 1).flatmap(lambda i: options[i])


@st.composite
def spoil(
    draw: st.DrawFn, valid: dict[str, Any], most: int = 2
) -> tuple[dict[str, Any], list[str]]:
    """``valid`` with up to ``most`` of its values replaced by BAD ones; the keys spoilt."""
    kwargs = dict(valid)
    keys = sorted(kwargs)
    spoilt = draw(st.lists(st.sampled_from(keys), max_size=most, unique=True)) if keys else []
    for key in spoilt:
        kwargs[key] = draw(BAD)
    # Valid numbers spelt as numpy scalars or ints must be accepted as well.
    for key in sorted(set(keys) - set(spoilt)):
        v = kwargs[key]
        if isinstance(v, float) and draw(st.integers(0, 4)) == 0:
            kwargs[key] = np.float64(v)
        elif isinstance(v, float) and math.isfinite(v) and v == int(v) and draw(st.booleans()):
            kwargs[key] = int(v)
    return kwargs, spoilt


def maybe(valid: st.SearchStrategy[Any], bad_odds: int = 4) -> st.SearchStrategy[Any]:
    """Mostly ``valid``, one time in ``bad_odds`` a BAD value."""
    return mix(*([valid] * (bad_odds - 1)), BAD)


@st.composite
def bad_state(draw: st.DrawFn, n: int = 24) -> Any:
    """A state vector: valid, or spoilt in one entry, in its shape or in its dtype."""
    y = (
        draw(states())
        if n == 24
        else np.array(draw(st.lists(st.floats(-1, 1), min_size=n, max_size=n)))
    )
    kind = draw(st.sampled_from(["valid"] * 4 + ["entry", "shape", "dtype", "junk", "list"]))
    if kind == "entry":
        out = list(y)
        out[draw(st.integers(0, n - 1))] = draw(BAD)
        return out
    if kind == "shape":
        return draw(
            st.sampled_from(
                [y[:-1], np.r_[y, 0.0], y.reshape(1, -1), np.array([]), y[0], np.tile(y, (2, 1))]
            )
        )
    if kind == "dtype":
        return draw(
            st.sampled_from(
                [y.astype(np.float32), y + 0j, y + 1j, y.astype(object), y.astype(int), y > 0]
            )
        )
    if kind == "junk":
        return draw(BAD)
    if kind == "list":
        return y.tolist()
    return y


# Valid inputs of the three entry points, around the paper sample.
RATIOS = dict(SAMPLE.inputs)
RATIOS.pop("aero_parachute")
RATIOS.pop("aero_payload")
RATIOS.update(SAMPLE.symbols)
DIMENSIONLESS = {k: v for k, v in SAMPLE.dimensionless.items() if k not in ("r3g", "CT0")} | {
    "CNa1": 0.1,
    "CT1": SAMPLE.symbols["CT1"],
    "CNa3": SAMPLE.symbols["CNa3"],
    "CT3": SAMPLE.symbols["CT3"],
}


@st.composite
def scaled(draw: st.DrawFn, base: dict[str, Any], positive: set[str]) -> dict[str, Any]:
    """``base`` with its numbers scaled by factors in [0.5, 2] (the valid neighbourhood)."""
    out = {}
    for k, v in base.items():
        out[k] = v * draw(st.floats(0.5, 2.0)) if isinstance(v, float) and k in positive else v
    return out


#: Derived values a rejection may name instead of the input that produced them.
DERIVED = [*SAMPLE.dimensionless, "Fr", "Fr_m", "C0", "f0", "riser force", "parachute", "payload"]
DERIVED += [f"G{i}" for i in range(1, 16)]
# The core's check of the model itself at its two test states (steady descent and a
# disturbed state), which no single input drives.
DERIVED += ["derived value right-hand side"]


def check_system(system: ps.System, spoilt: dict[str, Any]) -> None:
    """An accepted system evaluates to finite numbers: its derived values and its model at
    the reference and a pitched state, equal to the reference's."""
    derived = [*system.dimensionless.values(), system.Fr, system.Fr_m, system.reference_riser_force]
    y = ps.pitched_state(system, 3.0)
    try:
        got = ps.rhs(system, y)
    except ps.ParameterError:  # "the model is not finite there": this system's fault
        got = np.full(24, math.nan)
    ok = finite(derived) and finite(got) and finite(list(system.symbols.values()))
    if not ok:
        raise AssertionError(f"accepted system does not evaluate to finite numbers: {system!r}")
    if not well_conditioned(system):
        # Inertias or lengths many orders apart: the two eliminations of the constraint
        # (Rust's in riser axes, the reference's LU of all 13 unknowns) round differently
        # there, and neither is a reference for the other. Finite is all that is checked.
        note("finite-only(ill-conditioned)")
        return
    want = ref.rhs(system, y)
    scale = max(float(np.max(np.abs(want))), 1e-300)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * scale)


def well_conditioned(system: ps.System) -> bool:
    values = np.abs([v for v in system.dimensionless.values() if v != 0])
    return bool(np.all((values > 1e-6) & (values < 1e6)) and system.Fr < 1e6)


# --- systems -----------------------------------------------------------------------------


@FUZZ
@given(st.data())
def test_fuzz_from_ratios(data: st.DataObject) -> None:
    valid = data.draw(scaled(RATIOS, {"rA", "r21", "rD1", "CI1", "rD3", "CI3", "Fr"}))
    kwargs, spoilt = data.draw(spoil(valid))
    if data.draw(st.integers(0, 5)) == 0:
        kwargs["Fr_ratio"] = data.draw(maybe(st.floats(0.5, 3.0)))
        spoilt.append("Fr_ratio")
    if data.draw(st.integers(0, 3)) == 0:
        kwargs["aero_parachute"] = data.draw(maybe(aero_models()))
        spoilt.append("aero_parachute")
    with contract("System.from_ratios", [*spoilt, *DERIVED]):
        system = ps.System.from_ratios(**kwargs)
        check_system(system, kwargs)


@FUZZ
@given(st.data())
def test_fuzz_from_physical(data: st.DataObject) -> None:
    valid = data.draw(scaled(PHYSICAL, set(PHYSICAL) - {"L4"}))
    kwargs, spoilt = data.draw(spoil(valid))
    with contract("System.from_physical", [*spoilt, *DERIVED]):
        system = ps.System.from_physical(**kwargs)
        check_system(system, kwargs)


@FUZZ
@given(st.data())
def test_fuzz_from_dimensionless(data: st.DataObject) -> None:
    valid = data.draw(scaled(DIMENSIONLESS, {"k1", "i1", "k3", "i3", "rA"}))
    kwargs, spoilt = data.draw(spoil(valid))
    if data.draw(st.integers(0, 4)) == 0:
        kwargs["equilibrium"] = data.draw(BAD | st.booleans())
        kwargs["CT0"] = data.draw(maybe(st.floats(0.5, 3.0)))
        spoilt += ["equilibrium", "CT0"]
    with contract("System.from_dimensionless", [*spoilt, "r1 + r2 + r3", *DERIVED]):
        system = ps.System.from_dimensionless(**kwargs)
        check_system(system, kwargs)


SYMBOLS = [
    "CNa1",
    "CT1",
    "rA",
    "Bm",
    "Bi",
    "r1g",
    "rD1",
    "r21",
    "CI1",
    "CNa3",
    "CT3",
    "r4T",
    "r3T",
    "rD3",
    "CI3",
    "Fr",
    "Fr_ratio",
]


@FUZZ
@given(
    st.dictionaries(st.sampled_from([*SYMBOLS, "nope"]), BAD | st.floats(0.01, 2.0), max_size=3),
    maybe(st.sampled_from(["linear", "cubic"])),
    maybe(st.sampled_from(["paper", "consistent"])),
    st.booleans(),
)
def test_fuzz_paper_sample_and_replace(
    overrides: dict[str, Any], aero: Any, convention: Any, replace: bool
) -> None:
    names = [*overrides, "aero", "i1_convention", "unknown", *DERIVED]
    if replace:
        with contract("System.replace", names):
            check_system(FIG9.replace(**overrides), overrides)
    else:
        with contract("paper_sample", names):
            check_system(ps.paper_sample(aero, i1_convention=convention, **overrides), overrides)


@FUZZ
@given(st.data())
def test_fuzz_from_dict(data: st.DataObject) -> None:
    base = data.draw(st.sampled_from([SAMPLE, FIG9, ps.System.from_physical(**PHYSICAL)])).to_dict()
    kind = data.draw(st.sampled_from(["valid", "data", "kind", "inputs", "value", "extra", "aero"]))
    names = ["data", "kind", "inputs"]
    d: Any = base
    if kind == "data":
        d = data.draw(BAD)
    elif kind == "kind":
        d["kind"] = data.draw(BAD | st.sampled_from(["Ratios", "physical"]))
    elif kind == "inputs":
        d["inputs"] = data.draw(BAD)
    elif kind == "value":
        key = data.draw(st.sampled_from(sorted(d["inputs"])))
        d["inputs"][key] = data.draw(BAD)
        names.append(key)
    elif kind == "extra":
        key = data.draw(st.sampled_from(["zz", "CNa1", "Fr_ratio", "equilibrium"]))
        d["inputs"][key] = data.draw(BAD)
        names += [key, "Fr"]
    elif kind == "aero":
        key = data.draw(st.sampled_from(["aero_parachute", "aero_payload"]))
        d["inputs"][key] = data.draw(
            BAD
            | st.sampled_from(
                [{"kind": "table"}, {"kind": "linear", "cn_alpha": 1.0}, {"kind": BAD}]
            )
        )
        names += [key, "kind", "cn_alpha", "ct", "alpha", "cn", "table", "linear", "polynomial"]
    with contract("System.from_dict", [*names, *DERIVED]):
        system = ps.System.from_dict(d)
        check_system(system, dict(d["inputs"]))
        assert ps.System.from_dict(system.to_dict()) == system


# --- coefficient models, distributions, events ------------------------------------------


def coefficient_list(lo: float, hi: float, min_size: int, max_size: int) -> st.SearchStrategy[Any]:
    items = st.floats(lo, hi)
    return mix(
        st.lists(items, min_size=min_size, max_size=max_size),
        st.lists(maybe(items, 6), min_size=0, max_size=max_size),
        BAD,
    )


@FUZZ
@given(st.data())
def test_fuzz_aero_models(data: st.DataObject) -> None:
    kind = data.draw(st.sampled_from(["Linear", "Polynomial", "Table"]))
    if kind == "Linear":
        args = {
            "cn_alpha": data.draw(maybe(st.floats(-1, 2))),
            "ct": data.draw(maybe(st.floats(0.2, 1.5))),
        }
        build: Callable[[], Any] = lambda: ps.aero.Linear(**args)  # noqa: E731
    elif kind == "Polynomial":
        args = {
            "cn": data.draw(coefficient_list(-3, 3, 1, 4)),
            "ct": data.draw(coefficient_list(0.2, 2, 1, 4)),
        }
        build = lambda: ps.aero.Polynomial(**args)  # noqa: E731
    else:
        n = data.draw(st.integers(2, 8))
        alpha = np.linspace(0, data.draw(st.sampled_from([math.pi, 1.0])), n).tolist()
        cn = [0.0, *data.draw(st.lists(st.floats(-1, 2), min_size=n - 1, max_size=n - 1))]
        ct = [0.9, *data.draw(st.lists(st.floats(-1, 1.5), min_size=n - 1, max_size=n - 1))]
        args = {"alpha": alpha, "cn": cn, "ct": ct}
        key = data.draw(st.sampled_from(["alpha", "cn", "ct", None]))
        if key is not None:
            how = data.draw(st.sampled_from(["entry", "whole", "huge"]))
            if how == "entry":
                args[key][data.draw(st.integers(0, n - 1))] = data.draw(BAD)
            elif how == "huge":
                args[key] = [v * 1e300 for v in args[key]]
            else:
                args[key] = data.draw(BAD)
        build = lambda: ps.aero.Table(**args)  # noqa: E731
    with contract(f"aero.{kind}", [*args, "C_N", "C_T", "cn_alpha0"]):
        model = build()
        assert finite([model.cn_alpha0, model.ct0])
        if model.ct0 > 0.05:
            # Any accepted model (its C_T(0) positive) builds a system that evaluates.
            try:
                system = SAMPLE.replace(aero_parachute=model)
            except ps.ParameterError as exc:
                assert any(n in str(exc) for n in ["aero_parachute", "CT1", *DERIVED]), str(exc)
            else:
                y = ps.pitched_state(system, 20.0)
                try:
                    got = ps.rhs(system, y)
                except ps.ParameterError:  # the model is not finite: the model's fault
                    got = np.full(24, math.nan)
                assert finite(got), (model, got)


@FUZZ
@given(st.data())
def test_fuzz_distributions(data: st.DataObject) -> None:
    if data.draw(st.booleans()):
        kwargs, spoilt = data.draw(
            spoil({"mean": data.draw(st.floats(-10, 10)), "std": data.draw(st.floats(0.01, 5))})
        )
        entry, build = "dist.Normal", ps.dist.Normal
    else:
        low = data.draw(st.floats(-10, 10))
        kwargs, spoilt = data.draw(spoil({"low": low, "high": low + data.draw(st.floats(0.01, 5))}))
        entry, build = "dist.Uniform", ps.dist.Uniform  # type: ignore[assignment]
    with contract(entry, [*spoilt, "high", "std"]):
        dist = build(**kwargs)
        values = dist.ppf(np.array([1e-12, 0.25, 0.5, 0.75, 1 - 1e-12]))
        assert finite(values) and np.all(np.diff(values) >= 0)


@FUZZ
@given(st.data())
def test_fuzz_events(data: st.DataObject) -> None:
    kind = data.draw(st.sampled_from(["divergence", "angle", "riser_slack", "ground"]))
    terminal = data.draw(maybe(st.booleans()))
    kwargs: dict[str, Any] = {"terminal": terminal}
    if kind in ("divergence", "angle"):
        kwargs["degrees"] = data.draw(maybe(st.floats(0.1, 89.0)))
    if kind == "angle":
        kwargs["state"] = data.draw(maybe(st.sampled_from(["th1", "th3", "phi2", "psi1", "u1"])))
    if kind == "ground":
        kwargs["altitude"] = data.draw(maybe(st.floats(0.1, 1e4)))
    with contract(f"events.{kind}", list(kwargs)):
        event = getattr(ps.events, kind)(**kwargs)
        assert isinstance(event, ps.events.Event) and math.isfinite(event.value)
        assert isinstance(event.terminal, bool)


# --- the model at a state ----------------------------------------------------------------


def any_system() -> st.SearchStrategy[Any]:
    return mix(systems(), systems(), systems(), st.just(FIG9), BAD)


@FUZZ
@given(
    any_system(),
    bad_state(),
    st.sampled_from(["rhs", "riser_force", "constraint_residual", "jacobian"]),
)
def test_fuzz_model_at_a_state(system: Any, y: Any, entry: str) -> None:
    with contract(entry, ["system", "y"]):
        got = getattr(ps, entry)(system, y)
        y = np.asarray(y, dtype=float)
        if entry == "rhs":
            want = ref.rhs(system, y)
            assert finite(got) and got.shape == (24,)
            np.testing.assert_allclose(
                got, want, rtol=0, atol=1e-10 * max(np.max(np.abs(want)), 1e-300)
            )
        elif entry == "riser_force":
            want = ref.riser_force(system, y)
            scale = max(np.max(np.abs(ref.rhs(system, y))), abs(want), 1.0)
            assert math.isfinite(got) and abs(got - want) <= 1e-10 * scale
        elif entry == "constraint_residual":
            assert finite(got) and got.shape == (3,)
            np.testing.assert_allclose(
                got,
                ref.constraint_residual(system, y),
                rtol=0,
                atol=1e-12 * max(1.0, np.max(np.abs(y))),
            )
        else:
            assert got.shape == (21, 21)
            assert finite(got)


@FUZZ
@given(any_system(), maybe(st.floats(-89.9, 89.9)), st.booleans())
def test_fuzz_pitched_and_reference_state(system: Any, degrees: Any, pitched: bool) -> None:
    if pitched:
        with contract("pitched_state", ["system", "degrees"]):
            y = ps.pitched_state(system, degrees)
            assert finite(y) and y.shape == (24,)
            assert np.max(np.abs(ps.constraint_residual(system, y))) < 1e-14
    else:
        with contract("reference_state", ["system"]):
            y = ps.reference_state(system)
            dy = ps.rhs(system, y)
            assert finite(dy) and np.max(np.abs(dy[:21])) < 1e-12 and dy[23] == 1.0


# --- linear analysis ---------------------------------------------------------------------


def linear_system() -> st.SearchStrategy[Any]:
    dim = st.builds(
        lambda eq: ps.System.from_dimensionless(
            **DIMENSIONLESS, CT0=None if eq else 2.0, equilibrium=eq
        ),
        st.booleans(),
    )
    return mix(systems(), systems(), st.just(SAMPLE), st.just(FIG9), dim, BAD)


@FUZZ
@given(linear_system(), st.data())
def test_fuzz_linear_analysis_and_its_methods(system: Any, data: st.DataObject) -> None:
    with contract("linear_analysis", ["system", "equilibrium"]):
        lin = ps.linear_analysis(system)
        want = ref_linear.linear_analysis(system)
        assert finite([lin.lambda_p, *lin.G, *lin.polynomial]) and finite(lin.roots)
        # The same polynomial as the reference's, and roots of it to rounding (backward
        # error): a comparison of the roots themselves would fail at multiple roots,
        # which no solver gets better than eps^(1/m).
        np.testing.assert_allclose(lin.G, want.G, rtol=1e-12, atol=1e-12 * np.max(np.abs(want.G)))
        scale = np.max(np.abs(want.polynomial))
        np.testing.assert_allclose(lin.polynomial, want.polynomial, rtol=0, atol=1e-10 * scale)
        if backward_error(np.asarray(lin.polynomial), lin.roots).max() > 1e-12:
            raise AssertionError(f"roots of {lin.polynomial} are not roots: {lin.roots}")
        assert lin.lambda_p == np.max(lin.roots.real)
    if "lin" not in locals() or not isinstance(system, ps.System):
        return
    with contract("LinearAnalysis.modes/damp"):
        wn, zeta, poles = lin.damp()
        # ζ = −1 at a root λ = 0 (C_Nα1 = C_Nα3 = 0 has one), NaN before.
        assert finite(wn) and finite(poles) and finite(zeta)
        assert np.all(zeta[wn == 0] == -1.0)
        modes = lin.modes
        assert len(modes) == 7 and finite(modes["natural_frequency"])
    t = data.draw(
        mix(
            st.lists(st.floats(-50, 50), min_size=1, max_size=5),
            st.lists(maybe(st.floats(0, 50), 5), max_size=5),
            st.sampled_from([[1e9], [1e308], [-1e308]]),
            BAD,
        )
    )
    x0 = data.draw(bad_state(7))
    which = data.draw(st.sampled_from(["response", "general_solution"]))
    if which == "response":
        with contract("LinearAnalysis.response", ["t", "x0"]):
            x = lin.response(t, x0)
            assert finite(x) and x.shape == (7, np.atleast_1d(t).size), (t, x.shape)
        return
    with contract("LinearAnalysis.general_solution", ["x0", "defective"]):
        sol = lin.general_solution(x0)
        assert finite(sol.amplitudes)
    if "sol" not in locals():
        return
    with contract("GeneralSolution.evaluate", ["t", "x0"]):
        x = sol.evaluate(t)
        assert finite(x) and x.shape == (7, np.atleast_1d(t).size)
        # The modal sum is the matrix exponential's response.
        if x.size:
            # Within the modal form's conditioning, κ(V) eps (it is refused past κ = 1e10).
            kappa = np.linalg.cond(np.linalg.eig(lin.state_matrix)[1])
            scale = max(1.0, float(np.max(np.abs(x))), float(np.max(np.abs(sol.x0))))
            tol = max(1e-8, 1e3 * kappa * EPS) * scale
            np.testing.assert_allclose(x, lin.response(t, sol.x0), rtol=0, atol=tol)
    state = data.draw(
        maybe(st.sampled_from([*ps.LINEAR_STATE_NAMES, 0, 6, np.int64(3), 7, -1, "th9"]))
    )
    with contract("GeneralSolution.terms", ["state"]):
        terms = sol.terms(state)
        assert terms and all(finite([m.sigma, m.omega, m.A, m.B]) for m in terms)


def symbol_arrays() -> st.SearchStrategy[dict[str, Any]]:
    values = mix(
        st.floats(0.02, 1.5),
        st.lists(st.floats(0.02, 1.5), min_size=0, max_size=6),
        st.lists(st.lists(st.floats(0.02, 1.5), min_size=2, max_size=2), min_size=1, max_size=3),
        st.lists(maybe(st.floats(0.02, 1.5), 6), min_size=1, max_size=4),
        BAD,
    )
    return st.dictionaries(st.sampled_from([*SYMBOLS, "zz"]), values, max_size=3)


@FUZZ
@given(
    symbol_arrays(),
    maybe(st.none() | st.integers(1, 4)),
    maybe(st.sampled_from(["paper", "consistent"]), 8),
    st.booleans(),
)
def test_fuzz_lambda_p_and_roots_batch(
    arrays: dict[str, Any], n_threads: Any, convention: Any, roots: bool
) -> None:
    entry = "roots_batch" if roots else "lambda_p"
    with contract(
        entry, [*arrays, "n_threads", "i1_convention", "unknown", "broadcast", "shape", *DERIVED]
    ):
        out = getattr(ps, entry)(n_threads=n_threads, i1_convention=convention, **arrays)
        assert finite(out)
        if out.size:
            # The first element is the analysis of that system.
            first = {k: float(np.asarray(v, dtype=float).ravel()[0]) for k, v in arrays.items()}
            lin = ps.linear_analysis(ps.paper_sample(i1_convention=convention, **first))
            got = out.reshape(-1, 7)[0] if roots else out.ravel()[0]
            want = lin.roots if roots else lin.lambda_p
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def backward_error(a: np.ndarray, roots: np.ndarray) -> np.ndarray:
    """|p(z)| / Σ|a_k||z|^k at each root: ~eps for a backward-stable solver.

    Past the unit circle both sides are divided by z^n (the reversed polynomial at 1/z),
    so roots near 1e100 do not overflow the check itself. A value past 1e-13 is evaluated
    again exactly, in rationals: with subnormal terms (2z⁷ + 5e-324 at |z| = 6e-47) the
    float evaluation itself is wrong."""
    z = roots.astype(complex)
    out = np.zeros(z.shape)
    with np.errstate(all="ignore"):
        for k, zk in enumerate(z.ravel()):
            c, w = (a, zk) if abs(zk) <= 1 else (a[::-1], 1 / zk)
            p = np.polyval(c.astype(complex), w)
            s = np.polyval(np.abs(c), abs(w))
            out.flat[k] = abs(p) / s if s > 0 else 0.0
            if not out.flat[k] <= 1e-13:
                out.flat[k] = exact_backward_error(a, complex(zk))
    return out


def exact_backward_error(a: np.ndarray, z: complex) -> float:
    """backward_error in exact rational arithmetic (z's parts as given)."""
    x, y = Fraction(z.real), Fraction(z.imag)
    re, im = Fraction(0), Fraction(0)
    for c in a:
        re, im = re * x - im * y + Fraction(float(c)), re * y + im * x
    r2 = x * x + y * y
    # S(|z|)² ≥ the sum of squares of the terms; compare squares to stay rational.
    p2 = re * re + im * im
    s = Fraction(0)
    r = Fraction(math.sqrt(float(r2))) if r2 else Fraction(0)
    for c in a:
        s = s * r + abs(Fraction(float(c)))
    return math.sqrt(float(p2 / (s * s))) if s else 0.0


@st.composite
def coefficients(draw: st.DrawFn) -> Any:
    kind = draw(st.sampled_from(["moderate", "moderate", "graded", "batch", "bad"]))
    if kind == "moderate":
        a = np.array(draw(st.lists(st.floats(-10, 10), min_size=8, max_size=8)))
        a[0] = draw(st.floats(0.1, 10))
        return a
    if kind == "graded":
        exps = draw(st.lists(st.integers(-30, 30), min_size=8, max_size=8))
        signs = draw(st.lists(st.sampled_from([-1.0, 0.0, 1.0]), min_size=8, max_size=8))
        a = np.array([s * 10.0**e for s, e in zip(signs, exps, strict=True)])
        a[0] = 10.0 ** exps[0]
        return a
    if kind == "batch":
        n = draw(st.integers(0, 5))
        return (
            np.array(
                draw(
                    st.lists(
                        st.lists(st.floats(-5, 5), min_size=8, max_size=8), min_size=n, max_size=n
                    )
                )
            ).reshape(n, 8)
            + np.eye(8)[0]
        )
    return draw(bad_state(8))


@FUZZ
@given(coefficients(), maybe(st.none() | st.integers(1, 4), 8))
def test_fuzz_polynomial_roots(a: Any, n_threads: Any) -> None:
    with contract("polynomial_roots", ["coefficients", "n_threads", "polynomial"]):
        roots = ps.polynomial_roots(a, n_threads=n_threads)
        arr = np.asarray(a, dtype=float)
        assert roots.shape == (*arr.shape[:-1], 7) and finite(roots)
        for row, z in zip(arr.reshape(-1, 8), roots.reshape(-1, 7), strict=True):
            err = backward_error(row, z)
            assert err.max() <= 1e-12, (row, z, err)


# --- boundaries and maps -----------------------------------------------------------------


@FUZZ
@given(
    mix(
        st.just(SAMPLE),
        st.just(SAMPLE.replace(CNa1=1.0)),
        st.just(ps.System.from_physical(**PHYSICAL)),
        BAD,
    ),
    maybe(st.sampled_from(["CNa1", "r1g", "CT3", "m1", "zz"])),
    mix(
        st.tuples(st.floats(0.05, 0.5), st.floats(0.6, 1.5)),
        st.tuples(BAD, st.floats(0.6, 1.5)),
        BAD,
    ),
    maybe(st.integers(3, 12)),
    maybe(st.sampled_from([1e-9, 1e-6])),
)
def test_fuzz_stability_boundary(
    system: Any, name: Any, bounds: Any, n_grid: Any, xtol: Any
) -> None:
    # A grid point out of its parameter's range is named as that parameter ("m1 = 0.0").
    names = ["system", "name", "bounds", "n_grid", "xtol", "parameter", str(name), *DERIVED]
    with contract("stability_boundary", names):
        roots = ps.stability_boundary(system, name, bounds, n_grid=n_grid, xtol=xtol)
        assert finite(roots)
        assert np.all((roots >= bounds[0]) & (roots <= bounds[1]))


@FUZZ
@given(
    mix(st.just(SAMPLE), st.just(ps.System.from_physical(**PHYSICAL)), BAD),
    mix(
        st.tuples(
            st.sampled_from(["CNa1", "r1g", "m1", "zz"]), st.lists(st.floats(0.02, 1.0), max_size=4)
        ),
        BAD,
        st.tuples(BAD, BAD),
    ),
    mix(
        st.tuples(
            st.sampled_from(["CNa3", "rA", "m3", "CNa1"]),
            st.lists(maybe(st.floats(0.05, 1.0), 6), max_size=3),
        ),
        BAD,
    ),
)
def test_fuzz_lambda_p_map(system: Any, x: Any, y: Any) -> None:
    axes = [str(a[0]) for a in (x, y) if isinstance(a, tuple) and a]
    with contract("lambda_p_map", ["system", "x", "y", "parameter", "different", *axes, *DERIVED]):
        out = ps.lambda_p_map(system, x, y)
        assert finite(out) and out.shape == (len(y[1]), len(x[1]))


# --- nonlinear runs ----------------------------------------------------------------------


def spans() -> st.SearchStrategy[Any]:
    return mix(
        st.tuples(st.floats(-1, 1), st.floats(1.1, 3)),
        st.tuples(st.floats(-1, 1), st.floats(1.1, 3)),
        st.tuples(st.floats(-1, 1), BAD),
        st.sampled_from([(0.0,), (1.0, 0.0), (0.0, 1.0, 2.0), [0, 2]]),
        BAD,
    )


def event_lists() -> st.SearchStrategy[Any]:
    def g(t: float, y: np.ndarray) -> float:
        return float(y[19]) - 0.05

    one = st.sampled_from(
        [
            ps.events.divergence(30),
            ps.events.riser_slack(),
            ps.events.ground(0.5),
            ps.events.angle("th1", 2.0),
            g,
        ]
    )
    return mix(st.lists(one, max_size=3), st.lists(maybe(one, 6), max_size=2), BAD)


@FUZZ
@given(any_system(), spans(), st.data())
def test_fuzz_simulate(system: Any, t_span: Any, data: st.DataObject) -> None:
    y0 = data.draw(mix(st.floats(-20, 20).map(lambda d: ps.pitched_state(FIG9, d)), bad_state()))
    valid = {
        "rtol": data.draw(st.sampled_from([1e-6, 1e-9, 1e-3])),
        "atol": 1e-9,
        "dense_output": data.draw(st.booleans()),
        "max_step": math.inf,
        "max_steps": data.draw(st.sampled_from([2000, 10])),
        "euler_guard_deg": 89.0,
        "first_step": None,
    }
    kwargs, spoilt = data.draw(spoil(valid))
    kwargs["events"] = data.draw(event_lists())
    kwargs["t_eval"] = data.draw(
        mix(st.none(), st.none(), st.lists(st.floats(0, 1.1), max_size=4).map(sorted), BAD)
    )
    names = [*spoilt, "system", "t_span", "y0", "events", "t_eval", "event direction"]
    with contract("simulate", names):
        res = ps.simulate(system, t_span, y0, **kwargs)
        assert res.status in (-1, 0, 1)
        assert (
            finite(res.t)
            and finite(res.y)
            and finite(res.riser_force)
            and res.y.shape == (24, res.t.size)
        )
        assert np.all(np.diff(res.t) > 0)
        assert res.success == (res.status >= 0)
        for te, ye in zip(res.t_events, res.y_events, strict=True):
            assert finite(te) and finite(ye)
        if res.sol is not None and res.t.size:
            assert finite(res.sol(res.t[-1]))


@FUZZ
@given(st.data())
def test_fuzz_simulate_batch(data: st.DataObject) -> None:
    n = data.draw(st.integers(1, 5))
    systems_ = data.draw(
        mix(
            st.just(FIG9),
            st.lists(systems(), min_size=n, max_size=n),
            st.lists(any_system(), min_size=1, max_size=3),
            BAD,
        )
    )
    y0 = data.draw(
        mix(
            st.lists(st.floats(-20, 20), min_size=n, max_size=n).map(
                lambda ds: [ps.pitched_state(FIG9, d) for d in ds]
            ),
            bad_state(),
            st.just(np.zeros((n, 23))),
        )
    )
    valid = {
        "rtol": 1e-6,
        "atol": 1e-9,
        "max_steps": data.draw(st.sampled_from([2000, 10])),
        "divergence_deg": 30.0,
        "euler_guard_deg": 89.0,
        "n_threads": data.draw(st.sampled_from([None, 1, 2])),
        "simd": data.draw(st.booleans()),
    }
    kwargs, spoilt = data.draw(spoil(valid))
    t_span = data.draw(spans())
    t_eval = data.draw(
        mix(
            st.none(),
            st.none(),
            st.lists(st.floats(0, 1.1), min_size=1, max_size=4).map(sorted),
            BAD,
        )
    )
    names = [*spoilt, "systems", "t_span", "y0", "t_eval", "runs"]
    with contract("simulate_batch", names):
        out = ps.simulate_batch(systems_, t_span, y0, t_eval=t_eval, **kwargs)
        frame = out if t_eval is None else out.summary
        assert set(frame["status"]) <= {-1, 0, 1}
        numbers = frame[["max_abs_th1", "max_abs_th3", "t_final", "min_riser_force"]].to_numpy()
        assert finite(numbers), frame


@st.composite
def dispersions(draw: st.DrawFn) -> Any:
    kind = draw(st.sampled_from(["valid", "valid", "bad"]))
    if kind == "bad":
        return draw(
            BAD
            | st.dictionaries(st.sampled_from(["CNa1", "zz", "initial_pitch_deg"]), BAD, max_size=2)
        )
    out: dict[str, Any] = {}
    for key in draw(
        st.lists(
            st.sampled_from(["CNa1", "r1g", "initial_pitch_deg", "Fr", "CT3"]),
            max_size=3,
            unique=True,
        )
    ):
        out[key] = draw(
            st.sampled_from(
                [ps.dist.Normal(0.5, 0.1), ps.dist.Uniform(0.01, 0.5), ps.dist.Normal(0.0, 50.0)]
            )
        )
    return out


@FUZZ
@given(st.data())
def test_fuzz_monte_carlo_and_its_result(data: st.DataObject) -> None:
    valid = {
        "n": data.draw(st.integers(1, 6)),
        "seed": data.draw(st.integers(0, 2**63 - 1)),
        "t_span": (0.0, data.draw(st.floats(0.5, 2.0))),
        "sampling": data.draw(st.sampled_from(["random", "lhs", "sobol"])),
        "divergence_deg": 30.0,
        "initial_pitch_deg": 5.0,
        "rtol": 1e-6,
        "atol": 1e-9,
        "n_threads": data.draw(st.sampled_from([None, 1, 2])),
        "chunk_size": data.draw(st.integers(1, 4)),
        "simd": data.draw(st.booleans()),
        "backend": "local",
    }
    kwargs, spoilt = data.draw(spoil(valid))
    if data.draw(st.integers(0, 5)) == 0:
        kwargs["n"] = data.draw(st.sampled_from([10**12, 10**7 + 1, 2**63, 10**30]))
        spoilt.append("n")
    if data.draw(st.integers(0, 4)) == 0:
        kwargs["t_eval"] = data.draw(st.lists(st.floats(0, 0.5), max_size=3).map(sorted) | BAD)
        spoilt.append("t_eval")
    system = data.draw(mix(st.just(FIG9), st.just(SAMPLE), BAD))
    disp = data.draw(dispersions())
    names = [
        *spoilt,
        "system",
        "dispersions",
        "disperse",
        "initial_pitch_deg",
        "sample",
        "CNa1",
        "r1g",
        "Fr",
        "CT3",
        "y0",
    ]
    with contract("monte_carlo", names):
        mc = ps.monte_carlo(system, dispersions=disp, progress=False, **kwargs)
        assert len(mc.summary) == kwargs["n"] and not mc.interrupted
        assert finite(
            mc.summary[["max_abs_th1", "max_abs_th3", "t_final", "min_riser_force"]].to_numpy()
        )
    if "mc" not in locals():
        return
    confidence = data.draw(maybe(st.floats(0.5, 0.999)))
    with contract("MonteCarloResult.probability_of_divergence", ["confidence"]):
        p, lo, hi = mc.probability_of_divergence(confidence)
        assert finite([p, lo, hi]) and 0 <= lo <= p <= hi <= 1
    q = data.draw(mix(st.lists(st.floats(0, 1), min_size=1, max_size=3).map(tuple), BAD))
    with contract("MonteCarloResult.quantiles", ["q"]):
        table = mc.quantiles(q)
        assert finite(table.to_numpy()) and len(table) == np.atleast_1d(q).size


# --- regressions: what the fuzz found, fixed in Python ----------------------------------


def _study() -> ps.MonteCarloResult:
    return ps.monte_carlo(
        FIG9, 2, {"CNa1": ps.dist.Normal(1.0, 0.1)}, seed=1, t_span=(0, 1), progress=False
    )


@pytest.mark.parametrize(
    ("call", "name"),
    [
        # Messages whose value's repr spans lines (a 2-D array) are one line.
        (lambda: ps.events.angle(np.zeros((2, 2)), 5.0), "state"),
        (lambda: ps.polynomial_roots(np.eye(8)[0], n_threads=np.zeros((2, 2))), "n_threads"),
        # Choices compared as strings, not elementwise (ValueError from numpy before).
        (lambda: ps.lambda_p(CNa1=[0.5], i1_convention=np.array([])), "i1_convention"),
        (lambda: ps.paper_sample(aero=np.array(["linear"])), "aero"),
        (lambda: ps.paper_sample(i1_convention=np.array([])), "i1_convention"),
        (lambda: ps.monte_carlo(FIG9, 1, {}, seed=1, sampling=[], progress=False), "sampling"),
        (lambda: ps.System.from_dict({"kind": [], "inputs": {}}), "kind"),
        # Unknown keys of replace (TypeError before).
        (lambda: SAMPLE.replace(nope=1.0), "nope"),
        # The cubic sample's symbols named, not its polynomial's cn[0].
        (lambda: ps.paper_sample("cubic", CNa1=math.nan), "CNa1"),
        # Distributions whose draws would overflow (RuntimeWarning in ppf before).
        (lambda: ps.dist.Normal(1e308, 1e307), "std"),
        (lambda: ps.dist.Uniform(-1e308, 1e308), "high"),
        # Huge ints, bools and complex times through the shared check (OverflowError before).
        (
            lambda: ps.simulate_batch(FIG9, (0, 1), ps.reference_state(FIG9), t_eval=[10**400]),
            "t_eval",
        ),
        (
            lambda: ps.simulate_batch(FIG9, (0, 1), ps.reference_state(FIG9), t_eval=[0.5j]),
            "t_eval",
        ),
        # Modal amplitudes that overflow (NaN amplitudes before).
        (lambda: ps.linear_analysis(SAMPLE).general_solution([1e308, 0, 0, 0, 0, 0, 1e308]), "x0"),
        # lambda_p_map: a 0-d array as an axis (TypeError), a 2-D axis silently flattened.
        (lambda: ps.lambda_p_map(SAMPLE, np.array(1.0), ("CNa3", [0.5])), "x"),
        (lambda: ps.lambda_p_map(SAMPLE, ("CNa1", [[]]), ("CNa3", [0.5])), "x[1]"),
        # A polynomial whose series overflows before alpha = pi names its coefficient (the
        # system built from it named the core's field before, at 1,000 examples).
        (lambda: ps.aero.Polynomial(cn=[1e308, 2.5], ct=[1.0]), "cn[0]"),
        # A model that overflows at y names y (inf and NaN returned before).
        (lambda: ps.rhs(SAMPLE, np.r_[1e300, ps.pitched_state(SAMPLE, 5.0)[1:]]), "y"),
        (lambda: ps.riser_force(SAMPLE, np.r_[1e300, ps.pitched_state(SAMPLE, 5.0)[1:]]), "y"),
        (lambda: ps.jacobian(SAMPLE, np.r_[1e300, ps.pitched_state(SAMPLE, 5.0)[1:]]), "y"),
        # The Euler guard named in the caller's degrees (the core's radians before).
        (
            lambda: ps.simulate(SAMPLE, (0, 1), ps.reference_state(SAMPLE), euler_guard_deg=0),
            "euler_guard_deg",
        ),
        (
            lambda: ps.simulate(SAMPLE, (0, 1), ps.reference_state(SAMPLE), euler_guard_deg=95),
            "euler_guard_deg",
        ),
        # Degrees so small that they are 0 in radians (the core's "divergence = 0.0").
        (
            lambda: ps.simulate(SAMPLE, (0, 1), ps.reference_state(SAMPLE), euler_guard_deg=5e-324),
            "euler_guard_deg",
        ),
        (
            lambda: ps.simulate_batch(
                SAMPLE, (0, 1), ps.reference_state(SAMPLE), divergence_deg=5e-324
            ),
            "divergence_deg",
        ),
        # A bracket whose width overflows (RuntimeWarning in np.linspace before).
        (lambda: ps.stability_boundary(SAMPLE, "CNa1", (-1e308, 1e308)), "bounds"),
        # quantiles' q checked (TypeError or pandas' ValueError before).
        (lambda: _study().quantiles(0.5j), "q"),
        (lambda: _study().quantiles(None), "q"),
        (lambda: _study().quantiles((0.5, 1.5)), "q"),
    ],
)
def test_found_by_the_fuzz(call: Callable[[], object], name: str) -> None:
    with pytest.raises(ps.ParameterError) as info:
        call()
    message = str(info.value)
    assert name in message and "\n" not in message, message


def test_a_sweep_at_extreme_values_agrees_with_the_analysis() -> None:
    # CNa1 = 1e300 raised SimulationError (its roots did not converge); with the root
    # finder's overflow-safe path the sweep gives linear_analysis's answer.
    lin = ps.linear_analysis(ps.paper_sample(CNa1=1e300))
    assert ps.lambda_p(CNa1=1e300) == lin.lambda_p
    np.testing.assert_array_equal(ps.roots_batch(CNa1=[0.5, 1e300])[1], lin.roots)
    # r3T = 3e12: the sweep's unpolished λp was +1.5e-5 (unstable), the analysis's −3.2e-17
    # (as an 80-digit solution of the polynomial has it); the sweep now knows when its
    # own roots do not settle λp, and polishes them as the analysis does.
    lin = ps.linear_analysis(ps.paper_sample(r3T=3e12))
    want = -3.1549947279165365e-17
    assert lin.lambda_p == pytest.approx(want, rel=1e-14)
    assert ps.lambda_p(r3T=3e12) == pytest.approx(want, rel=1e-10)


def test_the_wilson_interval_contains_p() -> None:
    # At p = 0 the lower end rounded to 5.6e-17 > p (found at 5,000 examples).
    from parastab.montecarlo import wilson_interval

    for n in range(1, 40):
        for k in (0, n):
            for confidence in (0.5, 0.9, 0.95, 0.9929215432470987, 0.999):
                p, lo, hi = wilson_interval(k, n, confidence)
                assert 0.0 <= lo <= p <= hi <= 1.0, (k, n, confidence, lo, p, hi)


def test_a_stability_boundary_over_a_wide_bracket_converges() -> None:
    # scipy's brentq stopped at its 100 iterations: "RuntimeError: Failed to converge".
    roots = ps.stability_boundary(SAMPLE, "CNa1", (-395379149403.0, 1.0), n_grid=3)
    assert np.all(np.abs(ps.lambda_p(CNa1=roots)) < 1e-6), roots
