"""Ctrl-C stops every long call, and studies and batches keep their finished runs.

Each case runs ``interrupt_child.py`` in a subprocess, whose SIGINT lands inside the call
into Rust (see its docstring). The calls would run for hours; that they come back at all
shows the interrupt works. How fast they come back is not asserted here (the machine may
be loaded): ``benches/interrupts.py`` measures it. The timeout only keeps a broken build
from hanging the suite.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

CHILD = Path(__file__).with_name("interrupt_child.py")


def interrupted(scenario: str) -> dict[str, Any]:
    done = subprocess.run(
        [sys.executable, str(CHILD), scenario],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    out: dict[str, Any] = json.loads(done.stdout)
    assert out["latency"] is not None, "the signal was never sent"
    # The same process then runs a small study as if nothing had happened.
    assert out["next_call_rows"] == 1
    return out


@pytest.mark.parametrize("scenario", ["simulate", "simulate_with_python_event", "lambda_p_sweep"])
def test_a_long_call_raises_keyboard_interrupt(scenario: str) -> None:
    assert interrupted(scenario)["outcome"] == "KeyboardInterrupt"


def test_a_batch_returns_its_finished_runs() -> None:
    out = interrupted("simulate_batch")
    assert out["outcome"] == "returned" and out["interrupted"]
    status = out["status"]
    # The four 12° runs diverge within t* ≈ 25 and finish; the 5° runs never end.
    assert status[:4] == [1, 1, 1, 1]
    assert len(status) == 4004 and set(status[4:]) == {-2}
    assert out["nan_when_interrupted"]
    assert len(out["warnings"]) == 1
    assert "keeping the 4 of 4004 runs finished" in out["warnings"][0]


def test_a_study_in_one_chunk_keeps_the_samples_finished_in_it() -> None:
    out = interrupted("monte_carlo_one_chunk")
    assert out["outcome"] == "returned" and out["interrupted"]
    samples = out["samples"]
    # Some samples pitched past ~8° diverge and finish at once; the rest were in flight.
    assert 0 < len(samples) < 2000
    assert samples == sorted(set(samples))
    assert -2 not in out["status"]
    assert out["warnings"] == [f"interrupted: keeping the {len(samples)} samples finished"]


def test_the_command_line_exits_130_with_one_line() -> None:
    out = interrupted("command_line")
    assert out["outcome"] == "returned" and out["exit"] == 130
    lines = out["stderr"].splitlines()
    assert len(lines) == 1 and "Traceback" not in out["stderr"], out["stderr"]
