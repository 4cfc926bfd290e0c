"""This build's core against another build's, side by side in one process.

    python benches/against_build.py OTHER_CORE_SO [--repeat N] [--quick]

``OTHER_CORE_SO`` is the ``_core`` extension of another build (for example unpacked from the
wheel of the commit before a refactor). Both modules run the same inputs, in alternation, so
the machine's state is shared; each case first checks that the answers agree, then reports
the median time of each and the median of the paired ratios. Nothing here fails on a time;
a disagreement exits with status 1.

Cases: one Fig. 9 trajectory (t* 0–800, rtol 1e-6, output at 801 times), a batch of 2,000
runs in SIMD lanes and 200 in the scalar path (the Monte Carlo engine), and a 10⁵-point λp
sweep.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np

import parastab as ps
from parastab import _core


def load(path: str) -> ModuleType:
    """The extension at ``path``, under a package name of its own (its init is _core's)."""
    spec = importlib.util.spec_from_file_location("other_build._core", path)
    if spec is None or spec.loader is None:
        sys.exit(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def core_system(module: ModuleType, system: ps.System) -> Any:
    return module.CoreSystem(
        dict(system.dimensionless),
        system.aero_parachute.to_dict(),
        system.aero_payload.to_dict(),
        True,
    )


def paired(fns: dict[str, Callable[[], Any]], repeat: int) -> dict[str, list[float]]:
    """Interleaved runs, the order reversed every other round: the second run of a round
    finds the memory the first freed (about 4% of a trajectory here), so a fixed order
    would favour one side."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    names = list(fns)
    for round_ in range(repeat):
        for name in names if round_ % 2 == 0 else names[::-1]:
            start = time.perf_counter()
            fns[name]()
            times[name].append(time.perf_counter() - start)
    return times


def report(case: str, times: dict[str, list[float]]) -> None:
    this, other = times["this"], times["other"]
    ratios = [a / b for a, b in zip(this, other, strict=True)]
    print(
        f"{case:<28} this {statistics.median(this) * 1e3:9.2f} ms   "
        f"other {statistics.median(other) * 1e3:9.2f} ms   "
        f"this/other {statistics.median(ratios):.3f} "
        f"(quartiles {np.quantile(ratios, 0.25):.3f}–{np.quantile(ratios, 0.75):.3f})"
    )


def agree(case: str, a: np.ndarray, b: np.ndarray, tol: float) -> None:
    gap = float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float)), initial=0.0))
    if not gap <= tol:
        sys.exit(f"{case}: the builds disagree by {gap:.3g} (> {tol:.1g})")
    print(f"{case:<28} answers agree to {gap:.2g} (tolerance {tol:.1g})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("other")
    parser.add_argument("--repeat", type=int, default=21)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    other = load(args.other)
    repeat = 3 if args.quick else args.repeat

    system = ps.paper_sample(CNa1=1.0)
    y0 = np.asarray(ps.pitched_state(system, 5.0))
    t_eval = np.linspace(0.0, 800.0, 801)
    mods = {"this": _core, "other": other}
    cores = {k: core_system(m, system) for k, m in mods.items()}

    def trajectory(k: str) -> Callable[[], Any]:
        m, s = mods[k], cores[k]
        return lambda: m.simulate(
            s,
            0.0,
            800.0,
            y0,
            1e-6,
            1e-9,
            list(t_eval),
            False,
            [],
            [],
            np.inf,
            None,
            100_000,
            np.radians(89.0),
        )

    out = {k: trajectory(k)() for k in mods}
    # The same integrator on the same problem: the trajectories are the same bits unless a
    # build changed the arithmetic; 1e-9 is the integration tolerance.
    agree("trajectory", out["this"]["y"], out["other"]["y"], 1e-9)
    report("trajectory", paired({k: trajectory(k) for k in mods}, repeat))

    rng = np.random.default_rng(1)
    for simd, n in ((True, 200 if args.quick else 2000), (False, 50 if args.quick else 200)):
        cna1 = rng.normal(1.0, 0.1, n)
        systems = [system.replace(CNa1=float(c)) for c in cna1]
        pitches = rng.uniform(1.0, 8.0, n)
        y0s = np.array([ps.pitched_state(system, float(p)) for p in pitches])
        per = {k: [core_system(m, s) for s in systems] for k, m in mods.items()}

        def batch(
            k: str, simd: bool = simd, per: dict[str, list[Any]] = per, y0s: Any = y0s
        ) -> Callable[[], Any]:
            m, ss = mods[k], per[k]
            return lambda: m.simulate_batch(
                ss,
                y0s,
                0.0,
                200.0,
                1e-6,
                1e-9,
                100_000,
                np.radians(60.0),
                np.radians(89.0),
                None,
                simd,
            )

        res = {k: batch(k)() for k in mods}
        case = f"batch of {n}, {'lanes' if simd else 'scalar'}"
        for key in ("max_theta3", "t_final", "min_riser_force"):
            agree(f"{case}: {key}", res["this"][key], res["other"][key], 1e-6)
        report(case, paired({k: batch(k) for k in mods}, max(3, repeat // 3)))

    n = 10_000 if args.quick else 100_000
    columns = [rng.uniform(0.05, 1.5, n)]

    # The columns ps.lambda_p builds, sent to each build's sweep.
    from parastab.linear import _check_convention, _sweep_columns

    cols, is_ratio, _ = _sweep_columns({"CNa1": columns[0]})
    convention = _check_convention("paper")

    def sweep(k: str) -> Callable[[], Any]:
        m = mods[k]
        return lambda: m.lambda_p_batch(cols, is_ratio, convention, None)

    try:
        lp = {k: sweep(k)() for k in mods}
    except Exception as e:  # an interface the other build does not share
        print(f"lambda_p sweep skipped: {e}")
        return
    agree("lambda_p sweep", lp["this"], lp["other"], 1e-12)
    report(f"lambda_p sweep of {n}", paired({k: sweep(k) for k in mods}, repeat))


if __name__ == "__main__":
    main()
