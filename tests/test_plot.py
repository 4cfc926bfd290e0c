"""parastab.plot: what each function draws, on matplotlib's Agg backend."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator

import matplotlib

matplotlib.use("Agg")  # no display, and never plt.show()

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba

import parastab as ps
from parastab import plot

FIG9 = ps.paper_sample(aero="cubic")


@pytest.fixture(autouse=True)
def _close_figures() -> Iterator[None]:
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def run() -> ps.SimulationResult:
    return ps.simulate(FIG9, (0.0, 60.0), ps.pitched_state(FIG9, 5.0), rtol=1e-8)


def test_import_parastab_does_not_import_matplotlib() -> None:
    code = "import sys, parastab; sys.exit('matplotlib' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0


def test_time_history_draws_the_pitch_angles_in_degrees(run: ps.SimulationResult) -> None:
    ax = plot.time_history(run)
    assert ax is plt.gca()
    lines = ax.get_lines()
    assert [line.get_label() for line in lines] == ["θ1 parachute", "θ2 riser", "θ3 payload"]
    for line, index in zip(lines, (13, 16, 19), strict=True):
        np.testing.assert_array_equal(line.get_xdata(), run.t)
        np.testing.assert_allclose(line.get_ydata(), np.degrees(run.y[index]), rtol=1e-15)


def test_linear_and_nonlinear_histories_share_colours(run: ps.SimulationResult) -> None:
    lin = ps.linear_analysis(FIG9)
    t = np.linspace(0.0, 60.0, 201)
    theta = np.radians(5.0)
    x = lin.response(t, [-theta, theta, 0.0, -theta, theta, 0.0, theta])
    _, ax = plt.subplots()
    plot.time_history(run, ax, states=("th3",), label="nonlinear")
    assert plot.time_history((t, x), ax, states=("th3",), label="linear", linestyle="--") is ax
    nonlinear, linear = ax.get_lines()
    assert linear.get_label() == "linear: θ3 payload" and linear.get_linestyle() == "--"
    assert to_rgba(linear.get_color()) == to_rgba(nonlinear.get_color())
    np.testing.assert_allclose(linear.get_ydata(), np.degrees(x[4]), rtol=1e-15)
    # Both start from the same 5° pitch.
    assert linear.get_ydata()[0] == pytest.approx(5.0) == nonlinear.get_ydata()[0]


def test_time_history_rejects_states_that_are_not_angles(run: ps.SimulationResult) -> None:
    with pytest.raises(ps.ParameterError, match="'u1' is out of range"):
        plot.time_history(run, states=("u1",))
    with pytest.raises(ps.ParameterError, match=r"shape \(3, 4\)"):
        plot.time_history((np.arange(4.0), np.zeros((3, 4))))


def test_trajectory_falls_down_the_page(run: ps.SimulationResult) -> None:
    _, ax = plt.subplots()
    plot.trajectory(run, ax)
    plot.trajectory(run, ax)  # a second path must not flip the axis back
    (line, _) = ax.get_lines()
    np.testing.assert_array_equal(line.get_xdata(), run.y[ps.STATE_NAMES.index("x")])
    np.testing.assert_array_equal(line.get_ydata(), run.y[ps.STATE_NAMES.index("z")])
    assert ax.yaxis_inverted()
    # z grows downward: in 60 t* of descent at w ≈ 1 the CG drops by about 60 L.
    assert line.get_ydata()[-1] == pytest.approx(60.0, rel=0.05)


def test_lambda_p_sweep_marks_the_boundary() -> None:
    system = ps.paper_sample()
    x = np.linspace(0.05, 0.5, 91)
    lp = ps.lambda_p(CNa1=x)
    boundary = ps.stability_boundary(system, "CNa1", (0.05, 0.5))
    assert boundary.size == 1
    _, ax = plt.subplots()
    plot.lambda_p_sweep(x, lp, ax, parameter="CNa1", boundary=boundary, label="baseline")
    curve, zero, mark = ax.get_lines()
    np.testing.assert_array_equal(curve.get_ydata(), lp)
    assert list(zero.get_ydata()) == [0.0, 0.0]
    assert list(mark.get_xdata()) == [boundary[0]] * 2
    assert ax.get_xlabel() == plot.SYMBOL_LABELS["CNa1"]
    assert [t.get_text() for t in ax.texts] == [f"{boundary[0]:.3g}"]


def test_lambda_p_sweep_interpolates_the_boundary_by_default() -> None:
    _, ax = plt.subplots()
    plot.lambda_p_sweep([0.0, 1.0, 2.0, 3.0], [-1.0, 1.0, 3.0, -1.0], ax)
    marks = [line.get_xdata()[0] for line in ax.get_lines()[2:]]
    # Linear interpolation: −1 → 1 crosses at 0.5, 3 → −1 at 2.75.
    assert marks == pytest.approx([0.5, 2.75], rel=1e-15)
    with pytest.raises(ps.ParameterError, match="same length"):
        plot.lambda_p_sweep([0.0, 1.0], [0.0], ax)


def test_root_locus_plots_every_root() -> None:
    cna1 = np.linspace(0.1, 1.5, 15)
    roots = ps.roots_batch(CNa1=cna1)
    fig, ax = plt.subplots()
    plot.root_locus(roots, ax, values=cna1, parameter="CNa1")
    (points,) = ax.collections
    offsets = np.asarray(points.get_offsets())
    assert offsets.shape == (15 * 7, 2)
    np.testing.assert_array_equal(offsets[:, 0], roots.real.reshape(-1))
    np.testing.assert_array_equal(offsets[:, 1], roots.imag.reshape(-1))
    np.testing.assert_array_equal(points.get_array(), np.repeat(cna1, 7))
    assert len(fig.axes) == 2  # and its colour bar
    # One analysis, or a list of them, draws its 7 roots each.
    lin = ps.linear_analysis(ps.paper_sample(CNa1=1.0))
    _, ax = plt.subplots()
    plot.root_locus([lin, lin], ax)
    assert np.asarray(ax.collections[0].get_offsets()).shape == (14, 2)
    with pytest.raises(ps.ParameterError, match="one per row"):
        plot.root_locus(roots, ax, values=cna1[:3])


def test_missing_matplotlib_says_how_to_install(
    run: ps.SimulationResult, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)  # import fails
    with pytest.raises(ImportError, match=r'pip install "parastab\[plot\]"'):
        plot.time_history(run)


def test_landing_draws_the_points_ellipses_and_cep() -> None:
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(300, 2)) * [20.0, 8.0] + [50.0, -10.0]
    s = ps.landing_scatter(pts)
    ax = plot.landing(s, pts, sigmas=(1.0, 2.0))
    # Two ellipses, the CEP circle and the mean marker; the points are one collection.
    assert len(ax.lines) == 4
    assert len(ax.collections) == 1
    # East is x, north is y: the 2σ ellipse's vertices are the scatter's own, swapped.
    ring = s.ellipse_points(2.0)
    np.testing.assert_array_equal(ax.lines[1].get_xdata(), ring[:, 1])
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), ring[:, 0])
    # The CEP circle's radius about the mean is R50, to rounding.
    cep = ax.lines[2]
    r = np.hypot(cep.get_xdata() - s.mean[1], cep.get_ydata() - s.mean[0])
    np.testing.assert_allclose(r, s.r50, rtol=1e-12)
    assert "86.5 %" in ax.lines[1].get_label()


def test_landing_rejects_what_is_not_a_scatter() -> None:
    with pytest.raises(ps.ParameterError, match="LandingScatter"):
        plot.landing(np.zeros((3, 2)))  # type: ignore[arg-type]
    s = ps.landing_scatter(np.random.default_rng(0).normal(size=(10, 2)))
    with pytest.raises(ps.ParameterError, match=r"points has shape \(10, 3\)"):
        plot.landing(s, np.zeros((10, 3)))


def test_wind_profile_draws_speed_and_the_from_direction() -> None:
    h = np.linspace(0.0, 300.0, 31)
    shear = ps.wind.PowerLaw(8.0, 10.0, 1 / 7, 270.0)
    ax = plot.wind_profile(shear, h)
    speed = ax.lines[0]
    expected = np.hypot(*shear.profile(h)[:, :2].T)
    np.testing.assert_allclose(speed.get_xdata(), expected, rtol=1e-15)
    np.testing.assert_array_equal(speed.get_ydata(), h)
    direction = ax.figure.axes[1].lines[0].get_xdata()
    # A west wind is from 270°; at h = 0 the power law is calm, so no direction.
    assert np.isnan(direction[0])
    np.testing.assert_allclose(direction[1:], 270.0, atol=1e-9)
    with pytest.raises(ps.ParameterError, match=r"parastab\.wind part"):
        plot.wind_profile("west", h)


def test_ground_track_draws_north_against_east(run: ps.SimulationResult) -> None:
    ax = plot.ground_track(run, label="fig 9")
    line = ax.lines[0]
    np.testing.assert_array_equal(line.get_xdata(), run.y[ps.STATE_NAMES.index("y")])
    np.testing.assert_array_equal(line.get_ydata(), run.y[ps.STATE_NAMES.index("x")])
    assert ax.get_xlabel() == "east y / L"
