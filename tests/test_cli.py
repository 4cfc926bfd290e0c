"""The command line, run as a user runs it."""

from __future__ import annotations

import re
import subprocess
import sys


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "parastab", *args], capture_output=True, text=True, timeout=120
    )


def test_paper_prints_the_linear_analysis() -> None:
    out = run("paper")
    assert out.returncode == 0, out.stderr
    assert "G15" in out.stdout and "lambda_p" in out.stdout
    values = [float(v) for v in re.findall(r"lambda_p = ([+-][0-9.]+)", out.stdout)]
    # model.md §6: baseline λp ≈ +0.038 (unstable); the CNa1 = 1 system is just stable,
    # its least-damped root being −0.00004 ± 1.744i. 3 printed decimals of 0.038 → ±0.001.
    assert len(values) == 2
    assert abs(values[0] - 0.038) < 0.001
    assert -1e-4 < values[1] < 0
    assert re.search(r"-0\.0000\d [+-] 1\.74\d\di", out.stdout), out.stdout


def test_usage_errors_exit_2() -> None:
    assert run().returncode == 2
    bad = run("no-such-command")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
    assert run("--help").returncode == 0
