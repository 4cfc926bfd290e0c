"""The command line, run as a user runs it: in a fresh directory, through ``python -m``."""

from __future__ import annotations

import collections
import contextlib
import copy
import importlib.util
import io
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from matplotlib import image

import parastab as ps
from parastab import _core
from parastab.__main__ import main

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
Paper = tuple[subprocess.CompletedProcess[str], Path]
PNGS = {
    "fig5_lambda_p_CNa1_CT1.png",
    "fig6_lambda_p_r1g.png",
    "fig7_lambda_p_r21.png",
    "fig8_lambda_p_Fr.png",
    "fig9_response.png",
    "fig9_lag.png",
    "root_locus_CNa1.png",
    "lag_lambda_p_tau.png",
    "bifurcation_CNa1.png",
}


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "parastab", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


def assert_usage_error(out: subprocess.CompletedProcess[str], *phrases: str) -> None:
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    for phrase in phrases:
        assert phrase in out.stderr, out.stderr


def assert_not_blank(png: Path) -> None:
    pixels = image.imread(png)
    assert pixels.ndim == 3 and min(pixels.shape[:2]) > 100, pixels.shape
    # A drawn figure has many colours; a blank one has one.
    colours = np.unique(pixels.reshape(-1, pixels.shape[2]), axis=0)
    assert pixels.std() > 0.01 and len(colours) > 20, (png, len(colours))


@pytest.fixture(scope="module")
def paper(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[subprocess.CompletedProcess[str], Path]:
    """``parastab paper`` once, in an empty directory, with the default --out."""
    cwd = tmp_path_factory.mktemp("paper")
    return run("paper", cwd=cwd), cwd / "parastab-paper"


# --- parastab paper ----------------------------------------------------------------------


def test_paper_prints_the_linear_analysis(
    paper: Paper,
) -> None:
    out, _ = paper
    assert out.returncode == 0, out.stderr
    assert "G15" in out.stdout and "lambda_p" in out.stdout
    values = [float(v) for v in re.findall(r"lambda_p = ([+-][0-9.]+)", out.stdout)]
    # docs/theory.md §2.7: baseline λp ≈ +0.038 (unstable); the CNa1 = 1 system is just stable,
    # its least-damped root being −0.00004 ± 1.744i. 3 printed decimals of 0.038 → ±0.001.
    assert len(values) == 2
    assert abs(values[0] - 0.038) < 0.001
    assert -1e-4 < values[1] < 0
    assert re.search(r"-0\.0000\d [+-] 1\.74\d\di", out.stdout), out.stdout


def test_paper_writes_its_files(paper: Paper) -> None:
    out, folder = paper
    assert out.returncode == 0, out.stderr
    assert {p.name for p in folder.iterdir()} == PNGS | {"summary.md", "summary.json"}
    for name in PNGS:
        assert_not_blank(folder / name)
    markdown = (folder / "summary.md").read_text()
    assert markdown.strip() in out.stdout  # the same summary, printed
    for name in PNGS:
        assert f"]({name})" in markdown


def test_paper_summary_has_the_eq34_roots(
    paper: Paper,
) -> None:
    _, folder = paper
    summary = json.loads((folder / "summary.json").read_text())
    roots = [complex(re_, im) for re_, im in summary["modified"]["roots"]]
    # Eq. 34 as printed, (real, imaginary, decimals printed of each), one per pair and λ7.
    printed = [
        (-0.00004, 1.74, 5, 2),
        (-0.0133, 0.208, 4, 3),
        (-0.0048, 0.059, 4, 3),
        (-0.0026, 0.0, 4, 0),
    ]
    for (re_, im, d_re, d_im), z in zip(printed, roots[::2], strict=True):
        # Half a unit of the last printed digit (rounding), plus 1% because the paper never
        # prints Fr: Fr = 19.7 reproduces every root to about 1% (docs/theory.md §3.8, §2.7).
        assert abs(z.real - re_) <= 0.5 * 10**-d_re + 0.01 * abs(re_), (z, re_)
        assert abs(z.imag - im) <= 0.5 * 10**-d_im + 0.01 * abs(im), (z, im)
    assert np.conj(roots[0]) == roots[1]
    # docs/theory.md §2.7 item 3.
    assert summary["baseline"]["lambda_p"] == pytest.approx(0.038, abs=0.001)


def test_paper_summary_has_eq35_and_fig9(
    paper: Paper,
) -> None:
    _, folder = paper
    summary = json.loads((folder / "summary.json").read_text())
    # Eq. 35 (docs/theory.md §2.7 item 2), in degrees after a 1° pitch: the θ3 terms of the two
    # heavily damped pairs, 3 printed decimals → ±0.0005.
    th3 = summary["eq35"]["th3"]
    assert (th3[1]["A"], th3[1]["B"]) == pytest.approx((-0.879, -0.166), abs=5e-4)
    assert (th3[2]["A"], th3[2]["B"]) == pytest.approx((1.873, 0.539), abs=5e-4)
    fig9 = summary["fig9"]
    # docs/theory.md §2.7 item 6: 5° bounded, payload pitch peaking near 12°; 10° diverges, θ3
    # passing 85° before t* ≈ 25; 1° within about 0.05° of the linear solution.
    assert fig9["5"]["status"] == 0 and 11.0 < fig9["5"]["max_abs_th3_deg"] < 13.0
    assert fig9["10"]["t_th3_85deg"] < 25.0
    assert fig9["1"]["max_abs_th3_nonlinear_minus_linear_deg"] < 0.06
    # The boundaries found on the way: λp is positive at the baseline r1g = 0.05 and
    # negative at 0.01 (docs/theory.md §2.7 item 4), so r1g's boundary lies between them.
    r1g = next(b for b in summary["boundaries"] if b["figure"] == "fig6")
    assert r1g["held"] == {"CNa1": 0.1} and len(r1g["values"]) == 1
    assert 0.01 < r1g["values"][0] < 0.05


def test_paper_out_option(tmp_path: Path) -> None:
    out = run("paper", "--out", str(tmp_path / "here"))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "here" / "summary.json").is_file()


# --- usage -------------------------------------------------------------------------------


def test_usage_errors_exit_2() -> None:
    assert run().returncode == 2
    bad = run("no-such-command")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
    assert run("--help").returncode == 0
    assert_usage_error(run("analyze"), "CASE.toml")
    case = str(EXAMPLES / "montecarlo.toml")
    assert_usage_error(run("montecarlo", case, "--threads", "0"), "thread count")


@pytest.mark.parametrize("command", ["paper", "analyze", "simulate", "montecarlo"])
def test_every_command_has_help(command: str) -> None:
    out = run(command, "--help")
    assert out.returncode == 0 and out.stdout.startswith(f"usage: parastab {command}")


def test_a_bad_case_file_exits_2_naming_file_and_key(tmp_path: Path) -> None:
    text = (EXAMPLES / "paper_sample.toml").read_text().replace("r1g = 0.05", "r1g = 1.5")
    case = tmp_path / "bad.toml"
    case.write_text(text)
    for command in ("analyze", "simulate", "montecarlo"):
        assert_usage_error(run(command, str(case)), f"{case}: system.ratios.r1g:", "(0, 1)")
    assert_usage_error(run("analyze", str(tmp_path / "none.toml")), "cannot read the case file")


# --- analyze, simulate, montecarlo -------------------------------------------------------


def test_analyze_prints_roots_modes_and_lambda_p() -> None:
    out = run("analyze", str(EXAMPLES / "paper_sample.toml"))
    assert out.returncode == 0, out.stderr
    # The Eq. 36 system's linear terms are the modified parachute's (Eq. 34).
    assert re.search(r"-0\.0000\d \+ 1\.74\d\di", out.stdout)
    assert "damping ratio" in out.stdout and "period" in out.stdout
    (lp,) = re.findall(r"lambda_p = ([+-][0-9.]+)  \(stable\)", out.stdout)
    assert -1e-4 < float(lp) < 0


def test_simulate_writes_csv_and_plot(tmp_path: Path) -> None:
    csv = tmp_path / "run.csv"
    out = run("simulate", str(EXAMPLES / "paper_sample.toml"), "--plot", "--out", str(csv))
    assert out.returncode == 0, out.stderr
    frame = pd.read_csv(csv)
    assert list(frame.columns[:3]) == ["t", "u1", "v1"]
    assert list(frame.columns[-2:]) == ["riser_force", "constraint_residual"]
    assert frame["t"].iloc[-1] == pytest.approx(800.0)
    # docs/theory.md §2.7 item 6: bounded at 5°, the payload pitch peaking near 12°.
    assert 11.0 < np.degrees(frame["th3"].abs().max()) < 13.0
    assert "angle: th3 reaches ±10 deg" in out.stdout  # the case's events are reported
    assert_not_blank(tmp_path / "run.png")


@pytest.mark.parametrize("lag", ["first_order", "delay"])
def test_simulate_a_lagged_case(tmp_path: Path, lag: str) -> None:
    # A canopy lag from the case file (docs/case-files.md): first order adds the lag states
    # as columns, a delay keeps Wolf's (docs/theory.md §5.2); both runs match simulate's.
    text = (EXAMPLES / "paper_sample.toml").read_text()
    text = text.replace("[system.ratios]\n", f'[system.ratios]\ntau1 = 0.6\nlag = "{lag}"\n', 1)
    path = tmp_path / "lagged.toml"
    path.write_text(text)
    csv = tmp_path / "lagged.csv"
    out = run("simulate", str(path), "--out", str(csv))
    assert out.returncode == 0, out.stderr
    frame = pd.read_csv(csv)
    case = ps.load_case(path)
    names = list(case.system.state_names)
    assert list(frame.columns[1 : 1 + len(names)]) == names
    assert ("a1x" in names) == (lag == "first_order")
    res = case.simulate()
    assert frame["th3"].to_numpy() == pytest.approx(res.y[names.index("th3")], abs=1e-12)


def test_simulate_default_output_is_beside_the_user(tmp_path: Path) -> None:
    out = run("simulate", str(EXAMPLES / "physical_units.toml"), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert len(pd.read_csv(tmp_path / "physical_units.csv")) == 2001  # n_output


def test_simulate_output_formats(tmp_path: Path) -> None:
    case = str(EXAMPLES / "tabulated.toml")
    assert_usage_error(run("simulate", case, "--out", str(tmp_path / "x.txt")), ".csv, .parquet")
    parquet = tmp_path / "x.parquet"
    out = run("simulate", case, "--out", str(parquet))
    if importlib.util.find_spec("pyarrow") or importlib.util.find_spec("fastparquet"):
        assert out.returncode == 0, out.stderr
        assert "th3" in pd.read_parquet(parquet).columns
    else:
        assert_usage_error(out, "needs pyarrow", "pip install pyarrow")
        assert not parquet.exists()


def test_an_output_that_cannot_be_placed_is_a_usage_error_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    case = str(EXAMPLES / "paper_sample.toml")
    (tmp_path / "folder.csv").mkdir()
    for out, phrase in [
        (tmp_path / "missing" / "x.csv", "does not exist"),
        (tmp_path / "folder.csv", "is a directory"),
    ]:
        code, stdout, err = run_main(capsys, "simulate", case, "--out", str(out))
        assert code == 2 and stdout == "", err  # nothing was run
        assert_one_line(err)
        assert f"--out {out}: " in err and phrase in err


def test_a_failed_integration_exits_1(tmp_path: Path) -> None:
    text = (EXAMPLES / "paper_sample.toml").read_text()
    case = tmp_path / "short.toml"
    case.write_text(text.replace("rtol = 1e-8", "rtol = 1e-8\nmax_steps = 3"))
    out = run("simulate", str(case), "--out", str(tmp_path / "short.csv"))
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert "maximum number of steps" in out.stderr


def test_montecarlo_reports_the_probability_with_its_interval(tmp_path: Path) -> None:
    text = (EXAMPLES / "montecarlo.toml").read_text()
    case = tmp_path / "mc.toml"
    case.write_text(text.replace("n = 400", "n = 32").replace("t_end = 200.0", "t_end = 60.0"))
    csv = tmp_path / "mc.csv"
    out = run("montecarlo", str(case), "--out", str(csv), "--threads", "2")
    assert out.returncode == 0, out.stderr
    assert "monte carlo" in out.stderr  # the progress bar
    summary = pd.read_csv(csv)
    assert len(summary) == 32
    match = re.search(
        r"P\(divergence\) = ([0-9.]+) +\(95% Wilson interval ([0-9.]+) to ([0-9.]+)", out.stdout
    )
    assert match, out.stdout
    p, lo, hi = (float(v) for v in match.groups())
    assert p == pytest.approx(summary["diverged"].mean(), abs=5e-5)  # 4 printed decimals
    assert lo <= p <= hi and hi - lo > 0
    # Samples pitched up to 12° include the 10° case of Fig. 9 that diverges, and the 5°
    # one that does not: neither outcome is certain.
    assert 0.0 < p < 1.0


def test_montecarlo_needs_its_table() -> None:
    out = run("montecarlo", str(EXAMPLES / "tabulated.toml"), "--no-progress")
    assert_usage_error(out, "montecarlo: the case file has no [montecarlo] table")


def test_the_readme_figure_is_there() -> None:
    readme = (ROOT / "README.md").read_text()
    assert "(docs/fig9.png)" in readme and "parastab paper" in readme
    assert_not_blank(ROOT / "docs" / "fig9.png")


# --- the exit-code contract, in process ----------------------------------------------------


def run_main(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``parastab ARGS`` through ``main(argv)``: its exit code, stdout and stderr."""
    try:
        code = main(list(args))
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code if isinstance(exc.code, int) else 2
    except KeyboardInterrupt:  # would stop pytest itself
        pytest.fail("KeyboardInterrupt escaped main()")
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line(err: str) -> None:
    assert "Traceback" not in err, err
    assert err.startswith("parastab") and err.count("\n") == 1 and err.endswith("\n"), err


def test_threads_past_the_pool_limit_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    case = str(EXAMPLES / "montecarlo.toml")
    code, _, err = run_main(capsys, "montecarlo", case, "--threads", "257", "--no-progress")
    assert code == 2 and "from 1 to 256" in err and "Traceback" not in err, err
    assert err.splitlines()[-1].startswith("parastab montecarlo: error: argument --threads")


def test_a_pitch_past_the_euler_guard_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (EXAMPLES / "paper_sample.toml").read_text()
    case = tmp_path / "guard.toml"
    case.write_text(text.replace("t_end = 800.0", "t_end = 800.0\neuler_guard_deg = 3.0"))
    code, _, err = run_main(capsys, "simulate", str(case), "--out", str(tmp_path / "g.csv"))
    assert code == 2, err
    assert_one_line(err)
    assert f"{case}: initial.pitch_deg: = 5.0 is out of range" in err
    assert not (tmp_path / "g.csv").exists()


@pytest.mark.parametrize(
    ("edit", "command"),
    [
        (("Fr = 19.7", "Fr = 1" + "0" * 400), "simulate"),
        (("rtol = 1e-8", "rtol = 1e-8\nmax_steps = " + "9" * 40), "simulate"),
        (("rtol = 1e-8", "rtol = 1e-8\nn_output = 10000000000000"), "simulate"),
        (("Fr = 19.7", "Fr = " + "[" * 5000 + "]" * 5000), "simulate"),
        (("Fr = 19.7", "Fr = " + "{a = " * 5000 + "1" + "}" * 5000), "simulate"),
    ],
    ids=["huge int", "huge max_steps", "huge n_output", "deep arrays", "deep tables"],
)
def test_bad_case_files_that_gave_tracebacks_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], edit: tuple[str, str], command: str
) -> None:
    text = (EXAMPLES / "paper_sample.toml").read_text()
    assert edit[0] in text
    case = tmp_path / "bad.toml"
    case.write_text(text.replace(*edit))
    code, _, err = run_main(capsys, command, str(case), "--out", str(tmp_path / "x.csv"))
    assert code == 2, err
    assert_one_line(err)
    assert err.startswith(f"parastab: error: {case}: ")


def test_montecarlo_n_past_the_maximum_exits_2_at_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (EXAMPLES / "montecarlo.toml").read_text()
    case = tmp_path / "huge.toml"
    case.write_text(text.replace("n = 400", "n = 1000000000000"))
    code, _, err = run_main(capsys, "montecarlo", str(case), "--out", str(tmp_path / "m.csv"))
    assert code == 2, err
    assert_one_line(err)
    assert "montecarlo.n: = 1000000000000 is out of range" in err


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_a_device_as_the_case_file_exits_2(capsys: pytest.CaptureFixture[str], device: str) -> None:
    if not Path(device).exists():
        pytest.skip(f"no {device} here")
    code, _, err = run_main(capsys, "analyze", device)
    assert code == 2
    assert_one_line(err)
    assert "not a regular file" in err


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_as_the_case_file_exits_2_without_waiting(tmp_path: Path) -> None:
    fifo = tmp_path / "case.toml"
    os.mkfifo(fifo)
    # run()'s timeout is a safety net only: the regular-file check never opens the FIFO.
    out = run("analyze", str(fifo))
    assert_usage_error(out, f"{fifo}: cannot read the case file: it is not a regular file")


@pytest.mark.parametrize("where", ["parsing", "loading", "running"])
def test_ctrl_c_at_any_moment_exits_130_with_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], where: str
) -> None:
    def interrupt(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    import parastab.__main__ as cli

    target = {"parsing": "_parser", "loading": "load_case", "running": "linear_analysis"}
    monkeypatch.setattr(cli, target[where], interrupt)
    code, _, err = run_main(capsys, "analyze", str(EXAMPLES / "paper_sample.toml"))
    assert code == 130
    assert err == "parastab: error: interrupted\n"


def test_running_out_of_memory_is_a_failed_analysis(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def exhausted(*args: object, **kwargs: object) -> None:
        raise MemoryError

    import parastab.__main__ as cli

    monkeypatch.setattr(cli, "linear_analysis", exhausted)
    code, _, err = run_main(capsys, "analyze", str(EXAMPLES / "paper_sample.toml"))
    assert code == 1
    assert_one_line(err)
    assert "out of memory" in err


# --- a fuzz of malformed case files against the exit-code contract ----------------------
#
# Each example is a small valid case (one of the examples, with a short span and a tiny
# Monte Carlo table) with one to three mistakes: a value replaced by junk (wrong types,
# huge, negative, NaN and infinite numbers, strings, arrays and tables nested deep), a
# key deleted or added where it does not belong, a table replaced, or the file's text
# emptied, cut short or mixed with binary junk. Whatever the mistake, `parastab` must
# exit 0, 1 or 2, print no traceback, and say what is wrong in one line.
# PARASTAB_FUZZ_EXAMPLES scales the run (default 50, a few seconds).

FUZZ_EXAMPLES = int(os.environ.get("PARASTAB_FUZZ_EXAMPLES", "50"))
#: The exit codes seen, for a report of a long run (call the test from a script).
FUZZ_OUTCOMES: collections.Counter[int] = collections.Counter()


@dataclass(frozen=True)
class Raw:
    """TOML text written as it is: dates, times, hex integers, odd spellings."""

    text: str


@dataclass(frozen=True)
class Deep:
    """An array (or an inline table) nested ``depth`` deep, built only when written."""

    depth: int
    table: bool


def toml_string(text: str) -> str:
    # TOML basic strings take \uXXXX escapes for every control character and DEL.
    escaped = "".join(c if c.isprintable() and c not in '"\\' else f"\\U{ord(c):08x}" for c in text)
    return f'"{escaped}"'


def toml_value(value: object) -> str:
    if isinstance(value, Raw):
        return value.text
    if isinstance(value, Deep):
        if value.table:
            return "{a = " * value.depth + "1" + "}" * value.depth
        return "[" * value.depth + "]" * value.depth
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return {math.inf: "inf", -math.inf: "-inf"}.get(value, repr(value))
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    assert isinstance(value, dict), value
    return "{" + ", ".join(f"{toml_string(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_document(tables: dict[str, object]) -> str:
    lines = []
    for key, value in tables.items():
        if isinstance(value, dict):
            lines.append(f"[{toml_string(key)}]")
            lines.extend(f"{toml_string(k)} = {toml_value(v)}" for k, v in value.items())
        else:
            lines.insert(0, f"{toml_string(key)} = {toml_value(value)}")
    return "\n".join(lines) + "\n"


def fuzz_bases() -> list[dict[str, Any]]:
    """The examples, each with a short span and a small [montecarlo] table."""
    bases = []
    for name in ("paper_sample.toml", "tabulated.toml", "physical_units.toml"):
        case = tomllib.loads((EXAMPLES / name).read_text())
        case["integration"].update(t_end=2.0, max_steps=2000)
        case["integration"].pop("n_output", None)
        case["montecarlo"] = {
            "n": 2,
            "seed": 1,
            "sampling": "random",
            "divergence_deg": 60.0,
            "dispersions": {"initial_pitch_deg": {"dist": "uniform", "low": 0.0, "high": 5.0}},
        }
        bases.append(case)
    return bases


def get(tree: dict[str, Any], path: tuple[str, ...]) -> Any:
    for key in path:
        tree = tree[key]
    return tree


def paths(tree: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    found = []
    for key, value in tree.items():
        found.append((*prefix, key))
        if isinstance(value, dict):
            found += paths(value, (*prefix, key))
    return found


BASES = fuzz_bases()
KEYS = sorted({path[-1] for base in BASES for path in paths(base)})
HUGE_INTS = [2**31, 2**53 + 1, 2**63, 2**64, 10**19, 10**308, 10**309, -(10**400), 10**4000]
EDGE_FLOATS = [0.0, -0.0, 1e-308, 5e-324, -5e-324, 1e308, -1e308, 1.7976931348623157e308]
RAW = [
    "1979-05-27T07:32:00Z",
    "1979-05-27",
    "07:32:00",
    "0xff",
    "0o777",
    "0b101",
    "+inf",
    "-nan",
    "1_000",
    '"""two\nlines"""',
    "'literal'",
    "[]",
    "{}",
    "[1, 'a', 2.0]",
    "1" * 5000,  # more digits than int() takes
]

junk_scalars = st.one_of(
    st.integers(-20, 300),
    st.sampled_from(HUGE_INTS),
    st.floats(),
    st.sampled_from(EDGE_FLOATS),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["1.0", "nan", "paper", "consistent", "normal", "table", "sobol", ""]),
    st.sampled_from(RAW).map(Raw),
    st.builds(Deep, st.integers(1, 3000), st.booleans()),
)
junk = st.recursive(
    junk_scalars,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.sampled_from(KEYS) | st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=8,
)


@st.composite
def malformed_case(draw: st.DrawFn) -> bytes:
    """A case file's bytes with one to three mistakes."""
    tree = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.sampled_from([1, 1, 1, 2, 3]))):
        every = paths(tree) or [("title",)]
        leaves = [p for p in every if not isinstance(get(tree, p), dict)] or every
        # Mostly a value, sometimes a table; leaves last-first, as shrinking goes to 0.
        where = draw(st.sampled_from(leaves[::-1]) | st.sampled_from(every))
        parent = tree
        for key in where[:-1]:
            parent = parent[key]
        kind = draw(st.sampled_from(["number", "number", "replace", "replace", "delete", "add"]))
        value = parent.get(where[-1])
        number = isinstance(value, float) or (type(value) is int and abs(value) < 2**53)
        if kind == "number" and number:
            # A number where a number goes, but scaled, negated, zero, tiny, huge or NaN:
            # what passes the types and reaches the library's checks and the analysis.
            scale = float(f"1e{draw(st.integers(-320, 320) | st.integers(-3, 3))}")
            parent[where[-1]] = draw(
                st.sampled_from([value * scale, -value * scale])
                | st.sampled_from([0, -1, 1, 2, math.nan, math.inf, -math.inf, *EDGE_FLOATS])
                | st.integers(-20, 300)
                | st.sampled_from(HUGE_INTS)
                | st.floats()
            )
        elif kind in ("replace", "number"):
            parent[where[-1]] = draw(junk)
        elif kind == "delete":
            parent.pop(where[-1], None)
        else:
            target = parent[where[-1]] if isinstance(parent.get(where[-1]), dict) else parent
            target[draw(st.sampled_from(KEYS) | st.text(min_size=1, max_size=8))] = draw(junk)
    text = toml_document(tree).encode()
    damage = draw(st.sampled_from(["none"] * 12 + ["empty", "cut", "binary", "prefix"]))
    if damage == "empty":
        return b""
    if damage == "cut":
        return text[: draw(st.integers(0, len(text)))]
    if damage == "binary":
        return draw(st.binary(max_size=200))
    if damage == "prefix":
        return draw(st.binary(min_size=1, max_size=20)) + text
    return text


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=malformed_case(), command=st.sampled_from(["analyze", "simulate", "montecarlo"]))
def test_fuzz_malformed_case_files_keep_the_exit_code_contract(data: bytes, command: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        case = Path(folder) / "case.toml"
        case.write_bytes(data)
        args = [command, str(case)]
        if command == "simulate":
            args += ["--out", str(Path(folder) / "out.csv")]
        elif command == "montecarlo":
            args += ["--out", str(Path(folder) / "out.csv"), "--no-progress", "--threads", "1"]
        out, err = io.StringIO(), io.StringIO()
        with (
            contextlib.redirect_stdout(out),
            contextlib.redirect_stderr(err),
            warnings.catch_warnings(record=True) as caught,
        ):
            warnings.simplefilter("always")
            code = main(args)
    stderr = err.getvalue()
    event(f"exit {code}")
    FUZZ_OUTCOMES[code] += 1
    assert code in (0, 1, 2), (code, stderr)
    assert "Traceback" not in stderr, stderr
    if code == 0:
        assert stderr == "", stderr
    else:
        # One line: "parastab: error: ...", naming the file when the file is to blame.
        assert stderr.count("\n") == 1 and stderr.startswith("parastab: error: "), stderr
        if code == 2:
            assert stderr.startswith(f"parastab: error: {case}: "), stderr
            assert not caught, [str(w.message) for w in caught]


def test_version_prints_the_build_and_the_cpu() -> None:
    out = run("--version")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == f"parastab {ps.__version__}"
    assert any(line.startswith("SIMD ensembles: 4 f64 lanes") for line in lines)
    config = _core.build_config()
    # The build runs here, so the CPU has every feature it was compiled for.
    assert config["missing_features"] == []
    assert set(config["compiled_features"]) <= set(config["cpu_features"])
    assert "CPU has: " + ", ".join(config["cpu_features"]) in lines


def test_montecarlo_landing_study_prints_and_draws_the_scatter(tmp_path: Path) -> None:
    text = (EXAMPLES / "physical_units.toml").read_text()
    text = text.replace("[initial]\n", "[initial]\naltitude = 120.0\n")
    text = text.replace("t_end = 400.0", "t_end = 100.0")
    text += """
[wind.uniform]
speed = 4.0
direction = 270.0

[montecarlo]
n = 24
seed = 3
[montecarlo.dispersions]
"wind.0.speed" = { dist = "uniform", low = 2.0, high = 6.0 }
"""
    case = tmp_path / "landing.toml"
    case.write_text(text)
    csv = tmp_path / "landing.csv"
    out = run("montecarlo", str(case), "--out", str(csv), "--no-progress", "--plot")
    assert out.returncode == 0, out.stderr
    assert "24 of 24 samples landed" in out.stdout
    for row in ("| 1σ | 39.35% |", "| 2σ | 86.47% |", "| 3σ | 98.89% |", "R50 (CEP)"):
        assert row in out.stdout, out.stdout
    summary = pd.read_csv(csv)
    assert summary["landed"].all() and {"landing_east_m", "time_of_flight_s"} <= set(summary)
    report = json.loads((tmp_path / "landing-report.json").read_text())
    scatter = report["landing_scatter"]
    # From the west at 2–6 m/s for the whole fall: carried east, spread along the wind.
    assert scatter["mean_east"] == pytest.approx(summary["landing_east_m"].mean(), rel=1e-12)
    assert scatter["mean_east"] > 0 and scatter["cov_ee"] > 100 * abs(scatter["cov_nn"])
    match = re.search(r"R50 \(CEP\) ([0-9.]+) m", out.stdout)
    assert match and float(match.group(1)) == pytest.approx(scatter["r50"], rel=1e-3)
    assert (tmp_path / "landing.png").stat().st_size > 10_000


@pytest.mark.parametrize("lag", ["first_order", "delay"])
def test_analyze_a_lagged_case(tmp_path: Path, lag: str) -> None:
    text = (EXAMPLES / "paper_sample.toml").read_text()
    case = tmp_path / "lag.toml"
    case.write_text(
        text.replace("[system.ratios]\n", f'[system.ratios]\ntau1 = 0.6\nlag = "{lag}"\n')
    )
    out = run("analyze", str(case))
    assert out.returncode == 0, out.stderr
    system = ps.load_case(case).system
    if lag == "delay":
        expected = ps.delay_analysis(system).lambda_p
        assert "quasi-polynomial" in out.stdout
    else:
        expected = ps.linear_analysis(system).lambda_p
        assert "lagged characteristic polynomial (degree 8)" in out.stdout
    match = re.search(r"lambda_p = ([-+0-9.e]+)", out.stdout)
    assert match and float(match.group(1)) == pytest.approx(expected, abs=5e-7)


def test_paper_summary_has_the_lag_figure(paper: Paper) -> None:
    _, folder = paper
    lag = json.loads((folder / "summary.json").read_text())["lag"]
    for label, cna1 in (("baseline", 0.1), ("modified", 1.0)):
        for name in ("tau1", "tau3"):
            for form, analysis in (
                ("first_order", ps.linear_analysis),
                ("delay", ps.delay_analysis),
            ):
                curve = lag[label][name][form]
                assert curve["lambda_p"][0] == pytest.approx(
                    ps.linear_analysis(ps.paper_sample(CNa1=cna1)).lambda_p, abs=1e-15
                )
                for tau, value in curve["at"].items():
                    system = ps.paper_sample(CNa1=cna1, lag=form, **{name: float(tau)})
                    assert value == pytest.approx(analysis(system).lambda_p, rel=1e-12)  # type: ignore[operator]
                for b in curve["boundary"]:
                    system = ps.paper_sample(CNa1=cna1, lag=form, **{name: b})
                    assert abs(analysis(system).lambda_p) < 1e-9  # type: ignore[operator]
    # A canopy lag destabilises the modified sample within τ1 < 1 (its 0.21 pair).
    assert len(lag["modified"]["tau1"]["first_order"]["boundary"]) == 1


def test_the_landing_example(tmp_path: Path) -> None:
    # The example: SI units, a sounding, a gust and moderate turbulence.
    case = ps.load_case(EXAMPLES / "landing.toml")
    kinds = {type(p).__name__ for p in case.wind.parts}  # type: ignore[union-attr]
    assert {"Sounding", "CosineGust", "Dryden"} <= kinds and case.system.C0 is not None
    csv = tmp_path / "landing.csv"
    out = run("montecarlo", str(EXAMPLES / "landing.toml"), "--out", str(csv), "--plot")
    assert out.returncode == 0, out.stderr
    match = re.search(
        r"P\(divergence\) = ([0-9.]+) +\(95% Wilson interval ([0-9.]+) to ([0-9.]+)", out.stdout
    )
    assert match, out.stdout
    p, lo, hi = (float(v) for v in match.groups())
    summary = pd.read_csv(csv)
    assert p == pytest.approx(summary["diverged"].mean(), abs=5e-5) and lo < p < hi
    # The landing ellipse, from the samples that landed.
    report = json.loads((tmp_path / "landing-report.json").read_text())
    landed = summary[summary["landed"]]
    assert report["landed"] == len(landed) > 0.9 * len(summary)
    scatter = ps.landing_scatter(landed[["landing_north_m", "landing_east_m"]].to_numpy())
    assert report["landing_scatter"]["ellipse2_semi_major"] == pytest.approx(
        scatter.ellipses[1].semi_major, rel=1e-12
    )
    assert "| 2σ | 86.47% |" in out.stdout and (tmp_path / "landing.png").exists()


# --- analyze past the linear analysis (issue 18, Deliver 4) -----------------------------


def test_analyze_lists_trims_critical_pitch_and_limit_cycles(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, err = run_main(capsys, "analyze", str(EXAMPLES / "limit_cycles.toml"))
    assert code == 0, err
    trims = out[out.index("## Trims") : out.index("## Critical")]
    # Vertical descent (stable by 4e-5) and the gliding trim (a saddle, +0.0782).
    assert re.search(r"\| 0\.000 \|.*\| -4\.16e-05 \| stable \|", trims)
    assert re.search(r"\| 0\.434 \|.*\| \+0\.0782 \| unstable \|", trims)
    (value,) = re.findall(r"\| pitch \| ([0-9.]+) \|", out)
    assert float(value) == pytest.approx(6.2594, abs=2e-4)  # tests/test_critical.py
    assert "Hopf point at CNa1 = 1.18592" in out
    assert "8 orbits, 0 stable, 8 stable in their plane" in out


def test_analysis_table_mistakes_name_the_key(tmp_path: Path) -> None:
    text = (EXAMPLES / "limit_cycles.toml").read_text()
    for old, new, key in [
        ('critical = ["pitch"]', 'critical = ["yaw"]', "analysis.critical[0]"),
        ('parameter = "CNa1"', 'parameter = "CNb1"', "analysis.orbits.parameter"),
        ("bounds = [1.0, 2.0]", "bounds = [2.0, 1.0]", "analysis.orbits.bounds"),
        ("n_points = 8", "n_points = 0", "analysis.orbits.n_points"),
    ]:
        case = tmp_path / "bad.toml"
        case.write_text(text.replace(old, new))
        with pytest.raises(ps.CaseFileError) as info:
            ps.load_case(case)
        assert info.value.key == key, info.value


def test_paper_adds_the_critical_pitch_and_the_bifurcation_diagram(paper: Paper) -> None:
    out, folder = paper
    assert out.returncode == 0, out.stderr
    past = json.loads((folder / "summary.json").read_text())["past_the_paper"]
    # tests/test_critical.py and tests/test_orbits.py hold these values to their tolerances.
    assert past["critical_pitch_deg"] == pytest.approx(6.2594, abs=2e-4)
    lo, hi = past["critical_pitch_interval_deg"]
    assert lo <= past["critical_pitch_deg"] <= hi and hi - lo <= 1e-3
    assert past["eq36"]["hopf_CNa1"] == pytest.approx(1.18592, abs=1e-5)
    assert all(past["eq36"]["stable_in_plane"]) and not any(past["eq36"]["stable"])
    (fold,) = past["steep_ct1"]["folds"]
    assert fold["CNa1"] == pytest.approx(1.50428, abs=1e-4)
    assert "Critical pitch of every body" in out.stdout and "a fold at C_Nα1 = 1.504" in out.stdout
