"""Count the arithmetic instructions one right-hand side executes beyond its floor's.

The floor of ``benches/run.py`` is what one right-hand side's transcendental calls and its
arithmetic cost on the machine. The calls are timed as they are (``floor.rs``); the
arithmetic is timed as this many independent multiplies and adds. This script counts them:
it runs ``benches/rhs_calls.rs`` under callgrind for two numbers of calls, takes the
difference per call, and classifies each executed instruction by its mnemonic (objdump).
``RHS_ARITHMETIC`` and ``RHS_ARITHMETIC_LANES`` in ``floor.rs`` are set so that the floor
executes as many multiplies, adds and divisions as the right-hand side; the script checks
that it does, and if not prints the constants that would make it so and exits 1.

Needs valgrind and objdump. Run from the repository root:

    python benches/count_arith.py
"""

from __future__ import annotations

import collections
import itertools
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BINARY = ROOT / "target" / "release" / "examples" / "rhs_calls"
CALLS = (2_000, 4_000)

# Multiplies, adds and fused multiply-adds, scalar or packed: the arithmetic of the floor.
# Divisions and square roots are timed with the calls; moves, selects, compares and sign
# flips (xor) are not arithmetic here.
ARITHMETIC = ("mul", "add", "div")
CLASSES = {
    "mul": re.compile(r"^v?mul[sp]d$"),
    "add": re.compile(r"^v?(add|sub)[sp]d$"),
    "fma": re.compile(r"^vf(n?)m(add|sub)\d{3}[sp]d$"),
    "div": re.compile(r"^v?div[sp]d$"),
    "sqrt": re.compile(r"^v?sqrt[sp]d$"),
}


def mnemonics() -> dict[int, str]:
    """Address → mnemonic of every instruction of the binary."""
    out = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", str(BINARY)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    table = {}
    for line in out.splitlines():
        m = re.match(r"\s+([0-9a-f]+):\s+(\S+)", line)
        if m:
            table[int(m[1], 16)] = m[2]
    return table


def symbols() -> dict[str, int]:
    """Function name → address, from the binary's symbol table (demangled)."""
    out = subprocess.run(
        ["nm", "-C", str(BINARY)], check=True, capture_output=True, text=True
    ).stdout
    table = {}
    for line in out.splitlines():
        parts = line.split(maxsplit=2)
        if len(parts) == 3 and parts[1] in "tT":
            table[parts[2]] = int(parts[0], 16)
    return table


def executed(
    what: str, kind: str, state: str, n: int
) -> tuple[collections.Counter[int], dict[str, int]]:
    """Executions per instruction address, and each function's lowest executed address."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--dump-instr=yes",
                "--compress-pos=no",
                "--compress-strings=no",
                f"--callgrind-out-file={out}",
                str(BINARY),
                what,
                kind,
                state,
                str(n),
            ],
            check=True,
            capture_output=True,
        )
        counts: collections.Counter[int] = collections.Counter()
        lowest: dict[str, int] = {}
        fn = ""
        skip = False
        cost = 1  # the field of Ir: after the positions (instr, or instr line)
        for line in out.read_text().splitlines():
            if line.startswith("positions:"):
                cost = len(line.split()) - 1
            elif line.startswith("fn="):
                fn = line[3:]
            elif line.startswith("calls="):
                # The next line is the call's inclusive cost, not this function's own.
                skip = True
            elif line.startswith("0x"):
                if skip:
                    skip = False
                    continue
                fields = line.split()
                a = int(fields[0], 16)
                counts[a] += int(fields[cost])
                lowest[fn] = min(lowest.get(fn, a), a)
        return counts, lowest


def load_bias(lowest: dict[str, int], table: dict[str, int]) -> int:
    """The offset between run-time and file addresses (a PIE binary is loaded elsewhere)."""
    biases = collections.Counter(addr - table[fn] for fn, addr in lowest.items() if fn in table)
    bias, votes = biases.most_common(1)[0]
    if votes < 3:
        sys.exit("could not match callgrind's functions to the binary's symbols")
    return bias


def per_call(
    what: str, kind: str, state: str, ops: dict[int, str], table: dict[str, int]
) -> dict[str, float]:
    (c1, low1), (c2, _) = (executed(what, kind, state, n) for n in CALLS)
    bias = load_bias(low1, table)
    classes: collections.Counter[str] = collections.Counter()
    for addr in set(c1) | set(c2):
        mnemonic = ops.get(addr - bias, "")
        for name, pattern in CLASSES.items():
            if pattern.match(mnemonic):
                classes[name] += c2[addr] - c1[addr]
    return {name: classes[name] / (CALLS[1] - CALLS[0]) for name in CLASSES}


def main() -> None:
    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "parastab-core", "--example", "rhs_calls"],
        check=True,
        cwd=ROOT,
    )
    ops, table = mnemonics(), symbols()
    source = (ROOT / "rust" / "parastab-core" / "src" / "floor.rs").read_text()
    agree = True
    for (kind, name), state in itertools.product(
        (("scalar", "RHS_ARITHMETIC"), ("lanes", "RHS_ARITHMETIC_LANES")), ("planar", "3d")
    ):
        rhs, floor = (per_call(what, kind, state, ops, table) for what in ("rhs", "floor"))
        m = re.search(
            name + r": Arithmetic = Arithmetic \{\s*mul: (\d+),\s*add: (\d+),\s*div: (\d+)",
            source,
        )
        if m is None:
            sys.exit(f"{name} not found in floor.rs")
        constant = dict(zip(ARITHMETIC, map(int, m.groups()), strict=True))
        print(f"{kind}, {state} state: instructions per call ({name} = {constant})")
        print(f"  {'':5s} {'rhs':>7s} {'floor':>7s}")
        for k in CLASSES:
            print(f"  {k:5s} {rhs[k]:7.1f} {floor[k]:7.1f}")
        gap = {k: round(rhs[k] - floor[k]) for k in ARITHMETIC}
        if any(gap.values()):
            agree = False
            wanted = {k: constant[k] + gap[k] for k in ARITHMETIC}
            print(f"  the floor differs from the rhs: set {name} to {wanted}")
    if not agree:
        sys.exit(1)
    print("the floor executes the rhs's multiplies, adds and divisions, kind by kind")


if __name__ == "__main__":
    main()
