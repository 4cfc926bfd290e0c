"""Case files: every example loads, and every class of mistake is named with file and key."""

from __future__ import annotations

import math
import os
import pickle
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import parastab as ps

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))
SAMPLE = (ROOT / "examples" / "paper_sample.toml").read_text()


def write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def edited(old: str, new: str, text: str = SAMPLE) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def load_error(tmp_path: Path, text: str) -> ps.CaseFileError:
    path = write(tmp_path, text)
    with pytest.raises(ps.CaseFileError) as info:
        ps.load_case(path)
    assert str(info.value).startswith(f"{path}: "), "every message starts with the file"
    return info.value


# --- the examples ------------------------------------------------------------------------


def test_there_are_examples_of_each_kind() -> None:
    names = {p.name for p in EXAMPLES}
    assert {"paper_sample.toml", "physical_units.toml", "tabulated.toml"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_every_example_loads_and_analyses(path: Path) -> None:
    case = ps.load_case(path)
    assert case.title and case.path == path
    lin = ps.linear_analysis(case.system)
    assert lin.roots.shape == (7,) and np.isfinite(lin.lambda_p)
    residual = ps.constraint_residual(case.system, case.initial_state)
    assert np.max(np.abs(residual)) <= ps.case.CONSTRAINT_TOLERANCE


def test_paper_sample_example_is_the_fig9_system() -> None:
    case = ps.load_case(ROOT / "examples" / "paper_sample.toml")
    # The file spells out Eqs. 32-33 and 36; the library's sample must be the same system.
    assert case.system == ps.paper_sample(aero="cubic")
    np.testing.assert_array_equal(case.initial_state, ps.pitched_state(case.system, 5.0))
    assert case.integration.t_span == (0.0, 800.0) and case.integration.rtol == 1e-8
    assert [e.kind for e in case.events] == ["divergence", "riser_slack", "angle"]
    res = case.simulate()
    # docs/theory.md §2.7 item 6: at 5° the motion stays bounded; the payload pitch peaks near 12°.
    assert res.status == 0
    assert 11.0 < np.degrees(np.abs(res.y[19]).max()) < 13.0
    assert len(res.t_events[0]) == 0  # no divergence
    assert len(res.t_events[2]) >= 1  # |θ3| passes 10° on the way to its 12° peak


def test_physical_example_goes_through_the_equilibrium() -> None:
    case = ps.load_case(ROOT / "examples" / "physical_units.toml")
    assert case.system.kind == "physical" and case.system.i1_convention == "consistent"
    # C0 from (m1 + m3) g = ½ ρ C0² (A1 CT1 + A3 CT3), with the file's values.
    area = (math.pi / 4 * 1.2**2 * 0.9) + (math.pi / 4 * 0.4**2 * 0.5)
    c0 = math.sqrt((2.0 + 40.0) * 9.80665 / (0.5 * 1.225 * area))
    assert case.system.C0 == pytest.approx(c0, rel=1e-12)
    assert case.integration.n_output == 2001
    np.testing.assert_allclose(case.integration.t_eval, np.linspace(0, 400, 2001))


def test_tabulated_example_reaches_180_degrees_in_radians() -> None:
    case = ps.load_case(ROOT / "examples" / "tabulated.toml")
    table = case.system.aero_parachute
    assert isinstance(table, ps.aero.Table)
    assert table.alpha[-1] == math.pi and table.reaches_pi
    assert table.alpha[1] == pytest.approx(math.radians(5.0), rel=1e-15)
    assert case.system.aero_payload == ps.aero.Linear(1.0, 0.5)
    # The linear analysis uses the spline's slope at α = 0 as C_Nα1: the Rust core's spline
    # and scipy's agree to rounding.
    assert case.system.symbols["CNa1"] == pytest.approx(table.cn_alpha0, rel=1e-12)
    assert case.system.Fr / case.system.Fr_m == pytest.approx(2.22, rel=1e-12)


def test_montecarlo_example_settings() -> None:
    case = ps.load_case(ROOT / "examples" / "montecarlo.toml")
    mc = case.montecarlo
    assert mc is not None
    assert (mc.n, mc.seed, mc.sampling, mc.divergence_deg) == (400, 2024, "sobol", 60.0)
    assert mc.dispersions == {
        "CNa1": ps.dist.Normal(1.0, 0.1),
        "initial_pitch_deg": ps.dist.Uniform(0.0, 12.0),
    }


def test_monte_carlo_runs_from_the_case(tmp_path: Path) -> None:
    text = (ROOT / "examples" / "montecarlo.toml").read_text()
    text = edited("n = 400", "n = 8", edited("t_end = 200.0", "t_end = 30.0", text))
    case = ps.load_case(write(tmp_path, text))
    result = case.run_monte_carlo(progress=False)
    direct = ps.monte_carlo(
        case.system,
        8,
        case.montecarlo.dispersions,
        seed=2024,
        sampling="sobol",
        t_span=(0.0, 30.0),
        initial_pitch_deg=5.0,
        progress=False,
    )
    assert result.summary.equals(direct.summary)


def test_defaults_of_the_optional_tables(tmp_path: Path) -> None:
    start = SAMPLE.index("[initial]")
    case = ps.load_case(write(tmp_path, SAMPLE[:start]))
    assert case.initial_pitch_deg == 0.0
    np.testing.assert_array_equal(case.initial_state, ps.reference_state(case.system))
    assert case.integration == ps.case.Integration()
    assert [e.kind for e in case.events] == ["riser_slack"] and case.montecarlo is None
    assert case.title == "Wolf (1971) sample, modified parachute, 5 deg pitch (Fig. 9)"


def test_dimensionless_system(tmp_path: Path) -> None:
    d = dict(ps.paper_sample(CNa1=1.0).dimensionless)
    keys = ("k1", "i1", "k3", "i3", "r1", "r2", "r3", "r4", "rA", "r1g")
    body = "\n".join(f"{k} = {d[k]!r}" for k in keys)
    text = f"[system.dimensionless]\n{body}\nCNa1 = 1.0\nCT1 = 1.0\nCNa3 = 1.0\nCT3 = 0.5\n"
    case = ps.load_case(write(tmp_path, text))
    # The same dimensionless set gives the same roots as the sample it came from.
    np.testing.assert_allclose(
        ps.linear_analysis(case.system).roots,
        ps.linear_analysis(ps.paper_sample(CNa1=1.0)).roots,
        rtol=1e-12,
    )


def test_initial_state_overrides_must_keep_the_riser_rigid(tmp_path: Path) -> None:
    # Pitching only the payload without the matching velocities stretches the riser.
    text = edited("pitch_deg = 5.0", "pitch_deg = 5.0\n[initial.state]\nth3 = 0.2")
    error = load_error(tmp_path, text)
    assert error.key == "initial.state" and "riser constraint" in str(error)
    # A consistent override: the heading ψ of every body turned together.
    text = edited("pitch_deg = 5.0", "[initial.state]\npsi1 = 0.3\npsi2 = 0.3\npsi3 = 0.3")
    case = ps.load_case(write(tmp_path, text))
    assert case.initial_state[ps.STATE_NAMES.index("psi2")] == 0.3


def toml_blocks(markdown: Path) -> list[str]:
    return re.findall(r"```toml\n(.*?)```", markdown.read_text(), re.S)


@pytest.mark.parametrize("doc", ["README.md", "docs/case-files.md"])
def test_the_documented_cases_load(tmp_path: Path, doc: str) -> None:
    if sys.version_info >= (3, 11):
        import tomllib
    else:
        import tomli as tomllib
    blocks = toml_blocks(ROOT / doc)
    whole = [b for b in blocks if "[system." in b]
    assert whole, f"{doc} shows a whole case"
    for block in blocks:
        tomllib.loads(block)  # every snippet is valid TOML
    for block in whole:
        case = ps.load_case(write(tmp_path, block))
        assert np.isfinite(ps.linear_analysis(case.system).lambda_p)


def test_the_documented_error_messages_are_the_real_ones(tmp_path: Path) -> None:
    text = (ROOT / "docs" / "case-files.md").read_text()
    shown = re.search(r"## Mistakes.*?```text\n(.*?)```", text, re.S)
    assert shown
    lines = shown.group(1).splitlines()
    cases = [
        edited("r1g = 0.05", "r1G = 0.05"),
        edited("r1g = 0.05", 'r1g = "0.05"'),
        edited("r1g = 0.05", "r1g = 1.5"),
        edited("r1g = 0.05\n", ""),
    ]
    for line, case in zip(lines, cases, strict=False):
        error = load_error(tmp_path, case)
        documented = line.split(": ", 1)[1].removesuffix("...")
        assert str(error).split(": ", 1)[1].startswith(documented.rstrip(". ")), line


# --- one test per class of mistake --------------------------------------------------------


def test_unknown_key(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("r1g = 0.05", "r1G = 0.05"))
    assert error.key == "system.ratios.r1G"
    assert "unknown key" in error.detail and "did you mean 'r1g'" in error.detail


def test_wrong_type(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("r1g = 0.05", 'r1g = "0.05"'))
    assert error.key == "system.ratios.r1g"
    assert "must be a number" in error.detail and "'0.05' (a string)" in error.detail


def test_out_of_range_value(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("r1g = 0.05", "r1g = 1.5"))
    # The library's ParameterError, with the file and key in front.
    assert isinstance(error, ps.ParameterError) and isinstance(error, ValueError)
    assert error.key == "system.ratios.r1g"
    assert "r1g = 1.5 is out of range; it must be in (0, 1)" in error.detail


def test_missing_required_key(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("r1g = 0.05\n", ""))
    assert error.key == "system.ratios.r1g" and "required but missing" in error.detail


def test_bad_toml_syntax(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("r1g = 0.05", "r1g = "))
    assert error.key is None and "not valid TOML" in error.detail and "line" in error.detail


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.toml"
    with pytest.raises(ps.CaseFileError, match=r"nowhere\.toml: cannot read the case file"):
        ps.load_case(path)


def test_conflicting_system_tables(tmp_path: Path) -> None:
    physical = (ROOT / "examples" / "physical_units.toml").read_text()
    both = SAMPLE + physical[physical.index("[system.physical]") : physical.index("[initial]")]
    error = load_error(tmp_path, both)
    assert error.key == "system"
    assert "system.ratios and system.physical" in error.detail and "exactly one" in error.detail


@pytest.mark.parametrize(
    ("old", "new", "key", "phrase"),
    [
        # Unknown keys anywhere, with the table's accepted keys.
        ("[initial]", "[initials]", "initials", "unknown key (did you mean 'initial'?)"),
        ('model = "polynomial"', 'model = "spline"', "aero.parachute.model", "out of range"),
        ("th3 = 10.0", "theta3 = 10.0", "events.angle_deg.theta3", "unknown key"),
        # Wrong types.
        ("cn = [1.0, 2.5]", 'cn = [1.0, "x"]', "aero.parachute.cn[1]", "must be a number"),
        ("riser_slack = true", "riser_slack = 1", "events.riser_slack", "true or false"),
        ("t_end = 800.0", 't_end = "long"', "integration.t_end", "must be a number"),
        ('i1_convention = "paper"', "i1_convention = 1", "system.ratios.i1_convention", "string"),
        ("[events.angle_deg]\nth3", "angle_deg = 3\n#", "events.angle_deg", "must be a table"),
        ("title = ", "title = 3 #", "title", "must be a string"),
        # Out of range, checked by the case format or by the library.
        ("t_end = 800.0", "t_end = -1.0", "integration.t_end", "> t_start"),
        ("rtol = 1e-8", "rtol = 0.0", "integration.rtol", "out of range"),
        ("pitch_deg = 5.0", "pitch_deg = 95.0", "initial.pitch_deg", "(-90, 90)"),
        ("divergence_deg = 60.0", "divergence_deg = 120.0", "events.divergence_deg", "(0, 90)"),
        ("th3 = 10.0", "th3 = -10.0", "events.angle_deg.th3", "> 0"),
        ("Fr = 19.7", "Fr = 19.7\nFr_ratio = 2.0", "system.ratios", "exactly one of Fr"),
        # Missing.
        ("cn = [1.0, 2.0]", "", "aero.payload.cn", "required but missing"),
    ],
)
def test_mistakes_name_their_key(tmp_path: Path, old: str, new: str, key: str, phrase: str) -> None:
    error = load_error(tmp_path, edited(old, new))
    assert error.key == key, str(error)
    assert phrase in error.detail, str(error)


def test_table_mistakes_name_the_degrees_key(tmp_path: Path) -> None:
    text = (ROOT / "examples" / "tabulated.toml").read_text()
    error = load_error(tmp_path, edited("[0.0, 5.0, 10.0,", "[0.0, 5.0, 4.0,", text))
    assert error.key == "aero.parachute.alpha_deg" and "increase strictly" in error.detail
    error = load_error(
        tmp_path, edited("alpha_deg =", "alpha = [0.0, 1.0, 2.0]\nalpha_deg =", text)
    )
    assert error.key == "aero.parachute" and "exactly one of alpha" in error.detail
    # A tabulated model has no single slope to set.
    error = load_error(tmp_path, edited("CNa3 = 1.0", "CNa1 = 1.0\nCNa3 = 1.0", text))
    assert error.key == "system.ratios.CNa1" and "tabulated" in error.detail


def test_montecarlo_mistakes(tmp_path: Path) -> None:
    text = (ROOT / "examples" / "montecarlo.toml").read_text()
    error = load_error(tmp_path, edited("CNa1 = { dist", "CNa_1 = { dist", text))
    assert error.key == "montecarlo.dispersions.CNa_1" and "did you mean 'CNa1'" in error.detail
    error = load_error(tmp_path, edited("std = 0.1", "std = -0.1", text))
    assert error.key == "montecarlo.dispersions.CNa1.std" and "> 0" in error.detail
    error = load_error(tmp_path, edited('dist = "normal"', 'dist = "gamma"', text))
    assert error.key == "montecarlo.dispersions.CNa1.dist"
    error = load_error(tmp_path, edited("n = 400", "n = 4.5", text))
    assert error.key == "montecarlo.n" and "integer" in error.detail
    error = load_error(tmp_path, edited("pitch_deg = 5.0", "[initial.state]\npsi1 = 0.0", text))
    assert error.key == "initial.state" and "monte_carlo" in error.detail


def test_case_file_error_pickles_and_keeps_its_parts(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("r1g = 0.05", "r1g = 1.5"))
    again = pickle.loads(pickle.dumps(error))
    assert (again.path, again.key, again.detail, str(again)) == (
        error.path,
        error.key,
        error.detail,
        str(error),
    )


# --- inputs that once gave tracebacks or hung: each class, bounded before it costs --------


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("Fr = 19.7", "Fr = 1" + "0" * 400, "system.ratios.Fr"),
        ("cn = [1.0, 2.5]", "cn = [1.0, -1" + "0" * 320 + "]", "aero.parachute.cn[1]"),
        ("t_end = 800.0", "t_end = 0x" + "f" * 300, "integration.t_end"),
    ],
)
def test_an_integer_too_large_for_a_float_names_its_key(
    tmp_path: Path, old: str, new: str, key: str
) -> None:
    error = load_error(tmp_path, edited(old, new))
    assert error.key == key and "too large" in error.detail, str(error)
    assert len(str(error)) < 200  # the digits are not all shown


def test_an_integer_that_fits_a_float_is_converted(tmp_path: Path) -> None:
    case = ps.load_case(write(tmp_path, edited("Fr = 19.7", "Fr = 10000000000000000000")))
    assert case.system.Fr == 1e19


def test_an_integer_of_too_many_digits(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("Fr = 19.7", "Fr = " + "1" * 5000))
    assert error.key is None and "digits" in error.detail


@pytest.mark.parametrize(
    ("old", "new", "key", "bound"),
    [
        (
            "rtol = 1e-8",
            "rtol = 1e-8\nmax_steps = " + "9" * 30,
            "integration.max_steps",
            "MAX_STEPS",
        ),
        (
            "rtol = 1e-8",
            "rtol = 1e-8\nn_output = 10000000000000",
            "integration.n_output",
            "MAX_OUTPUT",
        ),
    ],
)
def test_sizes_are_bounded_before_anything_is_allocated(
    tmp_path: Path, old: str, new: str, key: str, bound: str
) -> None:
    error = load_error(tmp_path, edited(old, new))
    limit = getattr(ps.case, bound)
    assert error.key == key and f"{limit:_}" in error.detail, str(error)
    # The largest allowed loads; one more does not.
    value = new.rsplit("= ", 1)[1]
    case = ps.load_case(write(tmp_path, edited(old, new.replace(value, str(limit)))))
    assert limit in (case.integration.max_steps, case.integration.n_output)
    error = load_error(tmp_path, edited(old, new.replace(value, str(limit + 1))))
    assert error.key == key


def test_montecarlo_n_is_bounded(tmp_path: Path) -> None:
    text = (ROOT / "examples" / "montecarlo.toml").read_text()
    for n in (ps.case.MAX_SAMPLES + 1, 10**12, 10**30):
        error = load_error(tmp_path, edited("n = 400", f"n = {n}", text))
        assert error.key == "montecarlo.n" and f"{ps.case.MAX_SAMPLES:_}" in error.detail
    case = ps.load_case(write(tmp_path, edited("n = 400", f"n = {ps.case.MAX_SAMPLES}", text)))
    assert case.montecarlo is not None and case.montecarlo.n == ps.case.MAX_SAMPLES


@pytest.mark.parametrize("huge", ["1e308", "-1.7976931348623157e308", "1e300, 1e308"])
def test_a_table_whose_values_overflow_its_spline(tmp_path: Path, huge: str) -> None:
    text = (ROOT / "examples" / "tabulated.toml").read_text()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no RuntimeWarning on the way
        error = load_error(tmp_path, edited("0.09, 0.17,", f"0.09, {huge},", text))
    assert error.key is not None and error.key.startswith("aero.parachute"), str(error)


@pytest.mark.parametrize(
    "value",
    [
        "[" * 5000 + "]" * 5000,
        "{a = " * 5000 + "1" + "}" * 5000,
        "[{a = " * 3000 + "1" + "}]" * 3000,
    ],
    ids=["arrays", "inline tables", "both"],
)
def test_values_nested_thousands_deep(tmp_path: Path, value: str) -> None:
    error = load_error(tmp_path, edited("Fr = 19.7", f"Fr = {value}"))
    assert error.key is None and "nests arrays or inline tables too deeply" in error.detail


def test_values_nested_a_few_hundred_deep_are_shown_short(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("Fr = 19.7", "Fr = " + "[" * 300 + "]" * 300))
    assert error.key == "system.ratios.Fr" and "must be a number" in error.detail
    assert len(str(error)) < 200


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom", "/dev/null"])
def test_a_device_is_not_a_case_file(device: str) -> None:
    if not Path(device).exists():
        pytest.skip(f"no {device} here")
    with pytest.raises(ps.CaseFileError, match="not a regular file") as info:
        ps.load_case(device)
    assert info.value.key is None


def test_a_directory_and_a_huge_file_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ps.CaseFileError, match="is a directory"):
        ps.load_case(tmp_path)
    big = tmp_path / "big.toml"
    with big.open("wb") as f:
        f.truncate(ps.case.MAX_FILE_BYTES + 1)  # sparse: nothing is written
    with pytest.raises(ps.CaseFileError, match="more than a case file's"):
        ps.load_case(big)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path: Path) -> None:
    fifo = tmp_path / "case.toml"
    os.mkfifo(fifo)
    # In a subprocess so that a regression cannot hang the suite: the timeout is only a
    # safety net, since the check never waits (opening a FIFO would wait for a writer).
    code = "\n".join(
        [
            "import parastab as ps",
            "try:",
            f"    ps.load_case({str(fifo)!r})",
            "except ps.CaseFileError as e:",
            "    print(e)",
        ]
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert (
        out.stdout.strip()
        == f"{fifo}: cannot read the case file: it is not a regular file (a pipe, socket or device)"
    )


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("t_end = 800.0", "t_end = 800.0\neuler_guard_deg = 3.0", "initial.pitch_deg"),
        ("pitch_deg = 5.0", "pitch_deg = 89.5", "initial.pitch_deg"),
        ("pitch_deg = 5.0", "pitch_deg = -89.0", "initial.pitch_deg"),
        (
            "pitch_deg = 5.0",
            "[initial.state]\nth3 = 1.56\nth1 = 1.56\nth2 = 1.56\n"
            "u1 = -0.9999417202299663\nw1 = 0.010796117058267154\nu3 = -0.9999417202299663\n"
            "w3 = 0.010796117058267154",
            "initial.state.th1",
        ),
    ],
)
def test_an_initial_pitch_past_the_euler_guard(
    tmp_path: Path, old: str, new: str, key: str
) -> None:
    error = load_error(tmp_path, edited(old, new))
    assert error.key == key and "euler_guard_deg" in error.detail, str(error)


def test_messages_are_one_line_and_short(tmp_path: Path) -> None:
    error = load_error(tmp_path, edited("r1g = 0.05", '"r1g\\nx\\u0007" = 0.05'))
    assert error.key == "system.ratios.r1g\nx\a" and "unknown key" in error.detail
    assert "\n" not in str(error) and "\a" not in str(error) and "r1g\\nx\\x07" in str(error)
    error = load_error(tmp_path, edited("r1g = 0.05", f'r1g = "{"x" * 100_000}"'))
    assert error.key == "system.ratios.r1g" and len(str(error)) < 200


@pytest.mark.parametrize("bounds", ["low = 0.0, high = 95.0", "low = -90.0, high = 3.0"])
def test_a_uniform_initial_pitch_must_stay_a_pitch(tmp_path: Path, bounds: str) -> None:
    text = (ROOT / "examples" / "montecarlo.toml").read_text()
    error = load_error(tmp_path, edited("low = 0.0, high = 12.0", bounds, text))
    assert error.key is not None
    assert error.key.startswith("montecarlo.dispersions.initial_pitch_deg.")
    assert "(-90, 90)" in error.detail


def test_a_system_whose_model_is_not_finite_is_named(tmp_path: Path) -> None:
    # Found by the fuzz: once accepted by System, then an integration failing at t = 0 with
    # no output (the CLI's report of it raised IndexError). System now names the derived
    # value that is not a normal number.
    error = load_error(tmp_path, edited("rD1 = 0.5", "rD1 = 5e-324"))
    assert error.key == "system.ratios" and "derived value i1*r1^2" in error.detail


# --- winds, release altitudes and landing studies ---------------------------------------

PHYSICAL_CASE = (ROOT / "examples" / "physical_units.toml").read_text()
X, Y, Z = (ps.STATE_NAMES.index(n) for n in "xyz")

WIND = """
[[wind.sounding]]
altitude = [0, 100, 300, 1000]
speed = [3, 6, 8, 12]
direction = [250, 260, 270, 280]

[[wind.cosine_gust]]
magnitude = 2.0
direction = 300.0
onset = 200.0
rise = 5.0
hold = 10.0
fall = 5.0
trigger = "altitude"

[[wind.cosine_gust]]
magnitude = 1.0
direction = 0.0
onset = 3.0
rise = 1.0
hold = 0.0
fall = 1.0

[wind.uniform]
speed = 1.5
direction = 90

[wind.power_law]
speed_ref = 2.0
h_ref = 10.0
exponent = 0.14

[wind.logarithmic]
w20 = 2.0
"""


def test_the_wind_table_sums_its_parts_in_file_order(tmp_path: Path) -> None:
    case = ps.load_case(write(tmp_path, PHYSICAL_CASE + WIND))
    w = ps.wind
    expected = w.Sum(
        (
            w.Sounding([0, 100, 300, 1000], [3, 6, 8, 12], [250, 260, 270, 280]),
            w.CosineGust(2.0, 300.0, 200.0, 5.0, 10.0, 5.0, trigger="altitude"),
            w.CosineGust(1.0, 0.0, 3.0, 1.0, 0.0, 1.0),
            w.Uniform(1.5, direction=90.0),
            w.PowerLaw(2.0, 10.0, 0.14),
            w.Logarithmic(2.0),
        )
    )
    assert case.wind == expected
    # simulate runs in it: the same as simulate given the wind itself.
    ours = case.simulate()
    i = case.integration
    direct = ps.simulate(
        case.system,
        i.t_span,
        case.initial_state,
        rtol=i.rtol,
        atol=i.atol,
        t_eval=i.t_eval,
        events=case.events,
        wind=expected,
    )
    assert np.array_equal(ours.y, direct.y)


def test_an_initial_altitude_releases_there_moving_with_the_air(tmp_path: Path) -> None:
    text = edited("[initial]\n", "[initial]\naltitude = 250.0\n", PHYSICAL_CASE)
    text = edited("[events]\n", "[events]\nground = true\n", text)
    case = ps.load_case(write(tmp_path, text + WIND))
    assert case.altitude == 250.0
    scales = ps.wind.Scales.of(case.system)
    y = case.initial_state
    assert ps.payload_position(case.system, y)[2] == pytest.approx(-250.0 / scales.length)
    # Carried by the wind at the parachute CG: a rigid translation, the riser still rigid.
    assert np.max(np.abs(ps.constraint_residual(case.system, y))) < 1e-12
    w = case.wind.nondimensional(scales).velocity(0.0, y[[X, Y, Z]])  # type: ignore[union-attr]
    th1 = y[ps.STATE_NAMES.index("th1")]
    calm_u1 = -math.sin(th1)
    assert y[ps.STATE_NAMES.index("u1")] - calm_u1 == pytest.approx(
        math.cos(th1) * w[0] - math.sin(th1) * w[2], abs=1e-12
    )
    res = case.simulate()
    # The ground event stops it where the payload CG reaches h = 0.
    assert res.status == 1 and len(res.t_events[-1]) == 1
    landed = res.y_events[-1][0]
    assert ps.payload_position(case.system, landed)[2] == pytest.approx(0.0, abs=1e-9)


def test_a_landing_study_from_a_case(tmp_path: Path) -> None:
    text = edited("[initial]\n", "[initial]\naltitude = 150.0\n", PHYSICAL_CASE)
    study = """
[montecarlo]
n = 8
seed = 5
[montecarlo.dispersions]
"wind.1.magnitude" = { dist = "normal", mean = 2.0, std = 0.5 }
initial_pitch_deg = { dist = "uniform", low = 0.0, high = 3.0 }
"""
    case = ps.load_case(write(tmp_path, text + WIND + study))
    mc = case.run_monte_carlo(progress=False)
    assert mc.landing_units == "m" and mc.summary["landed"].all()
    direct = ps.monte_carlo(
        case.system,
        8,
        case.montecarlo.dispersions,  # type: ignore[union-attr]
        seed=5,
        t_span=case.integration.t_span,
        initial_pitch_deg=case.initial_pitch_deg,
        rtol=case.integration.rtol,
        atol=case.integration.atol,
        progress=False,
        wind=case.wind,
        release_altitude=150.0,
    )
    assert mc == direct


@pytest.mark.parametrize(
    ("wind", "key", "phrase"),
    [
        ("[wind.uniforn]\nspeed = 1.0\n", "wind.uniforn", "did you mean 'uniform'"),
        ("[wind.uniform]\nsped = 1.0\n", "wind.uniform.sped", "did you mean 'speed'"),
        ("[wind.uniform]\ndirection = 1.0\n", "wind.uniform.speed", "required but missing"),
        ("[wind.uniform]\nspeed = -1.0\n", "wind.uniform.speed", "speed = -1.0"),
        ('[wind.uniform]\nspeed = "fast"\n', "wind.uniform.speed", "speed"),
        ("[wind.uniform]\nspeed = true\n", "wind.uniform.speed", "must be a number"),
        ("[[wind.cosine_gust]]\nmagnitude = 1.0\n", "wind.cosine_gust[0].direction", "missing"),
        (
            "[wind.sounding]\naltitude = [0, 10, 5]\nspeed = [1, 2, 3]\ndirection = [0, 0, 0]\n",
            "wind.sounding",
            "altitude",
        ),
        ("[wind]\n", "wind", "at least one part"),
        ("wind = 3\n", "wind", "must be a table"),
    ],
)
def test_wind_mistakes_name_their_key(tmp_path: Path, wind: str, key: str, phrase: str) -> None:
    # A bare key at the top, where it is the file's own; tables at the end.
    text = wind + "\n" + PHYSICAL_CASE if wind.startswith("wind =") else PHYSICAL_CASE + wind
    error = load_error(tmp_path, text)
    assert error.key is not None and error.key.startswith(key), error
    assert phrase in str(error)


def test_initial_altitude_and_ground_mistakes(tmp_path: Path) -> None:
    bad = edited("[initial]\n", "[initial]\naltitude = -5.0\n", PHYSICAL_CASE)
    assert load_error(tmp_path, bad).key == "initial.altitude"
    both = edited("[events]\n", "[events]\nground = true\nground_altitude = 3.0\n", PHYSICAL_CASE)
    assert load_error(tmp_path, both).key == "events.ground"
    undispersible = edited("initial_pitch_deg = {", '"wind.0.speed" = {', SAMPLE_MC)
    error = load_error(tmp_path, undispersible)
    assert error.key == "montecarlo.dispersions.wind.0.speed"


SAMPLE_MC = (ROOT / "examples" / "montecarlo.toml").read_text()


def test_lags_in_a_case_file(tmp_path: Path) -> None:
    text = edited("[system.ratios]\n", '[system.ratios]\ntau1 = 0.6\nlag = "delay"\n')
    case = ps.load_case(write(tmp_path, text))
    assert (case.system.tau1, case.system.tau3, case.system.lag) == (0.6, 0.0, "delay")
    physical = edited(
        "CNa1 = 0.8\n", 'CNa1 = 0.8\ntau3 = 0.02\ntau_unit = "seconds"\n', PHYSICAL_CASE
    )
    system = ps.load_case(write(tmp_path, physical)).system
    scales = ps.wind.Scales.of(system)
    assert system.tau3 == pytest.approx(0.02 / scales.time, rel=1e-15)
    bad = edited("[system.ratios]\n", '[system.ratios]\nlag = "second_order"\n')
    error = load_error(tmp_path, bad)
    assert error.key is not None and error.key.endswith(".lag") and "first_order" in str(error)
