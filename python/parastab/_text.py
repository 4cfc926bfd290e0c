"""Text for the command line and the reports: roots, tables, linear analyses.

The tables are Markdown, which reads as well in a terminal as in ``summary.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .linear import DelayAnalysis, LinearAnalysis
from .system import System


def format_root(z: complex) -> str:
    """A root as ``-0.00004 + 1.7435i``: five decimals of the real part, four of Im."""
    if z.imag == 0.0:
        return f"{z.real:+.5f}"
    return f"{z.real:+.5f} {'+' if z.imag > 0 else '-'} {abs(z.imag):.4f}i"


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    """A Markdown table, one string per line."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    # A "|" inside a cell would end it.
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return lines


def _time(value: float) -> str:
    return "never" if math.isinf(value) else f"{value:.4g}"


def linear_report(
    system: System, lin: LinearAnalysis | DelayAnalysis, *, modes: bool = False
) -> list[str]:
    """The G coefficients, the roots, optionally the modes, and λp of one system (with a
    lag: the roots of its lagged characteristic polynomial, or of its quasi-polynomial
    nearest the imaginary axis for a delay)."""
    lines = [
        f"Fr = {system.Fr:.4g}, Fr/Fr_m = {system.Fr / system.Fr_m:.4g}, "
        f"i1 convention: {system.i1_convention}",
        "",
        "G coefficients (Eq. 31):",
        "",
    ]
    half = (len(lin.G) + 1) // 2
    rows = []
    for i in range(half):
        right = i + half
        pair = [f"G{right + 1}", f"{lin.G[right]: .6g}"] if right < len(lin.G) else ["", ""]
        rows.append([f"G{i + 1}", f"{lin.G[i]: .6g}", *pair])
    lines += table(["G", "value", "G", "value"], rows)
    lagged = system.tau1 != 0.0 or system.tau3 != 0.0
    if lagged:
        kind = "delay" if system.lag == "delay" else "first-order lag"
        lines += ["", f"{kind}: tau1 = {system.tau1:g}, tau3 = {system.tau3:g} (t*)"]
    if isinstance(lin, DelayAnalysis):
        lines += [
            "",
            f"Roots of the characteristic quasi-polynomial nearest the imaginary axis "
            f"({lin.zeros_in_box} zeros right of Re = {lin.box_re[0]:.4g}, counted by the "
            "argument principle):",
            "",
        ]
    elif lagged:
        lines += [
            "",
            f"Roots of the lagged characteristic polynomial (degree {lin.roots.size}):",
            "",
        ]
    else:
        lines += ["", "Roots of the characteristic polynomial (Eq. 29):", ""]
    if modes:
        records: list[dict[Any, Any]] = lin.modes.to_dict("records")
        mode_rows = [
            [
                format_root(complex(r["root"])),
                f"{r['natural_frequency']:.4g}",
                f"{r['damping_ratio']:.4g}",
                _time(r["period"]),
                _time(r["time_to_half"]),
                _time(r["time_to_double"]),
            ]
            for r in records
        ]
        header = ["root", "natural frequency", "damping ratio", "period", "t half", "t double"]
        lines += table(header, mode_rows)
        lines += ["", "(frequencies per unit t*, times in t* = C0 t / L)"]
    else:
        lines += [f"  {format_root(complex(z))}" for z in lin.roots]
    verdict = "stable" if lin.lambda_p < 0 else "unstable"
    axial = lin.axial_root if isinstance(lin, LinearAnalysis) else -float(lin.G[14])
    lines += [
        "",
        f"axial root -G15 = {axial:.6g}",
        f"lambda_p = {lin.lambda_p:+.6f}  ({verdict})",
    ]
    return lines
