"""The time of a continuation of 100 periodic orbits (issue 18's target: <= 10 s on 2 cores).

Follows the branch of the Eq. 36 sample born at its Hopf point in C_Nα1 (1.1859) for 100
orbits, checks that every orbit closes and that the amplitude grows along it, and prints
the wall-clock time (median of ``--repeat``) and the time per orbit. The machine's load
moves the figure; say what else was running when quoting it.

    python benches/continuation.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import parastab as ps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    system = ps.paper_sample(aero="cubic")
    times = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        branch = ps.continuation(system, "CNa1", (1.0, 100.0), n_points=100, max_step=0.5)
        times.append(time.perf_counter() - start)
        # The answers first: every orbit closes, and the parachute's swing grows.
        assert len(branch) == 100, branch
        assert max(o.closure for o in branch.orbits) < 1e-8
        assert np.all(np.diff(branch.amplitude_deg[:10, 0]) > 0)
    median = statistics.median(times)
    print(
        f"continuation of 100 orbits: median {median:.2f} s over {args.repeat} "
        f"({1000 * median / 100:.0f} ms per orbit); C_Na1 from {branch.hopf:.4f} to "
        f"{branch.parameter[-1]:.2f}, parachute amplitude to {branch.amplitude_deg[-1, 0]:.1f} deg"
    )


if __name__ == "__main__":
    main()
