"""Benchmark: a λp sweep in Rust (ps.lambda_p) against numpy's batched eigenvalues.

The sweep draws C_Nα1, r1g, r21 and Fr at random around the paper sample. The reference
is `numpy.linalg.eigvals` on the stack of 7×7 state matrices, which are formed beforehand
by `parastab.reference.linear` and not timed; parastab's time includes forming the G's
and the polynomial. The answers must agree before the ratio is reported.

    python benches/lambda_p_sweep.py [--points N] [--repeat R]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

# A 7×7 eigenproblem gains nothing from BLAS threads, and idle OpenBLAS threads spin for a
# while after each call, stealing the cores from the rayon threads measured next.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import parastab as ps  # noqa: E402
from parastab.reference import linear as ref  # noqa: E402
from parastab.reference import params as ref_params  # noqa: E402

AGREE = 1e-9  # λp of both within rounding of a well-conditioned 7×7 eigenproblem


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)

    rng = np.random.default_rng(1971)
    n = args.points
    sweep = {
        "CNa1": rng.uniform(0.05, 1.5, n),
        "r1g": rng.uniform(0.01, 0.2, n),
        "r21": rng.uniform(1.0, 10.0, n),
        "Fr": rng.uniform(8.0, 60.0, n),
    }
    matrices = np.empty((n, 7, 7))
    for i in range(n):
        system = ref_params.paper_sample(**{k: float(v[i]) for k, v in sweep.items()})
        matrices[i] = ref.state_matrix(ref.g_coefficients(system))

    rust = ps.lambda_p(**sweep)  # also warms up the pools and the caches
    numpy_lp = np.linalg.eigvals(matrices).real.max(axis=1)
    gap = float(np.max(np.abs(rust - numpy_lp)))
    print(f"agreement: max |lambda_p rust - numpy| = {gap:.2e} (limit {AGREE:g}) over {n} points")
    if not gap < AGREE:
        print("the answers disagree; no ratio reported", file=sys.stderr)
        return 1

    runs: dict[str, list[float]] = {"rust 1 thread": [], "rust 2 threads": [], "numpy eigvals": []}
    for _ in range(args.repeat):
        for name, f in (
            ("rust 1 thread", lambda: ps.lambda_p(n_threads=1, **sweep)),
            ("rust 2 threads", lambda: ps.lambda_p(n_threads=2, **sweep)),
            ("numpy eigvals", lambda: np.linalg.eigvals(matrices)),
        ):
            start = time.perf_counter()
            f()
            runs[name].append(time.perf_counter() - start)
    for name, times in runs.items():
        per = statistics.median(times) / n
        print(f"{name:15s} median {per * 1e9:8.1f} ns per point, {1 / per:12.3e} points/s")
    one, two, numpy_t = (runs[k] for k in runs)
    print(
        f"ratio numpy / rust 1 thread (paired median): "
        f"{statistics.median(b / a for a, b in zip(one, numpy_t, strict=True)):.1f}x"
    )
    print(
        f"ratio numpy / rust 2 threads (paired median): "
        f"{statistics.median(b / a for a, b in zip(two, numpy_t, strict=True)):.1f}x"
    )
    print(
        f"2-thread speed-up: {statistics.median(a / b for a, b in zip(one, two, strict=True)):.2f}x"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
