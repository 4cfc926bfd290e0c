"""Benchmark: parastab.simulate (Rust) against parastab.reference.simulate (scipy).

The Fig. 9 case of the paper: the Eq. 36 system pitched 5°, t* from 0 to 800,
rtol 1e-6, atol 1e-8. The two must agree before a ratio is reported. The runs are
paired and interleaved in one process; medians are quoted.

    python benches/simulate_vs_reference.py [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

import parastab as ps
from parastab.reference import integrate as ref

T_END = 800.0
RTOL, ATOL = 1e-6, 1e-8
# Both integrators keep the local error near 1e-6; over 800 t* the payload pitch of the two
# may drift apart by ~1e-4 rad. 1e-3 rad (0.06°) separates agreement from a wrong model.
AGREE_RAD = 1e-3


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="paired runs (default 5)")
    args = parser.parse_args(argv)

    system = ps.paper_sample("cubic")
    y0 = ps.pitched_state(system, 5.0)
    grid = np.linspace(0.0, T_END, 401)
    th3 = ps.STATE_NAMES.index("th3")

    def rust() -> object:
        return ps.simulate(system, (0.0, T_END), y0, rtol=RTOL, atol=ATOL, t_eval=grid)

    def python() -> object:
        return ref.simulate(system, (0.0, T_END), y0, rtol=RTOL, atol=ATOL, t_eval=grid)

    a, b = rust(), python()
    gap = float(np.max(np.abs(a.y[th3] - b.y[th3])))  # type: ignore[attr-defined]
    print(f"agreement: max |theta3 rust - reference| = {gap:.2e} rad (limit {AGREE_RAD:g})")
    if not gap < AGREE_RAD:
        print("the answers disagree; no ratio reported", file=sys.stderr)
        return 1

    rust_times, ref_times = [], []
    for _ in range(args.repeat):
        for f, times in ((rust, rust_times), (python, ref_times)):
            start = time.perf_counter()
            f()
            times.append(time.perf_counter() - start)
    ratios = [r / s for r, s in zip(ref_times, rust_times, strict=True)]
    print(f"rust      median {statistics.median(rust_times) * 1e3:9.2f} ms")
    print(f"reference median {statistics.median(ref_times) * 1e3:9.2f} ms")
    print(
        f"ratio (paired) median {statistics.median(ratios):.0f}x, "
        f"min {min(ratios):.0f}x, max {max(ratios):.0f}x over {args.repeat} pairs"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
