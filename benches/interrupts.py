"""How fast each long call answers Ctrl-C: the latency from SIGINT to its return or raise.

Runs every scenario of ``tests/interrupt_child.py`` (a fresh process each time, the signal
landing inside the Rust work) ``--repeat`` times and prints the median and the largest
latency. The project promises at most one second; the tests check what the calls do, this
measures how fast.

    python benches/interrupts.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = Path(__file__).parents[1] / "tests" / "interrupt_child.py"
SCENARIOS = (
    "simulate",
    "simulate_with_python_event",
    "simulate_batch",
    "monte_carlo_one_chunk",
    "lambda_p_sweep",
    "command_line",
)


def latency(scenario: str) -> float:
    done = subprocess.run(
        [sys.executable, str(CHILD), scenario], capture_output=True, text=True, check=True
    )
    value = json.loads(done.stdout)["latency"]
    if value is None:
        raise RuntimeError(f"{scenario}: the signal was never sent")
    return float(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    repeat = parser.parse_args().repeat
    print(f"{'call':<28} {'median':>8} {'max':>8}   (seconds from SIGINT, {repeat} runs)")
    worst = 0.0
    for scenario in SCENARIOS:
        times = [latency(scenario) for _ in range(repeat)]
        worst = max(worst, max(times))
        print(f"{scenario:<28} {statistics.median(times):8.3f} {max(times):8.3f}")
    print(f"largest: {worst:.3f} s ({'within' if worst <= 1.0 else 'OVER'} the 1 s promise)")


if __name__ == "__main__":
    main()
