"""What a run reports of its wind: the wind each body met along the way, and its plot."""

from __future__ import annotations

import numpy as np
import pytest

import parastab as ps

from .strategies import PHYSICAL

CUBIC = ps.paper_sample("cubic")
SYSTEM = ps.System.from_physical(**PHYSICAL)
X, Y, Z = (ps.STATE_NAMES.index(n) for n in "xyz")


def run(system: ps.System, wind: ps.wind.WindPart, pitch: float = 6.0) -> ps.SimulationResult:
    y0 = ps.pitched_state(system, pitch)
    y0[Z] -= 30.0
    return ps.simulate(system, (0.0, 12.0), y0, wind=wind, t_eval=np.linspace(0, 12, 25))


def test_a_uniform_wind_is_the_same_at_both_bodies() -> None:
    wind = ps.wind.Uniform(0.2, direction=135.0, vertical=0.01)
    res = run(CUBIC, wind)
    seen = ps.winds_seen(CUBIC, res.t, res.y, wind)
    w = wind.velocity(0.0, [0.0, 0.0, 0.0])
    for body in ("parachute", "payload"):
        assert np.allclose(seen[body], w, rtol=0, atol=1e-15)


def test_in_a_shear_each_body_meets_the_wind_at_its_own_point() -> None:
    shear = ps.wind.PowerLaw(0.3, 10.0, 0.25, direction=250.0)
    res = run(CUBIC, shear)
    seen = ps.winds_seen(CUBIC, res.t, res.y, shear)
    d = CUBIC.dimensionless
    for k in (0, 12, 24):
        y = res.y[:, k]
        # The payload's centre of pressure: r4 beyond its CG along its own axis.
        psi, th, phi = (y[ps.STATE_NAMES.index(a + "3")] for a in ("psi", "th", "phi"))
        axis = ps.reference.model.direction_cosines(psi, th, phi)[:, 2]
        cp3 = ps.payload_position(CUBIC, y) + d["r4"] * axis
        assert np.allclose(seen["payload"][k], shear.velocity(res.t[k], cp3), atol=1e-14)
        assert np.allclose(seen["parachute"][k], shear.velocity(res.t[k], y[[X, Y, Z]]), atol=1e-14)
    # The parachute is higher, so it meets the stronger wind.
    speed = {b: np.hypot(*seen[b][:, :2].T) for b in seen}
    assert np.all(speed["parachute"] > speed["payload"])


def test_a_physical_system_reports_metres_per_second() -> None:
    wind = ps.wind.Uniform(5.0, direction=270.0)  # m/s, from the west
    res = run(SYSTEM, wind, pitch=2.0)
    seen = ps.winds_seen(SYSTEM, res.t, res.y, wind)
    assert np.allclose(seen["payload"][:, 1], 5.0, rtol=1e-14)


def test_still_air_is_zero() -> None:
    res = run(CUBIC, ps.wind.Sum())
    seen = ps.winds_seen(CUBIC, res.t, res.y, None)
    assert not seen["parachute"].any() and not seen["payload"].any()


def test_bad_shapes_are_named() -> None:
    res = run(CUBIC, ps.wind.Uniform(0.1))
    with pytest.raises(ps.ParameterError, match="must be"):
        ps.winds_seen(CUBIC, res.t[:-1], res.y, None)


def test_wind_history_plot() -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    gust = ps.wind.CosineGust(2.0, 90.0, onset=1.0, rise=0.5, hold=0.5, fall=0.5)
    res = run(SYSTEM, gust, pitch=1.0)
    ax = Figure().subplots()
    ps.plot.wind_history(res, SYSTEM, gust, ax)
    lines = ax.get_lines()
    assert len(lines) == 6 and ax.get_ylabel() == "wind / m/s"
    # The east component (blowing west, from the east): −2 m/s at the gust's hold.
    east = next(ln for ln in lines if ln.get_label() == "payload: east")
    assert float(np.min(east.get_ydata())) == pytest.approx(-2.0, rel=1e-6)
    with pytest.raises(ps.ParameterError, match="SimulationResult"):
        ps.plot.wind_history((res.t, res.y), SYSTEM, gust, ax)  # type: ignore[arg-type]
