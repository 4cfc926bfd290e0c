"""``ps.show_config()``: the version, the SIMD path the ensembles use, and the CPU's
features, for bug reports and for checking that a wheel suits the machine."""

from __future__ import annotations

import platform
import sys

from . import _core


def config_text() -> str:
    """The lines :func:`show_config` prints."""
    c = _core.build_config()
    lanes, bits = int(c["lanes"]), int(c["register_bits"])
    registers = "one register" if bits >= 64 * lanes else f"{64 * lanes // bits} registers"
    missing = list(c["missing_features"])
    lines = [
        f"parastab {_core.__version__}",
        f"python {platform.python_version()} ({sys.implementation.name}), {platform.machine()}",
        f"SIMD ensembles: {lanes} f64 lanes in {registers} of {bits} bits",
        "compiled for: " + (", ".join(c["compiled_features"]) or "baseline"),
        "CPU has: " + (", ".join(c["cpu_features"]) or "none of the listed features"),
    ]
    if missing:
        lines.append("WARNING: this build uses " + ", ".join(missing) + ", which this CPU lacks")
    return "\n".join(lines)


def show_config() -> None:
    """Print the version, the SIMD path of the ensembles, the instruction-set features the
    build was compiled for and those the CPU has.

    >>> import parastab as ps
    >>> ps.show_config()  # doctest: +ELLIPSIS
    parastab ...
    python ...
    SIMD ensembles: 4 f64 lanes in ...
    compiled for: ...
    CPU has: ...
    """
    print(config_text())
