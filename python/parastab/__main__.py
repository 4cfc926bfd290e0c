"""The ``parastab`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import __version__
from ._errors import ParameterError
from .linear import linear_analysis
from .system import System, paper_sample


def _format_root(z: complex) -> str:
    if z.imag == 0.0:
        return f"{z.real:+.5f}"
    return f"{z.real:+.5f} {'+' if z.imag > 0 else '-'} {abs(z.imag):.4f}i"


def _print_linear(title: str, system: System) -> None:
    lin = linear_analysis(system)
    print(f"## {title}")
    print(
        f"Fr = {system.Fr:.4g}, Fr/Fr_m = {system.Fr / system.Fr_m:.4g}, "
        f"i1 convention: {system.i1_convention}"
    )
    print("G coefficients (Eq. 31):")
    for i, g in enumerate(lin.G, start=1):
        print(f"  G{i:<2d} = {g: .6g}")
    print("roots of the characteristic polynomial (Eq. 29):")
    for z in lin.roots:
        print(f"  {_format_root(complex(z))}")
    print(f"axial root -G15 = {lin.axial_root:.6g}")
    print(f"lambda_p = {lin.lambda_p:+.6f}  ({'stable' if lin.lambda_p < 0 else 'unstable'})")
    print()


def _paper(_: argparse.Namespace) -> int:
    _print_linear("Baseline sample, Eqs. 32-33 (C_Na1 = 0.1)", paper_sample())
    _print_linear("Modified parachute, Eq. 34 (C_Na1 = 1.0)", paper_sample(CNa1=1.0))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 success, 1 failure, 2 usage)."""
    parser = argparse.ArgumentParser(
        prog="parastab",
        description="Dynamic stability of a nonrigid parachute and payload (Wolf, 1971).",
    )
    parser.add_argument("--version", action="version", version=f"parastab {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    paper = commands.add_parser(
        "paper", help="print the paper sample's linear stability analysis (Eqs. 31-34)"
    )
    paper.set_defaults(run=_paper)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        code: int = args.run(args)
    except ParameterError as exc:
        print(f"parastab: error: {exc}", file=sys.stderr)
        return 1
    return code


if __name__ == "__main__":
    sys.exit(main())
