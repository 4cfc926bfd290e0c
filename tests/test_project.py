"""The house rules that a reader cannot see from one file."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "python" / "parastab" / "reference"
# Pure-Python modules the reference may lean on: data and validation, no Rust.
PURE = {"parastab._errors", "parastab._sample", "parastab.aero"}


def quick_start() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Quick start.*?```sh\n(.*?)```", text, re.S)
    assert block, "README has a Quick start with one sh block"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_quick_start_is_two_lines_and_ci_runs_the_second() -> None:
    lines = quick_start()
    assert len(lines) == 2
    assert lines[1] in (ROOT / ".ci" / "run").read_text()


def test_reference_never_imports_the_extension() -> None:
    for path in sorted(REFERENCE.glob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                if node.level == 2:  # from .. import x / from ..x import y
                    names = (
                        [f"parastab.{node.module}"]
                        if node.module
                        else [f"parastab.{a.name}" for a in node.names]
                    )
                elif node.level == 0:
                    names = [node.module or ""]
                else:
                    names = []  # within the reference itself
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                if name.startswith("parastab"):
                    assert name in PURE, f"{path.name} imports {name}"


def test_readme_tour_runs() -> None:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## A tour\n\n```python\n(.*?)```", text, re.S)
    assert block, "README has a tour in one python block"
    exec(compile(block.group(1), "README.md", "exec"), {})


def test_no_state_count_or_index_is_written_into_the_package() -> None:
    """Every index comes from the core's layout (``parastab._layout``), so a model with
    other states (quaternions, an elastic riser, lag states) needs no edit here. The
    reference keeps its own copy on purpose: it must not lean on the core."""
    import parastab as ps

    n_states, n_dynamic = len(ps.STATE_NAMES), ps._layout.N_DYNAMIC
    pitch = ps._layout.PITCH
    angles = ps._layout.ANGLES
    patterns = [
        # A count on its own, not part of a name (r21), a decimal (1.21) or a label ({21}).
        rf"(?<![\w.{{]){n_states}(?![\w.}}])",
        rf"(?<![\w.{{]){n_dynamic}(?![\w.}}])",
        rf"\[\s*{pitch[0]}\s*,\s*{pitch[1]}\s*,\s*{pitch[2]}\s*\]",
        rf"\[\s*{angles[0]}\s*:\s*{angles[-1] + 1}\s*\]",
        *(rf"\by\s*\[\s*{k}\s*\]" for k in range(n_states)),
    ]
    found = []
    for path in sorted((ROOT / "python" / "parastab").glob("*.py")):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if any(re.search(p, line) for p in patterns):
                found.append(f"{path.name}:{number}: {line.strip()}")
    assert not found, "\n".join(found)


def test_import_parastab_leaves_scipy_and_pandas_for_later() -> None:
    # scipy.stats alone took most of a second; they are imported where they are used.
    code = (
        "import sys, parastab\n"
        "heavy = [m for m in ('scipy', 'pandas', 'matplotlib') if m in sys.modules]\n"
        "sys.exit(str(heavy) if heavy else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr


def test_the_licenses_docs_and_examples_go_into_the_sdist() -> None:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    meta = project["project"]
    assert meta["license"] == "MIT OR Apache-2.0"
    for name in meta["license-files"]:
        assert "Permission is hereby granted" in (ROOT / name).read_text() or (
            "Apache License" in (ROOT / name).read_text()
        ), name
    included = {i["path"] for i in project["tool"]["maturin"]["include"] if i["format"] == "sdist"}
    assert {"docs/**/*", "examples/**/*"} <= included
    # What the CLI's help and the README point to is there.
    assert (ROOT / "docs" / "case-files.md").is_file() and (ROOT / "docs" / "theory.md").is_file()
