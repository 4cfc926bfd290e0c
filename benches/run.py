"""The benchmark suite: parastab against the reference and the peers, on the same inputs.

    python benches/run.py [--quick] [--json PATH] [--repeat N]

Cases (BENCHMARKS.md says what each measures):

- rhs: the right-hand side against its floor: the same sincos, atan2 and sqrt calls, then
  as many multiplies, adds and divisions as the right-hand side executes besides
  (``benches/count_arith.py`` counts them), as independent instructions; and against the
  calls alone. All timed in Rust (``parastab._core._bench_*``), hooks that only the bench
  build of the extension has (below); without them this case is skipped, with a message;
- trajectory: one Fig. 9 run (Eq. 36, 5°, t* 0–800, rtol 1e-6) against
  ``parastab.reference.simulate`` and against solve_ivp with a numba right-hand side;
- monte carlo: a 10⁴-run ``ps.monte_carlo`` of it (C_Nα1 and the initial pitch dispersed)
  against diffrax on JAX, vmapped over the same samples, and against the reference and
  numba run one by one on a subset, their per-run time extrapolated;
- lambda_p: a 10⁶-point λp sweep against numpy eigenvalues of the state matrices;
- lag: the same sweep with first-order lags (τ1, then τ1 and τ3: degrees 8 and 9) against
  the sweep without, paired: the throughput kept (issue 16's target: at least half);
- quaternion: Fig. 9's 5° run with quaternion attitudes against the Euler run, paired
  (issue 17's target: at most 15% more);
- roots: the roots of 10⁵ characteristic polynomials against numpy eigenvalues of their
  companion matrices, and numpy.roots on a subset.

Every pair checks that the answers agree, to a stated tolerance, before it reports a
ratio; a disagreement exits with status 1. Times are medians of repeated runs; ratios are
medians of ratios of runs paired in this process. Nothing here fails on a time. The
numba and diffrax peers are skipped, with a message, if they are not installed.

Install the peers and the bench build (the cargo feature ``bench``, which the default wheel
leaves out) with::

    pip install ".[bench]" --config-settings=maturin.build-args="--features bench"
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.metadata
import itertools
import json
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

# A 7×7 eigenproblem gains nothing from BLAS threads, and idle OpenBLAS threads spin for a
# while after each call, stealing the cores from the Rust threads timed next.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

import parastab as ps  # noqa: E402
from parastab import _core, dist  # noqa: E402
from parastab import reference as ref  # noqa: E402
from parastab.reference import linear as ref_linear  # noqa: E402
from parastab.reference import params as ref_params  # noqa: E402

# The rhs case's timers are hooks of the extension's bench build (the cargo feature
# `bench`, off in the default wheel: rust/parastab-py/src/bench.rs).
BENCH_BUILD = 'pip install ".[bench]" --config-settings=maturin.build-args="--features bench"'
HAS_BENCH_HOOKS = hasattr(_core, "_bench_rhs_ns")
NO_BENCH_HOOKS = (
    "rhs: skipped, this parastab was built without the bench hooks (parastab._core._bench_*); "
    f"build them in with: {BENCH_BUILD}"
)

FloatArray = NDArray[np.float64]

# The Fig. 9 case (docs/theory.md §2.7 item 6), for every integrator here.
T_SPAN = (0.0, 800.0)
RTOL, ATOL = 1e-6, 1e-8
PITCH_DEG = 5.0
# All bounded (the divergence boundary is near 6° at these C_Nα1), so every run of every
# integrator covers the whole t* 0–800: no early stops to compare.
MC_DISPERSIONS = {"CNa1": dist.Uniform(0.9, 1.1), "initial_pitch_deg": dist.Uniform(4.0, 5.5)}
SEED = 1971
# Dryden turbulence for the wind cases, dimensionless (the paper's sample): W20 = 0.1 C0
# (σ_w = 0.01 C0) for a 3.9 m system, blowing in the plane of the swing. Gentle: the sample
# at these pitches is near its divergence boundary (~6°), and stronger turbulence drives
# runs over it into a tumble (W20 = 0.2 C0 does for 21 of the 128 quick Monte Carlo runs),
# whose cost is the tumble's, not the wind's.
TURBULENCE = ps.wind.Dryden(0.1, seed=2024, foot=0.3048 / 3.9, direction=180.0)
TURBULENT = ("Dryden turbulence",)

# Agreement. DOPRI5 codes with different step controllers, each at rtol 1e-6, end t* = 800
# with pitches up to ~1e-5 rad apart: the parachute's fast mode (λ = −0.00004 ± 1.74i) is
# barely damped, so their small phase errors add up over 220 periods. A wrong model leaves
# a gap of the order of the motion itself, 1e-2 rad and more.
AGREE_PITCH_RAD = 1e-4
# λp of a well-conditioned 7×7 eigenproblem, either way: rounding.
AGREE_LAMBDA_P = 1e-9
# Roots, relative to max(1, |z|): a near-double root is known only to about √eps.
AGREE_ROOTS = 1e-6
# The characteristic polynomial against the reference's determinant, relative.
AGREE_POLYNOMIAL = 1e-11
# The right-hand sides of the peers against parastab.rhs at random states.
AGREE_RHS = 1e-12


@dataclass(frozen=True)
class Sizes:
    """How much each case does."""

    repeat: int
    mc_repeat: int
    rhs_calls: int
    mc_runs: int
    mc_reference_runs: int
    mc_numba_runs: int
    lp_points: int
    lp_numpy_points: int
    roots_polys: int
    roots_nproots_polys: int


FULL = Sizes(
    repeat=5,
    mc_repeat=3,
    rhs_calls=200_000,
    mc_runs=10_000,
    mc_reference_runs=3,
    mc_numba_runs=10,
    lp_points=1_000_000,
    lp_numpy_points=20_000,
    roots_polys=100_000,
    roots_nproots_polys=2_000,
)
QUICK = Sizes(
    repeat=2,
    mc_repeat=1,
    rhs_calls=20_000,
    mc_runs=128,
    mc_reference_runs=1,
    mc_numba_runs=2,
    lp_points=20_000,
    lp_numpy_points=2_000,
    roots_polys=5_000,
    roots_nproots_polys=200,
)


class DisagreementError(RuntimeError):
    """Two implementations gave different answers: no ratio may be reported."""


@dataclass
class Row:
    """One line of the results table."""

    case: str
    ours: str
    peer: str
    ours_s: float
    peer_s: float
    unit: str
    ratio: float
    ratio_min: float
    ratio_max: float
    target: float | None
    note: str = ""

    @property
    def met(self) -> bool | None:
        return None if self.target is None else self.ratio >= self.target


@dataclass
class Report:
    """Everything the run measured, for the table and the JSON file."""

    quick: bool
    sizes: Sizes
    machine: dict[str, Any]
    rows: list[Row] = field(default_factory=list)
    checks: list[dict[str, Any]] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)

    def check(self, name: str, gap: float, tol: float, what: str) -> None:
        ok = bool(gap <= tol)  # NaN fails
        self.checks.append({"name": name, "gap": gap, "tolerance": tol, "ok": ok, "what": what})
        print(f"  agree  {name}: {what} = {gap:.2e} (tolerance {tol:g}) {'ok' if ok else 'FAIL'}")
        if not ok:
            raise DisagreementError(f"{name}: {what} = {gap:.3e} exceeds {tol:g}")

    def add(self, row: Row) -> None:
        self.rows.append(row)
        target = "" if row.target is None else f"  (target >= {row.target:g}x)"
        print(
            f"  {row.case}: {row.ours} {fmt_time(row.ours_s)}{row.unit}, {row.peer} "
            f"{fmt_time(row.peer_s)}{row.unit}: {row.ratio:.1f}x "
            f"[{row.ratio_min:.1f}-{row.ratio_max:.1f}]{target}"
        )


def fmt_time(seconds: float) -> str:
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "µs")):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds * 1e9:.3g} ns"


def clock(f: Callable[[], Any]) -> tuple[float, Any]:
    start = time.perf_counter()
    out = f()
    return time.perf_counter() - start, out


def paired(fns: dict[str, Callable[[], Any]], repeat: int) -> dict[str, list[float]]:
    """Interleaved runs: round k times every function once, so ratios pair like with like,
    in an order reversed every other round (the second run of a round finds the memory the
    first freed, so a fixed order would favour one side)."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    names = list(fns)
    for round_ in range(repeat):
        for name in names if round_ % 2 == 0 else names[::-1]:
            times[name].append(clock(fns[name])[0])
    return times


def ratio_row(
    case: str,
    ours: str,
    ours_t: list[float],
    peer: str,
    peer_t: list[float],
    *,
    per: float = 1.0,
    peer_per: float | None = None,
    unit: str = "",
    target: float | None = None,
    note: str = "",
) -> Row:
    """A row from paired times; each side divided by its count (per point, per run)."""
    peer_per = per if peer_per is None else peer_per
    ratios = [(p / peer_per) / (o / per) for o, p in zip(ours_t, peer_t, strict=True)]
    return Row(
        case=case,
        ours=ours,
        peer=peer,
        ours_s=statistics.median(ours_t) / per,
        peer_s=statistics.median(peer_t) / peer_per,
        unit=unit,
        ratio=statistics.median(ratios),
        ratio_min=min(ratios),
        ratio_max=max(ratios),
        target=target,
        note=note,
    )


# --------------------------------------------------------------------------------------
# The machine and the peers


def machine() -> dict[str, Any]:
    info: dict[str, Any] = {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "logical_cpus": os.cpu_count(),
        "usable_cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
    }
    flags: set[str] = set()
    with contextlib.suppress(OSError):
        text = Path("/proc/cpuinfo").read_text()
        for line in text.splitlines():
            key, _, value = line.partition(":")
            key = key.strip()
            if key == "model name" and "cpu" not in info:
                info["cpu"] = value.strip()
            elif key in ("flags", "Features") and not flags:
                flags = set(value.split())
    if "avx512f" in flags:
        width = 512
    elif "avx2" in flags or "avx" in flags:
        width = 256
    elif flags & {"sse2", "asimd", "neon"}:
        width = 128
    else:
        width = None
    info["simd_bits"] = width
    info["simd_flags"] = sorted(f for f in flags if f.startswith(("sse", "avx", "fma", "asimd")))
    # The width the SIMD ensembles compiled to (.cargo/config.toml targets x86-64-v3); the
    # bench build reports it.
    bits = getattr(_core, "_SIMD_REGISTER_BITS", None)
    info["parastab_build_simd_bits"] = None if bits is None else int(bits)
    versions = {}
    for name in ("parastab", "numpy", "scipy", "numba", "jax", "jaxlib", "diffrax"):
        with contextlib.suppress(importlib.metadata.PackageNotFoundError):
            versions[name] = importlib.metadata.version(name)
    info["versions"] = versions
    return info


def load_peer(name: str, report: Report) -> ModuleType | None:
    """benches/peers/<name>, or None with a message if its packages are missing."""
    try:
        if name == "numba_model":
            from peers import numba_model as module
        else:
            from peers import jax_model as module
    except ImportError as exc:
        message = f"{name}: skipped, {exc.name or exc} is not installed (pip install '.[bench]')"
        print(f"  {message}")
        report.skipped.append(message)
        return None
    return module


# --------------------------------------------------------------------------------------
# Cases


def three_d_state(system: ps.System) -> FloatArray:
    """The Fig. 9 state moved off the pitch plane: every angle and rate non-zero.

    In the planar Fig. 9 run ψ and φ stay exactly 0, and sincos(0) takes a fast path.
    """
    y = ps.pitched_state(system, PITCH_DEG)
    for k, v in {1: 0.02, 4: -0.01, 6: 0.01, 8: 0.02, 10: -0.01}.items():
        y[k] = v
    for k, v in {12: 0.1, 14: 0.05, 15: -0.1, 17: 0.08, 18: 0.2, 20: -0.07}.items():
        y[k] = v
    return y


def check_rhs_peers(
    report: Report, system: ps.System, numba: ModuleType | None, jaxm: ModuleType | None
) -> None:
    """The peers' right-hand sides against parastab.rhs, before any of them is timed."""
    rng = np.random.default_rng(SEED)
    states = [ps.reference_state(system), three_d_state(system)]
    states += [
        ps.pitched_state(system, float(rng.uniform(-30, 30))) + rng.normal(0.0, 0.05, 24)
        for _ in range(20)
    ]
    ours = np.array([ps.rhs(system, y) for y in states])
    report.check(
        "rhs reference",
        float(np.max(np.abs(np.array([ref.rhs(system, y) for y in states]) - ours))),
        AGREE_RHS,
        "max |dy| gap over 22 states",
    )
    a1, a3 = system.aero_parachute, system.aero_payload
    if numba is not None:
        p = numba.parameters(system.dimensionless, a1, a3)
        got = np.array([numba.rhs(y, *p) for y in states])
        report.check("rhs numba", float(np.max(np.abs(got - ours))), AGREE_RHS, "max |dy| gap")
    if jaxm is not None:
        got = jaxm.rhs_numpy(
            system.dimensionless, np.array(a1.cn), np.array(a1.ct), a3.cn, a3.ct, np.array(states)
        )
        report.check("rhs jax", float(np.max(np.abs(got - ours))), AGREE_RHS, "max |dy| gap")


def case_rhs(
    report: Report, sizes: Sizes, numba: ModuleType | None, jaxm: ModuleType | None
) -> None:
    print("\n== rhs: the right-hand side against its floor, timed in Rust")
    if not HAS_BENCH_HOOKS:
        print(f"  {NO_BENCH_HOOKS}")
        report.skipped.append(NO_BENCH_HOOKS)
        return
    system = ps.paper_sample(aero="cubic")
    counts = _core._bench_floor_counts()
    report.extra["floor_counts"] = counts
    calls = {k: counts[k] for k in ("sincos", "atan2", "sqrt", "div")}
    print(
        f"  one rhs makes {calls}. The floor makes the same calls, then "
        f"{counts['arithmetic']} independent instructions ({counts['arithmetic_lanes']} on "
        "SIMD lanes), so that it executes as many multiplies, adds and divisions as the rhs "
        "(benches/count_arith.py checks it); 'calls' is the calls alone"
    )
    n = sizes.rhs_calls
    # Scalar, as one trajectory runs it; then four SIMD lanes at once, as the batches and
    # Monte Carlo run it, against the same calls made on the lanes (times per lane).
    for (label, y), lanes in itertools.product(
        (
            ("Fig. 9 state (planar)", ps.pitched_state(system, PITCH_DEG)),
            ("3-D state", three_d_state(system)),
        ),
        (False, True),
    ):
        if lanes:
            label += ", SIMD lanes (per lane)"
        times: dict[str, list[float]] = {"rhs": [], "floor": [], "calls": []}
        for _ in range(max(sizes.repeat, 3)):
            times["rhs"].append(_core._bench_rhs_ns(system._core, y, n, lanes=lanes) * 1e-9)
            for name, arithmetic in (("floor", True), ("calls", False)):
                t = _core._bench_floor_ns(system._core, y, n, lanes=lanes, arithmetic=arithmetic)
                times[name].append(t * 1e-9)
        # Here the ratio is rhs/floor: how far the rhs is above the floor (target <= 1.5).
        for peer, target, note in (
            ("floor", 1.5, "ratio = rhs time / floor time (calls and arithmetic); target <= 1.5"),
            ("calls", None, "ratio = rhs time / time of its calls alone; no target"),
        ):
            ratios = [r / f for r, f in zip(times["rhs"], times[peer], strict=True)]
            row = Row(
                case=f"rhs / {peer}, {label}",
                ours="rhs",
                peer=peer,
                ours_s=statistics.median(times["rhs"]),
                peer_s=statistics.median(times[peer]),
                unit="",
                ratio=statistics.median(ratios),
                ratio_min=min(ratios),
                ratio_max=max(ratios),
                target=None,
                note=note,
            )
            report.rows.append(row)
            goal = f" (target <= {target}x)" if target else ""
            print(
                f"  {label}: rhs {fmt_time(row.ours_s)}, {peer} {fmt_time(row.peer_s)}: "
                f"rhs = {row.ratio:.2f}x {peer} [{row.ratio_min:.2f}-{row.ratio_max:.2f}]{goal}"
            )

    # The peers' right-hand sides, per call, for scale (no target).
    y = ps.pitched_state(system, PITCH_DEG)
    per_call: dict[str, float] = {}
    reps = max(sizes.repeat, 3)
    per_call["parastab (Rust, in Rust)"] = statistics.median(
        _core._bench_rhs_ns(system._core, y, n) * 1e-9 for _ in range(reps)
    )
    k = max(200, n // 1000)
    per_call["reference (Python, 13x13 solve)"] = statistics.median(
        clock(lambda: [ref.rhs(system, y) for _ in range(k)])[0] / k for _ in range(reps)
    )
    if numba is not None:
        p = numba.parameters(system.dimensionless, system.aero_parachute, system.aero_payload)
        numba.rhs_loop(1, y, *p)
        per_call["numba (13x13 solve, in numba)"] = statistics.median(
            clock(lambda: numba.rhs_loop(n // 10, y, *p))[0] / (n // 10) for _ in range(reps)
        )
    if jaxm is not None:
        per_call["jax (vmapped over 4096 states, per state)"] = jaxm.rhs_per_state_seconds(
            system.dimensionless, system.aero_parachute, system.aero_payload, y, 4096, reps
        )
    report.extra["rhs_per_call_s"] = per_call
    for name, t in per_call.items():
        print(f"  rhs per call, {name}: {fmt_time(t)}")


def case_trajectory(report: Report, sizes: Sizes, numba: ModuleType | None) -> dict[str, float]:
    print("\n== trajectory: Fig. 9, 5°, t* 0-800, rtol 1e-6")
    system = ps.paper_sample(aero="cubic")
    y0 = ps.pitched_state(system, PITCH_DEG)
    grid = np.linspace(*T_SPAN, 401)
    th3 = ps.STATE_NAMES.index("th3")

    def ours() -> Any:
        return ps.simulate(system, T_SPAN, y0, rtol=RTOL, atol=ATOL, t_eval=grid)

    def ours5() -> None:
        # 5 ms a run: five of them per round, so the timer's resolution does not matter.
        for _ in range(5):
            ours()

    fns: dict[str, Callable[[], Any]] = {
        "parastab": ours,
        "reference": lambda: ref.simulate(system, T_SPAN, y0, rtol=RTOL, atol=ATOL, t_eval=grid),
    }
    if numba is not None:
        fns["numba"] = lambda: numba.simulate(system, T_SPAN, y0, rtol=RTOL, atol=ATOL, t_eval=grid)
    answers = {name: f() for name, f in fns.items()}  # also the warm-up (and numba's JIT)
    mine = answers["parastab"]
    report.extra["trajectory_nfev"] = {name: int(a.nfev) for name, a in answers.items()}
    for name, a in answers.items():
        if name != "parastab":
            report.check(
                f"trajectory {name}",
                float(np.max(np.abs(a.y[th3] - mine.y[th3]))),
                AGREE_PITCH_RAD,
                "max |theta3 gap| on 401 times, rad",
            )
    fns["parastab"] = ours5
    times = paired(fns, sizes.repeat)
    per_run = {name: statistics.median(t) for name, t in times.items()}
    per_run["parastab"] /= 5
    for name in fns:
        if name == "parastab":
            continue
        target = 300.0 if name == "reference" else None
        label = (
            "reference.simulate (scipy solve_ivp)"
            if name == "reference"
            else ("solve_ivp + numba rhs")
        )
        report.add(
            ratio_row(
                "one trajectory",
                "parastab.simulate",
                times["parastab"],
                label,
                times[name],
                per=5.0,
                peer_per=1.0,
                target=target,
            )
        )
    return per_run


def case_wind(report: Report, sizes: Sizes) -> None:
    """The trajectory of case_trajectory in moving air against calm, side by side: a
    power-law profile (each body at its own centre of pressure, so the position feeds
    back), a time gust and an altitude gust, blowing in the plane of the swing (from the
    south), so that the motion is the calm one's kind and the rows measure what the wind
    costs. Issue 15's target: the wind adds at most 25% for profiles and gusts, so
    calm/windy >= 0.8, and at most 60% with turbulence (a Dryden part, every body at its
    own altitude), calm/windy >= 0.625; the turbulent run is first checked against
    ``reference.simulate`` (its direct sum over the lines) on t* 0-100. The crosswind row
    (from the west) is for information: the wind then turns the swing out of its plane,
    and the headings' and rolls' sines and cosines (libm's argument reduction past π/4)
    cost more, which is the motion's cost, not the wind's."""
    print("\n== wind: the Fig. 9 trajectory in a profile, in gusts and in turbulence, against calm")
    system = ps.paper_sample(aero="cubic")
    z, u1, u3 = (ps.STATE_NAMES.index(n) for n in ("z", "u1", "u3"))
    y0 = ps.pitched_state(system, PITCH_DEG)
    y0[z] = -900.0  # 900 L up: it descends about 800 L over the span
    grid = np.linspace(*T_SPAN, 401)
    winds: dict[str, ps.wind.WindPart | None] = {
        "calm": None,
        "power law": ps.wind.PowerLaw(0.1, h_ref=10.0, exponent=1 / 7, direction=180.0),
        "time gust": ps.wind.CosineGust(
            0.05, 180.0, onset=100.0, rise=10.0, hold=20.0, fall=10.0, vertical=0.01
        ),
        "altitude gust": ps.wind.CosineGust(
            0.05, 180.0, onset=600.0, rise=10.0, hold=20.0, fall=10.0, trigger="altitude"
        ),
        "power law, crosswind": ps.wind.PowerLaw(0.1, h_ref=10.0, exponent=1 / 7, direction=270.0),
        "Dryden turbulence": TURBULENCE,
    }

    def start(wind: ps.wind.WindPart | None) -> FloatArray:
        # Both bodies moving with the air at the release: the same relative start.
        y = y0.copy()
        if wind is not None:
            w = wind.velocity(0.0, y0[[z - 2, z - 1, z]])
            y[[u1, u3]] += w[0]
            y[[u1 + 1, u3 + 1]] += w[1]
        return y

    def run(wind: ps.wind.WindPart | None) -> Callable[[], None]:
        y = start(wind)

        def five() -> None:
            for _ in range(5):
                ps.simulate(system, T_SPAN, y, rtol=RTOL, atol=ATOL, t_eval=grid, wind=wind)

        return five

    short, th3 = (0.0, 100.0), ps.STATE_NAMES.index("th3")
    check_grid = np.linspace(*short, 101)
    ours_t, theirs_t = (
        f(system, short, start(TURBULENCE), rtol=RTOL, atol=ATOL, t_eval=check_grid, wind=wind)
        for f, wind in ((ps.simulate, TURBULENCE), (ref.simulate, TURBULENCE))
    )
    report.check(
        "trajectory in turbulence, reference",
        float(np.max(np.abs(ours_t.y[th3] - theirs_t.y[th3]))),
        AGREE_PITCH_RAD,
        "max |theta3 gap| on 101 times of t* 0-100, rad",
    )
    nfev = {
        name: int(
            ps.simulate(system, T_SPAN, start(w), rtol=RTOL, atol=ATOL, t_eval=grid, wind=w).nfev
        )
        for name, w in winds.items()
    }
    report.extra["wind_nfev"] = nfev
    times = paired({name: run(w) for name, w in winds.items()}, max(sizes.repeat, 5))
    for name in winds:
        if name == "calm":
            continue
        per_eval = (statistics.median(times[name]) / nfev[name]) / (
            statistics.median(times["calm"]) / nfev["calm"]
        )
        report.add(
            ratio_row(
                f"trajectory in wind: {name}",
                f"simulate, {name}",
                times[name],
                "simulate, calm",
                times["calm"],
                per=5.0,
                target=None if "crosswind" in name else (0.625 if name in TURBULENT else 0.8),
                note=(
                    f"calm/windy time; nfev {nfev[name]} vs {nfev['calm']}; per evaluation "
                    f"the wind costs {100 * (per_eval - 1):+.0f}%"
                ),
            )
        )

    case_wind_monte_carlo(report, sizes)


def case_wind_monte_carlo(report: Report, sizes: Sizes) -> None:
    """The Monte Carlo of case_monte_carlo (fewer runs, the same dispersions drawn here) in
    SIMD lanes through ``ps.simulate_batch``, in turbulence against calm, paired: one Dryden
    field for every run, and a seed per run (each lane then has its own field, as
    per-sample seeds make it). The runs start 900 L up, as case_wind's: ``ps.monte_carlo``
    starts its samples at altitude 0, so they would descend below the ground, where the
    handbook's turbulence keeps its 10 ft scale lengths (0.8 L) and drives most runs of
    this sample over its divergence boundary. Issue 15's target: >= 60% of the calm
    throughput. The lanes' answers are first checked against the scalar integrator's."""
    n = min(sizes.mc_runs, 2000)
    print(f"\n== wind: {n} Monte Carlo runs in Dryden turbulence, against calm")
    system = ps.paper_sample(aero="cubic")
    z = ps.STATE_NAMES.index("z")
    rng = np.random.default_rng(SEED)
    systems = [system.replace(CNa1=float(c)) for c in rng.uniform(0.9, 1.1, n)]
    y0 = np.array([ps.pitched_state(system, float(p)) for p in rng.uniform(4.0, 5.5, n)])
    y0[:, z] = -900.0
    seeded = [
        ps.wind.Dryden(TURBULENCE.w20, seed=k, foot=TURBULENCE.foot, direction=180.0)
        for k in range(n)
    ]

    def batch(wind: Any, simd: bool = True) -> Any:
        return ps.simulate_batch(systems, T_SPAN, y0, rtol=RTOL, atol=ATOL, wind=wind, simd=simd)

    finals = ["final_th1", "final_th2", "final_th3"]
    stopped: dict[str, int] = {}
    for name, wind in (("one", TURBULENCE), ("seeded", seeded)):
        lanes, scalar = batch(wind), batch(wind, simd=False)
        if not (lanes["status"] == scalar["status"]).all():
            raise DisagreementError(f"turbulent Monte Carlo ({name}): the runs' statuses differ")
        # A few seeds drive a run over the divergence boundary (it then stops there, as
        # in both integrators); the others must complete.
        done = (lanes["status"] == 0).to_numpy()
        stopped[name] = int((~done).sum())
        if stopped[name] > n // 20:
            raise DisagreementError(f"turbulent Monte Carlo ({name}): {stopped[name]} runs stopped")
        report.check(
            f"monte carlo in turbulence ({name}), scalar vs SIMD lanes",
            float(np.max(np.abs(scalar[finals].to_numpy()[done] - lanes[finals].to_numpy()[done]))),
            AGREE_PITCH_RAD,
            f"max |final theta1..3 gap| over its {int(done.sum())} completed runs of {n}, rad",
        )
    times = paired(
        {
            "calm": lambda: batch(None),
            "one": lambda: batch(TURBULENCE),
            "seeded": lambda: batch(seeded),
        },
        max(sizes.mc_repeat, 3),
    )
    for name, label in (("one", "one Dryden field"), ("seeded", "a Dryden seed per run")):
        report.add(
            ratio_row(
                f"monte carlo {n} in turbulence",
                f"simulate_batch, {label}",
                times[name],
                "simulate_batch, calm",
                times["calm"],
                per=float(n),
                unit=" per run",
                target=0.6,
                note=(
                    "turbulent/calm throughput, all cores, SIMD lanes; "
                    f"{stopped[name]} of the turbulent runs stopped at the divergence threshold"
                ),
            )
        )


def case_critical(report: Report, sizes: Sizes) -> None:
    """The critical pitch of the Eq. 36 sample (issue 18's target: to 1e-3° over t* 0–800
    in at most 0.5 s on 2 cores) against the reference's plain bisection on solve_ivp runs,
    after checking that their intervals overlap. The reference's bisection is slow, so it
    searches a shorter span from the bracket ps found, and to 1e-2°; both sides are timed
    on that same problem for the ratio, and the full search is timed on its own."""
    from parastab.reference import critical as ref_critical

    print("\n== critical disturbance: the Eq. 36 sample's critical pitch")
    system = ps.paper_sample(aero="cubic")
    full_t, full = clock(lambda: ps.critical_disturbance(system))
    span, tol = (0.0, 100.0), 1e-2
    ours = ps.critical_disturbance(system, t_span=span, tol=tol, tighten=False)
    bracket = (math.floor(ours.value * 2) / 2, math.floor(ours.value * 2) / 2 + 0.5)
    theirs = ref_critical.critical_disturbance(
        system, bracket=bracket, t_span=span, tol=tol, rtol=1e-6
    )
    if not (ours.interval[0] <= theirs[1] and theirs[0] <= ours.interval[1]):
        raise DisagreementError(f"critical pitch: {ours.interval} against {theirs}")
    times = paired(
        {
            "ours": lambda: ps.critical_disturbance(system, t_span=span, tol=tol, tighten=False),
            "reference": lambda: ref_critical.critical_disturbance(
                system, bracket=bracket, t_span=span, tol=tol, rtol=1e-6
            ),
        },
        1 if sizes.repeat <= 3 else 3,
    )
    report.extra["critical_pitch_deg"] = {"value": full.value, "interval": full.interval}
    report.add(
        ratio_row(
            "critical pitch, t* 0-100, 1e-2 deg",
            "ps.critical_disturbance",
            times["ours"],
            "reference bisection (solve_ivp)",
            times["reference"],
            note=(
                f"the full search, t* 0-800 to 1e-3 deg with rtol tightened: "
                f"{full_t:.2f} s (target <= 0.5 s), {full.value:.4f} deg"
            ),
        )
    )


def case_monte_carlo(
    report: Report, sizes: Sizes, numba: ModuleType | None, jaxm: ModuleType | None
) -> None:
    n = sizes.mc_runs
    print(f"\n== monte carlo: {n} runs of Fig. 9, C_Na1 ~ U(0.9, 1.1), pitch ~ U(4°, 5.5°)")
    system = ps.paper_sample(aero="cubic")

    def ours(threads: int | None, simd: bool = True) -> Any:
        return ps.monte_carlo(
            system,
            n,
            MC_DISPERSIONS,
            seed=SEED,
            t_span=T_SPAN,
            rtol=RTOL,
            atol=ATOL,
            n_threads=threads,
            progress=False,
            simd=simd,
        )

    result = ours(None)
    summary = result.summary
    if not (summary["status"] == 0).all():
        raise DisagreementError("a parastab run of the Monte Carlo did not complete")
    cna1 = summary["CNa1"].to_numpy()
    pitch = summary["initial_pitch_deg"].to_numpy()
    finals = summary[["final_th1", "final_th2", "final_th3"]].to_numpy()
    systems = [system.replace(CNa1=float(c)) for c in cna1]
    y0 = np.array([ps.pitched_state(system, float(p)) for p in pitch])
    pitch_idx = [ps.STATE_NAMES.index(f"th{j}") for j in (1, 2, 3)]

    scalar = ours(None, simd=False).summary
    report.check(
        "monte carlo scalar vs SIMD lanes",
        float(np.max(np.abs(scalar[["final_th1", "final_th2", "final_th3"]].to_numpy() - finals))),
        AGREE_PITCH_RAD,
        f"max |final theta1..3 gap| over {n} runs, rad",
    )
    fns: dict[str, Callable[[], Any]] = {
        "parastab": lambda: ours(None),
        "parastab 1 thread": lambda: ours(1),
        "parastab scalar": lambda: ours(None, simd=False),
        "parastab scalar 1 thread": lambda: ours(1, simd=False),
    }
    counts: dict[str, int] = {name: n for name in fns}

    def one_by_one(simulate: Callable[..., Any], k: int) -> Callable[[], FloatArray]:
        def run() -> FloatArray:
            return np.array(
                [
                    simulate(systems[i], T_SPAN, y0[i], rtol=RTOL, atol=ATOL).y[pitch_idx, -1]
                    for i in range(k)
                ]
            )

        return run

    k_ref = min(n, sizes.mc_reference_runs)
    fns["reference"] = one_by_one(ref.simulate, k_ref)
    counts["reference"] = k_ref
    if numba is not None:
        k_numba = min(n, sizes.mc_numba_runs)
        fns["numba"] = one_by_one(numba.simulate, k_numba)
        counts["numba"] = k_numba
    if jaxm is not None:
        a1, a3 = system.aero_parachute, system.aero_payload
        solve = jaxm.ensemble_solver(
            system.dimensionless, a3.cn, a3.ct, T_SPAN, rtol=RTOL, atol=ATOL, max_steps=20_000
        )
        cn1 = np.array([s.aero_parachute.cn for s in systems], dtype=np.float64)
        ct1 = np.tile(np.array(a1.ct, dtype=np.float64), (n, 1))
        fns["diffrax"] = lambda: solve(y0, cn1, ct1)
        counts["diffrax"] = n
        compile_s, (ys, steps) = clock(fns["diffrax"])
        report.extra["diffrax_first_call_s"] = compile_s
        report.extra["diffrax_steps"] = [int(steps.min()), int(steps.max())]
        print(
            f"  diffrax: first call (compiles) {compile_s:.1f} s; steps {steps.min()}-{steps.max()}"
        )
        if not (np.all(np.isfinite(ys)) and steps.max() < 20_000):
            raise DisagreementError("a diffrax run did not complete")
        report.check(
            "monte carlo diffrax",
            float(np.max(np.abs(ys[:, pitch_idx] - finals))),
            AGREE_PITCH_RAD,
            f"max |final theta1..3 gap| over {n} runs, rad",
        )
    for name in ("reference", "numba"):
        if name in fns:
            got = fns[name]()
            report.check(
                f"monte carlo {name}",
                float(np.max(np.abs(got - finals[: counts[name]]))),
                AGREE_PITCH_RAD,
                f"max |final theta1..3 gap| over its first {counts[name]} runs, rad",
            )

    times = paired(fns, sizes.mc_repeat)
    report.extra["monte_carlo_seconds"] = {name: statistics.median(t) for name, t in times.items()}
    extrapolated = "per run; one by one on the first {k} samples, the time per run extrapolated"
    for ours_name, ours_label in (
        ("parastab", "ps.monte_carlo, all cores"),
        ("parastab 1 thread", "ps.monte_carlo, 1 thread"),
    ):
        for name, label, target, note in (
            ("reference", "reference.simulate", 500.0, extrapolated.format(k=counts["reference"])),
            ("numba", "solve_ivp + numba rhs", None, extrapolated.format(k=counts.get("numba"))),
            ("diffrax", "diffrax Dopri5, vmap", 10.0, "per run; all runs in one vmapped call"),
        ):
            if name not in times:
                continue
            report.add(
                ratio_row(
                    f"monte carlo {n}",
                    ours_label,
                    times[ours_name],
                    label,
                    times[name],
                    per=float(n),
                    peer_per=float(counts[name]),
                    unit=" per run",
                    target=target if ours_name == "parastab" else None,
                    note=note,
                )
            )

    # Issue 5's targets: runs per second (scalar >= 400 on all cores, SIMD >= 1500), the
    # SIMD lanes against the scalar integrator, and the scaling from one thread to all.
    rates = {name: n / statistics.median(times[name]) for name in times if name in counts}
    report.extra["monte_carlo_runs_per_second"] = {
        name: rate for name, rate in rates.items() if name.startswith("parastab")
    }
    for suffix, label in (("", "all cores"), (" 1 thread", "1 thread")):
        report.add(
            ratio_row(
                f"monte carlo {n}",
                f"SIMD lanes, {label}",
                times["parastab" + suffix],
                f"scalar integrator (simd=False), {label}",
                times["parastab scalar" + suffix],
                per=float(n),
                unit=" per run",
                note="the same samples: after and before the SIMD lanes",
            )
        )
    for name in ("parastab", "parastab scalar"):
        report.add(
            ratio_row(
                f"monte carlo {n}",
                f"{name}, all cores",
                times[name],
                f"{name}, 1 thread",
                times[name + " 1 thread"],
                per=float(n),
                unit=" per run",
                target=1.8,
                note="scaling from one thread to all cores",
            )
        )
    print(
        "  runs per second: "
        + ", ".join(f"{k} {v:.0f}" for k, v in report.extra["monte_carlo_runs_per_second"].items())
    )


def sweep(n: int, seed: int) -> dict[str, FloatArray]:
    rng = np.random.default_rng(seed)
    return {
        "CNa1": rng.uniform(0.05, 1.5, n),
        "r1g": rng.uniform(0.01, 0.2, n),
        "r21": rng.uniform(1.0, 10.0, n),
        "Fr": rng.uniform(8.0, 60.0, n),
    }


def point(values: dict[str, FloatArray], i: int) -> dict[str, float]:
    return {k: float(v[i]) for k, v in values.items()}


def case_lambda_p(report: Report, sizes: Sizes) -> None:
    n, m = sizes.lp_points, min(sizes.lp_numpy_points, sizes.lp_points)
    print(f"\n== lambda_p: a sweep of {n} points; numpy eigvals on the first {m}")
    values = sweep(n, SEED)
    # The reference forms the state matrices; not timed, only numpy's eigenvalues are.
    matrices = np.array(
        [
            ref_linear.state_matrix(
                ref_linear.g_coefficients(ref_params.paper_sample(**point(values, i)))
            )
            for i in range(m)
        ]
    )
    mine = ps.lambda_p(**values)  # also the warm-up of the pools
    theirs = np.linalg.eigvals(matrices).real.max(axis=1)
    report.check(
        "lambda_p numpy",
        float(np.max(np.abs(mine[:m] - theirs))),
        AGREE_LAMBDA_P,
        f"max |lambda_p gap| over {m} points",
    )
    times = paired(
        {
            "all": lambda: ps.lambda_p(**values),
            "one": lambda: ps.lambda_p(n_threads=1, **values),
            "numpy": lambda: np.linalg.eigvals(matrices),
        },
        sizes.repeat,
    )
    note = (
        "per point; parastab from the paper symbols (Eq. 22, G's, polynomial, roots), "
        "numpy from state matrices formed beforehand"
    )
    for key, label, target in (("all", "all cores", 10.0), ("one", "1 thread", None)):
        report.add(
            ratio_row(
                f"lambda_p sweep {n}",
                f"ps.lambda_p, {label}",
                times[key],
                "numpy eigvals (7x7 state matrix)",
                times["numpy"],
                per=float(n),
                peer_per=float(m),
                unit=" per point",
                target=target,
                note=note,
            )
        )


def case_lag(report: Report, sizes: Sizes) -> None:
    n, m = sizes.lp_points, min(sizes.lp_numpy_points, sizes.lp_points)
    print(f"\n== lag: the lambda_p sweep of {n} points with first-order lags, against none")
    values = sweep(n, SEED)
    rng = np.random.default_rng(SEED + 16)
    lags = {"tau1": rng.uniform(0.01, 2.0, n), "tau3": rng.uniform(0.01, 2.0, n)}
    cases = {"one lag": {"tau1": lags["tau1"]}, "two lags": lags}
    for label, taus in cases.items():
        mine = ps.lambda_p(**values, **taus)  # also the warm-up
        # The reference's lagged state matrices (numpy eigenvalues), on the first m points.
        theirs = np.array(
            [
                np.linalg.eigvals(
                    ref_linear.lagged_state_matrix(
                        ref_params.paper_sample(**point(values, i)),
                        **{k: float(v[i]) for k, v in taus.items()},
                    )
                ).real.max()
                for i in range(m)
            ]
        )
        report.check(
            f"lag {label} numpy",
            float(np.max(np.abs(mine[:m] - theirs))),
            AGREE_LAMBDA_P,
            f"max |lambda_p gap| over {m} points",
        )
    for threads, tag in ((None, "all cores"), (1, "1 thread")):
        fns = {"none": lambda t=threads: ps.lambda_p(n_threads=t, **values)}
        for label, taus in cases.items():
            fns[label] = lambda t=threads, taus=taus: ps.lambda_p(n_threads=t, **values, **taus)
        times = paired(fns, sizes.repeat)
        for label in cases:
            report.add(
                ratio_row(
                    f"lambda_p sweep {n}, {label}",
                    f"ps.lambda_p with {label}, {tag}",
                    times[label],
                    "ps.lambda_p without lags",
                    times["none"],
                    per=float(n),
                    unit=" per point",
                    target=0.5,
                    note="throughput kept with first-order lags (degree 8: one lag, 9: two)",
                )
            )


def case_lag_runs(report: Report, sizes: Sizes) -> None:
    """Issue 16's target: a delayed run costs at most twice a run without delay at the same
    tolerance (Fig. 9's 5° run of the Eq. 36 sample, t* 0–800, rtol 1e-6)."""
    print("\n== lag runs: Fig. 9's 5° run with a canopy lag, first order and delay")
    span, rtol = (0.0, 800.0), 1e-6
    quasi = ps.paper_sample(aero="cubic")
    y0 = ps.pitched_state(quasi, 5.0)
    lagged = {
        f"{form} tau1={tau:g}": ps.paper_sample(aero="cubic", tau1=tau, lag=form)
        for form in ("first_order", "delay")
        for tau in (0.074, 0.6)
    }
    # Answers first: each lagged run against the reference's own (solve_ivp; the delay
    # segment by segment) over t* 0–30, at tight tolerances.
    for label, system in lagged.items():
        check = np.linspace(0.0, 30.0, 4)
        mine = ps.simulate(system, (0.0, 30.0), y0, t_eval=check, rtol=1e-10, atol=1e-12)
        theirs = ref.simulate(
            system, (0.0, 30.0), y0, t_eval=check, rtol=1e-11, atol=1e-13, method="DOP853"
        )
        report.check(
            f"lag run {label} reference",
            float(np.max(np.abs(mine.y - theirs.y))),
            AGREE_PITCH_RAD,
            "max |state gap| over t* 0-30",
        )
    fns = {"none": lambda: ps.simulate(quasi, span, y0, rtol=rtol)}
    for label, system in lagged.items():
        fns[label] = lambda system=system: ps.simulate(system, span, y0, rtol=rtol)
    times = paired(fns, sizes.repeat)
    for label in lagged:
        report.add(
            ratio_row(
                f"trajectory 0-800, {label}",
                f"ps.simulate with {label}",
                times[label],
                "ps.simulate without lag",
                times["none"],
                target=0.5 if label.startswith("delay") else None,
                note="cost against the quasi-steady run at the same rtol (delay: <= 2x)",
            )
        )


def case_quaternion_runs(report: Report, sizes: Sizes) -> None:
    """Issue 17's target: a quaternion run costs at most 15% more than the Euler run of the
    same case (Fig. 9's 5° run of the Eq. 36 sample, t* 0–800, rtol 1e-6)."""
    print("\n== quaternion runs: Fig. 9's 5° run with quaternion attitudes, against Euler")
    span, rtol = (0.0, 800.0), 1e-6
    system = ps.paper_sample(aero="cubic")
    y0 = ps.pitched_state(system, 5.0)
    # Answers first: the Euler angles of both forms over t* 0-100 at tight tolerances.
    check = np.linspace(0.0, 100.0, 11)
    tight = {"t_eval": check, "rtol": 1e-11, "atol": 1e-13}
    euler = ps.simulate(system, (0.0, 100.0), y0, **tight)
    quat = ps.simulate(system, (0.0, 100.0), y0, attitude="quaternion", **tight)
    report.check(
        "quaternion run against Euler",
        float(np.max(np.abs(euler.y - quat.y))),
        1e-8,
        "max |state gap| over t* 0-100 (Euler angles derived)",
    )
    times = paired(
        {
            "euler": lambda: ps.simulate(system, span, y0, rtol=rtol),
            "quaternion": lambda: ps.simulate(system, span, y0, rtol=rtol, attitude="quaternion"),
        },
        sizes.repeat,
    )
    report.add(
        ratio_row(
            "trajectory 0-800, quaternion",
            'ps.simulate attitude="quaternion"',
            times["quaternion"],
            "ps.simulate Euler angles",
            times["euler"],
            target=1 / 1.15,
            note="cost against the Euler run at the same rtol (<= 1.15x)",
        )
    )


def companion(polys: FloatArray) -> FloatArray:
    """numpy.roots' companion matrices of monic polynomials (highest power first)."""
    n, deg = polys.shape[0], polys.shape[1] - 1
    c = np.zeros((n, deg, deg))
    c[:, 0, :] = -polys[:, 1:] / polys[:, :1]
    c[:, np.arange(1, deg), np.arange(deg - 1)] = 1.0
    return c


def root_gap(a: NDArray[np.complex128], b: NDArray[np.complex128]) -> float:
    """Largest distance from a root in one set to the nearest in the other, relative."""
    d = np.abs(a[:, :, None] - b[:, None, :])
    scale_a = np.maximum(1.0, np.abs(a))
    scale_b = np.maximum(1.0, np.abs(b))
    return float(max(np.max(d.min(axis=2) / scale_a), np.max(d.min(axis=1) / scale_b)))


def case_roots(report: Report, sizes: Sizes) -> None:
    n, m = sizes.roots_polys, min(sizes.roots_nproots_polys, sizes.roots_polys)
    print(f"\n== roots: {n} characteristic polynomials; numpy.roots on the first {m}")
    values = sweep(n, SEED + 1)
    # The polynomials from parastab, one by one (not timed); 50 of them against the
    # reference's determinant, so numpy gets the right polynomials.
    polys = np.array(
        [ps.linear_analysis(ps.paper_sample(**point(values, i))).polynomial for i in range(n)]
    )
    k = min(50, n)
    ref_polys = np.array(
        [
            ref_linear.characteristic_polynomial(
                ref_linear.g_coefficients(ref_params.paper_sample(**point(values, i)))
            )
            for i in range(k)
        ]
    )
    report.check(
        "polynomial reference",
        float(np.max(np.abs(polys[:k] - ref_polys) / np.maximum(1e-300, np.abs(ref_polys)))),
        AGREE_POLYNOMIAL,
        f"max relative coefficient gap over {k} points",
    )
    mats = companion(polys)
    mine = ps.roots_batch(**values)
    report.check(
        "roots numpy eigvals",
        root_gap(mine, np.linalg.eigvals(mats)),
        AGREE_ROOTS,
        f"max relative root gap over {n} polynomials",
    )
    report.check(
        "roots numpy.roots",
        root_gap(mine[:m], np.array([np.roots(p) for p in polys[:m]])),
        AGREE_ROOTS,
        f"max relative root gap over {m} polynomials",
    )
    report.check(
        "roots of the same polynomials",
        root_gap(ps.polynomial_roots(polys), mine),
        AGREE_ROOTS,
        f"max relative gap, ps.polynomial_roots against ps.roots_batch, {n} polynomials",
    )
    times = paired(
        {
            "all": lambda: ps.polynomial_roots(polys),
            "one": lambda: ps.polynomial_roots(polys, n_threads=1),
            "sweep all": lambda: ps.roots_batch(**values),
            "sweep one": lambda: ps.roots_batch(n_threads=1, **values),
            "eigvals": lambda: np.linalg.eigvals(mats),
            "roots": lambda: [np.roots(p) for p in polys[:m]],
        },
        sizes.repeat,
    )
    # Like with like: the target row gives both sides the same polynomials. The sweep rows
    # start parastab from the paper symbols (G's and polynomial included).
    for key, label, target, note in (
        ("all", "ps.polynomial_roots, all cores", 10.0, "per polynomial, the same polynomials"),
        ("one", "ps.polynomial_roots, 1 thread", None, "per polynomial, the same polynomials"),
        ("sweep all", "ps.roots_batch, all cores", None, "parastab from the paper symbols"),
        ("sweep one", "ps.roots_batch, 1 thread", None, "parastab from the paper symbols"),
    ):
        for peer, peer_label, count in (
            ("eigvals", "numpy eigvals (companion, batched)", n),
            ("roots", "numpy.roots (loop)", m),
        ):
            report.add(
                ratio_row(
                    f"roots {n}",
                    label,
                    times[key],
                    peer_label,
                    times[peer],
                    per=float(n),
                    peer_per=float(count),
                    unit=" per polynomial",
                    target=target if peer == "eigvals" else None,
                    note=note,
                )
            )


# --------------------------------------------------------------------------------------
# Output


def table(report: Report) -> str:
    lines = [
        "| case | parastab | peer | parastab time | peer time | ratio (median, min-max) "
        "| target | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in report.rows:
        if r.case.startswith("rhs / floor"):
            target, met = "<= 1.5x", "yes" if r.ratio <= 1.5 else "no"
            ratio = f"rhs = {r.ratio:.2f}x floor ({r.ratio_min:.2f}-{r.ratio_max:.2f})"
        else:
            target = "" if r.target is None else f">= {r.target:g}x"
            met = "" if r.met is None else ("yes" if r.met else "**no**")
            ratio = f"{r.ratio:.1f}x ({r.ratio_min:.1f}-{r.ratio_max:.1f})"
        if met == "no":
            met = "**no**"
        lines.append(
            f"| {r.case} | {r.ours} | {r.peer} | {fmt_time(r.ours_s)}{r.unit} "
            f"| {fmt_time(r.peer_s)}{r.unit} | {ratio} | {target} | {met} |"
        )
    return "\n".join(lines)


@contextlib.contextmanager
def section(name: str, report: Report) -> Iterator[None]:
    start = time.perf_counter()
    yield
    report.extra.setdefault("section_seconds", {})[name] = time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes: a smoke test for CI")
    parser.add_argument("--json", type=Path, help="write the results to this JSON file")
    parser.add_argument("--repeat", type=int, help="paired rounds of the fast cases")
    parser.add_argument(
        "--only",
        nargs="+",
        choices=(
            "rhs",
            "trajectory",
            "wind",
            "critical",
            "monte_carlo",
            "lambda_p",
            "lag",
            "quaternion",
            "roots",
        ),
        help="run these cases only",
    )
    args = parser.parse_args(argv)
    sizes = QUICK if args.quick else FULL
    if args.repeat:
        sizes = Sizes(**{**asdict(sizes), "repeat": args.repeat})
    chosen = set(
        args.only
        or (
            "rhs",
            "trajectory",
            "wind",
            "critical",
            "monte_carlo",
            "lambda_p",
            "lag",
            "quaternion",
            "roots",
        )
    )
    started = time.perf_counter()
    report = Report(quick=args.quick, sizes=sizes, machine=machine())
    m = report.machine
    built = m["parastab_build_simd_bits"]
    print(
        f"machine: {m.get('cpu', '?')}, {m['usable_cpus']} usable of {m['logical_cpus']} CPUs, "
        f"SIMD {m['simd_bits']}-bit (parastab built for {built or '?'}-bit)"
    )
    if not HAS_BENCH_HOOKS:
        print(f"note: {NO_BENCH_HOOKS}")
    print(f"versions: {m['versions']}")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    try:
        print("\n== peers")
        numba = load_peer("numba_model", report)
        jaxm = load_peer("jax_model", report)
        with section("checks", report):
            check_rhs_peers(report, ps.paper_sample(aero="cubic"), numba, jaxm)
        for name, run in (
            ("rhs", lambda: case_rhs(report, sizes, numba, jaxm)),
            ("trajectory", lambda: case_trajectory(report, sizes, numba)),
            ("wind", lambda: case_wind(report, sizes)),
            ("critical", lambda: case_critical(report, sizes)),
            ("monte_carlo", lambda: case_monte_carlo(report, sizes, numba, jaxm)),
            ("lambda_p", lambda: case_lambda_p(report, sizes)),
            ("lag", lambda: (case_lag(report, sizes), case_lag_runs(report, sizes))),
            ("quaternion", lambda: case_quaternion_runs(report, sizes)),
            ("roots", lambda: case_roots(report, sizes)),
        ):
            if name in chosen:
                with section(name, report):
                    run()
    except DisagreementError as exc:
        print(f"\nDISAGREEMENT: {exc}; no ratio is reported", file=sys.stderr)
        return 1
    report.extra["total_seconds"] = time.perf_counter() - started
    print("\n" + table(report))
    for message in report.skipped:
        print(message)
    print(f"\ntotal {report.extra['total_seconds']:.0f} s")
    if args.json:
        payload = asdict(report)
        for row, r in zip(payload["rows"], report.rows, strict=True):
            row["met"] = r.met if not r.case.startswith("rhs / floor") else r.ratio <= 1.5
        args.json.write_text(json.dumps(payload, indent=1, default=str) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
