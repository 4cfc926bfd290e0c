"""The linear model driven by wind (docs/theory.md §5.1.10; issue 15's small-gust item).

The input matrix E of x' = A x + E w is checked against finite differences of the
nonlinear right-hand side (the core's ``ps.rhs`` in a uniform wind, and the reference's own
elimination with a wind at one body only), against Galilean invariance (a uniform steady
wind moves the equilibrium by the drift alone), and between the paper's pitch plane and the
full-state linearisation; then a 0.1 m/s 1−cosine gust on a physical system is run through
the nonlinear model and through the linear one.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import parastab as ps
from parastab.reference import model as ref_model

from .strategies import PHYSICAL

NAMES = ps.STATE_NAMES
VELOCITY = ("u1", "v1", "w1", "u3", "v3", "w3")


def physical() -> ps.System:
    """A 40 kg payload under a 1.2 m parachute, descending at C0 ≈ 25 m/s (SI input)."""
    return ps.System.from_physical(**PHYSICAL)


def length(system: ps.System) -> float:
    return float(sum(system.inputs[k] for k in ("L1", "L2", "L3")))


def general_state() -> np.ndarray:
    """A state away from any trim: pitched, yawed, rolled, with rates and lateral slip."""
    y = ps.pitched_state(ps.paper_sample(), 8.0)
    for name, value in {
        "v1": 0.03,
        "v3": -0.02,
        "p1": 0.01,
        "q1": -0.02,
        "q3": 0.04,
        "p3": 0.015,
        "psi1": 0.2,
        "phi3": -0.05,
        "th2": 0.12,
        "z": -40.0,
    }.items():
        y[NAMES.index(name)] = value
    return y


def uniform(component: int, value: float) -> ps.wind.Uniform:
    """A uniform wind of ``value`` (signed) along Earth axis ``component`` (x north, y east,
    z down)."""
    if component == 2:
        return ps.wind.Uniform(0.0, 0.0, vertical=-value)  # vertical is positive up
    # Meteorological: a wind from d blows along −(cos d, sin d); a speed is >= 0.
    toward = (180.0, 0.0) if component == 0 else (270.0, 90.0)
    return ps.wind.Uniform(abs(value), toward[0] if value > 0 else toward[1])


# --- the input matrix against finite differences ------------------------------------------


@pytest.mark.parametrize("which", ["reference", "general", "shear"])
def test_wind_jacobian_matches_finite_differences_of_rhs(which: str) -> None:
    # A uniform wind moves both bodies' winds at once: its derivative is the sum of the two
    # bodies' columns. Central differences of step h: truncation ~h²·|f'''| ~ 1e-12, rounding
    # ~1e-16/h ~ 1e-10, so 1e-8 leaves a margin and is far below the entries (~1e-3..1e-1).
    s = ps.paper_sample(aero="cubic")
    y = ps.reference_state(s) if which == "reference" else general_state()
    base = ps.wind.PowerLaw(0.05, 10.0, 0.3, 45.0) if which == "shear" else None
    jac = ps.wind_jacobian(s, y, t=0.5, wind=base)
    assert jac.shape == (len(NAMES), len(ps.WIND_INPUT_NAMES))
    h = 1e-6
    for k in range(3):

        def f(value: float, k: int = k) -> np.ndarray:
            w = uniform(k, value)
            return ps.rhs(s, y, t=0.5, wind=w if base is None else base + w)

        fd = (f(h) - f(-h)) / (2 * h)
        np.testing.assert_allclose(jac[:, k] + jac[:, k + 3], fd, rtol=0, atol=1e-8)
    # The position rows: the states are velocities over the ground.
    assert np.all(jac[[NAMES.index(n) for n in ("x", "y", "z")]] == 0.0)


def test_wind_jacobian_per_body_matches_the_reference() -> None:
    # The reference solves the 13 unknowns at once (another elimination): drive it with a
    # wind at one body only (a field that is δ at that body's point and 0 at the other's)
    # and difference it. Same error budget as above, 1e-8.
    s = ps.paper_sample(aero="cubic")
    y = general_state()
    jac = ps.wind_jacobian(s, y)
    m = ref_model._prepare(s)
    x1 = y[[NAMES.index(n) for n in ("x", "y", "z")]]
    h = 1e-6
    for column in range(6):
        body, k = divmod(column, 3)

        def f(step: float, body: int = body, k: int = k) -> np.ndarray:
            def field(t: float, r: np.ndarray) -> np.ndarray:
                at_parachute = bool(np.array_equal(r, x1))
                w = np.zeros(3)
                if at_parachute == (body == 0):
                    w[k] = step
                return w

            return ref_model._rhs(m, y, 0.0, field)

        fd = (f(h) - f(-h)) / (2 * h)
        np.testing.assert_allclose(jac[:, column], fd, rtol=0, atol=1e-8)


# --- the pitch plane and the full state -----------------------------------------------------


@pytest.mark.parametrize("make", [lambda: ps.paper_sample(CNa1=1.0), physical])
def test_pitch_plane_input_matrix_is_the_full_one_on_its_states(make: Any) -> None:
    s = make()
    eq29 = ps.linear_analysis(s)
    lin = ps.linearize(s, ps.reference_state(s))
    E = lin.input_matrix
    assert E.shape == (len(lin.state_names), 6) and lin.input_names == ps.WIND_INPUT_NAMES
    rows = [lin.state_names.index(n) for n in ps.LINEAR_STATE_NAMES]
    col = ps.WIND_INPUT_NAMES.index
    pitch = E[np.ix_(rows, [col(n) for n in ps.PITCH_INPUT_NAMES])]
    # The same derivatives from two routes (G's in closed form; dual numbers through the
    # 24-state model, then the reduction): rounding of the G's, ~1e-15 relative.
    scale = float(np.abs(pitch).max())
    np.testing.assert_allclose(pitch, ps.pitch_input_matrix(eq29), rtol=0, atol=1e-13 * scale)
    # The pitch plane is driven by the north wind alone: the east and vertical winds drive the
    # yaw plane and the axial set, which decouple from it at vertical descent.
    others = [col(n) for n in ps.WIND_INPUT_NAMES if n not in ps.PITCH_INPUT_NAMES]
    assert np.abs(E[np.ix_(rows, others)]).max() <= 1e-13 * scale
    # The yaw plane: v1 with G1, v3 with G5 and p3 with −G9 (φ tilts the other way, §1.3).
    G = eq29.G
    row = lin.state_names.index
    yaw = {("v1", "Wy1"): G[0], ("v3", "Wy3"): G[4], ("p3", "Wy3"): -G[8]}
    for (state, wind), value in yaw.items():
        assert E[row(state), col(wind)] == pytest.approx(value, rel=1e-12)
    # The axial set: (k1 r1 + k3 r3 rA) w' = −2 C_T1 w̃1 − 2 rA C_T3 w̃3, so the vertical wind
    # at each body enters w1' with G15 times that body's share of the drag.
    d = s.dimensionless
    shares = (s.aero_parachute.ct0, d["rA"] * s.aero_payload.ct0)
    g15 = -eq29.axial_root
    for wind, share in zip(("Wz1", "Wz3"), shares, strict=True):
        assert E[row("w1"), col(wind)] == pytest.approx(g15 * share / d["CT0"], rel=1e-12)


# --- Galilean invariance ----------------------------------------------------------------------


@pytest.mark.parametrize("make", [lambda: ps.paper_sample(CNa1=1.0), physical])
def test_uniform_steady_wind_only_drifts(make: Any) -> None:
    # A uniform steady wind W leaves the motion relative to the air unchanged: the forced
    # linear model's equilibrium is the calm one with each body's velocity over the ground
    # moved by B_jᵀ W (B_j = I at vertical descent), the attitudes and rates untouched.
    # A x + E w = 0 there exactly (it is the derivative of f(y + δ(W), W) = f(y, 0)); to
    # rounding of the entries, ~1e-15 of the largest.
    s = make()
    lin = ps.linearize(s, ps.reference_state(s))
    a, e = lin.state_matrix, lin.input_matrix
    scale = float(np.abs(a).max() + np.abs(e).max())
    for w_earth in np.eye(3):
        w = np.concatenate([w_earth, w_earth])
        x = np.array(
            [w_earth["uvw".index(n[0])] if n in VELOCITY else 0.0 for n in lin.state_names]
        )
        np.testing.assert_allclose(a @ x + e @ w, 0.0, rtol=0, atol=1e-14 * scale)
        # It is an equilibrium of the response too, and nothing but the drift moves.
        t = np.linspace(0.0, 30.0, 31)
        held = ps.linear_response(lin, np.tile(w, (t.size, 1)), t, x0=x)
        np.testing.assert_allclose(held, np.tile(x[:, None], t.size), rtol=0, atol=1e-12)
    # The pitch plane: u1 = u3 = W, every angle and rate zero.
    eq29 = ps.linear_analysis(s)
    x = np.array([1.0 if n in ("u1", "u3") else 0.0 for n in ps.LINEAR_STATE_NAMES])
    residual = eq29.state_matrix @ x + ps.pitch_input_matrix(eq29) @ np.ones(2)
    np.testing.assert_allclose(residual, 0.0, rtol=0, atol=1e-14 * scale)
    # A steady shear is no Galilean change: its equilibrium tilts the bodies.
    shear = np.linalg.solve(eq29.state_matrix, -ps.pitch_input_matrix(eq29) @ [1.0, 0.0])
    assert np.abs(shear[[ps.LINEAR_STATE_NAMES.index(n) for n in ("th1", "th3")]]).min() > 1e-3


# --- the gust ---------------------------------------------------------------------------------

#: The nonlinear runs' tolerances: their error (~1e-11 of the states) is far below the
#: linearisation's (below).
RUN = {"rtol": 1e-11, "atol": 1e-14}


def _pitch_peak_check(nonlinear: np.ndarray, linear: np.ndarray) -> None:
    """The peak |pitch| within the issue's 2%, and the whole history within 1e-4 of it.

    The error of the linear model is the response's cubic remainder: reversing the gust
    mirrors the motion, so the pitch is odd in the gust and no quadratic term is left; its
    relative size is ~(gust/C0)² = (0.1/25)² = 1.6e-5 (measured 5e-6). 1e-4 of the peak is
    that with a margin of about 6, and still tells a wrong E: G1 off by 0.01% fails it
    (this response is mostly the chute's; G5 off by 0.1% moves it by 7e-5, and the
    finite-difference tests above pin every entry); the integrations add ~1e-10.
    """
    peak_linear = float(np.abs(linear).max())
    peak_nonlinear = float(np.abs(nonlinear).max())
    assert peak_linear > 0.0
    assert abs(peak_nonlinear - peak_linear) <= 0.02 * peak_linear
    assert abs(peak_nonlinear - peak_linear) <= 1e-4 * peak_linear
    assert float(np.abs(nonlinear - linear).max()) <= 1e-4 * peak_linear


def test_small_gust_matches_the_linear_model() -> None:
    # A 0.1 m/s gust blowing north (from the south), 1−cosine over 1 s up, 1 s held, 1 s
    # down: of the order of the system's periods (0.15, 0.63 and 1.4 s). While the wind
    # rises the chute, with the most area for its mass, is pushed north before the payload
    # follows, so the system leans (θ < 0, about 0.22° at the peak); a steady wind would
    # leave it upright, drifting (the test above).
    s = physical()
    gust = ps.wind.CosineGust(0.1, 180.0, onset=1.0, rise=1.0, hold=1.0, fall=1.0)
    t_star = length(s) / s.C0
    t = np.linspace(0.0, 12.0 / t_star, 2001)
    y0 = ps.reference_state(s)
    run = ps.simulate(s, (t[0], t[-1]), y0, wind=gust, t_eval=t, **RUN)
    assert run.status == 0
    eq29 = ps.linear_analysis(s)
    pitch = ps.linear_response(eq29, gust, t)
    full_lin = ps.linearize(s, y0)
    full = ps.linear_response(full_lin, gust, t)
    for body in "123":
        name = "th" + body
        linear = pitch[ps.LINEAR_STATE_NAMES.index(name)]
        _pitch_peak_check(run.y[NAMES.index(name)], linear)
        # The full-state linearisation gives the same response, to the integration's 1e-10.
        np.testing.assert_allclose(
            full[full_lin.state_names.index(name)], linear, rtol=0, atol=1e-6 * np.abs(linear).max()
        )
        # Still before the onset, then leaning north (θ < 0 tilts z, chute to payload, south).
        assert np.all(linear[t * t_star <= 1.0] == 0.0) and float(linear.min()) < -1e-3


def test_a_gust_in_a_uniform_wind_is_the_calm_gust_response() -> None:
    # Galilean invariance of the forced model: in a uniform 3 m/s wind, linearised at the
    # relative trim (ps.trim in that wind: the calm descent, drifting), the same gust gives
    # the calm linear response in every angle and rate (the body-axis velocities over the
    # ground differ by the drift turned with the bodies, θ·W, and are not compared), and the
    # nonlinear run in wind + gust agrees with it as in calm air. The two linear responses
    # are two integrations (rtol 1e-10 a step) of the same motion in other coordinates:
    # measured 1.1e-8 of the peak apart, held to 1e-7.
    s = physical()
    drift = ps.wind.Uniform(3.0, 240.0)
    calm = ps.linearize(s, ps.reference_state(s))
    windy = ps.linearize(s, ps.trim(s, wind=drift).state, wind=drift)
    assert windy.state_names == calm.state_names
    np.testing.assert_allclose(windy.input_matrix, calm.input_matrix, rtol=0, atol=1e-14)
    gust = ps.wind.CosineGust(0.1, 180.0, onset=1.0, rise=1.0, hold=1.0, fall=1.0)
    t = np.linspace(0.0, 12.0 * s.C0 / length(s), 801)
    x_calm, x_windy = (ps.linear_response(lin, gust, t) for lin in (calm, windy))
    run = ps.simulate(s, (t[0], t[-1]), windy.state, wind=drift + gust, t_eval=t, **RUN)
    assert run.status == 0
    for k, name in enumerate(calm.state_names):
        if name[0] in "uvw":
            continue
        peak = float(np.abs(x_calm).max())
        np.testing.assert_allclose(x_windy[k], x_calm[k], rtol=0, atol=1e-7 * peak)
        if name.startswith("th"):
            _pitch_peak_check(run.y[NAMES.index(name)], x_windy[k])


def test_gust_by_altitude_drives_the_yaw_plane_body_by_body() -> None:
    # A 0.1 m/s gust blowing east, met by altitude: the payload's centre of pressure, L below
    # the parachute, meets it 0.16 s first, so the two bodies' columns of E act apart. The
    # full-state linearisation's input matrix drives the yaw plane (φ), with φ > 0 for an
    # east wind (φ tilts z toward −y).
    s = physical()
    scale = length(s)
    gust = ps.wind.CosineGust(
        0.1, 270.0, onset=990.0, rise=25.0, hold=25.0, fall=25.0, trigger="altitude"
    )
    t = np.linspace(0.0, 8.0 * s.C0 / scale, 2001)
    y0 = ps.reference_state(s)
    y0[NAMES.index("z")] = -1000.0 / scale  # released at 1000 m
    run = ps.simulate(s, (t[0], t[-1]), y0, wind=gust, t_eval=t, **RUN)
    assert run.status == 0
    lin = ps.linearize(s, y0)
    x = ps.linear_response(lin, gust, t)
    for body in "123":
        linear = x[lin.state_names.index("phi" + body)]
        _pitch_peak_check(run.y[NAMES.index("phi" + body)], linear)
        assert float(linear.max()) > 1e-3


def test_sampled_wind_matches_the_wind_part() -> None:
    # The same gust as samples, linear between them: the hold's error is ~(Δt)²|w''|/8 per
    # unit of forcing, (0.04)²·(π/5)²/8 ~ 1e-4 of the gust, so the response agrees to ~1e-4
    # of its peak.
    s = ps.paper_sample(CNa1=1.0)
    eq29 = ps.linear_analysis(s)
    gust = ps.wind.CosineGust(0.01, 180.0, onset=5.0, rise=5.0, hold=5.0, fall=5.0)
    t = np.linspace(0.0, 40.0, 1001)
    north = gust.velocity(t, np.zeros((t.size, 3)))[:, 0]
    exact = ps.linear_response(eq29, gust, t)
    sampled = ps.linear_response(eq29, np.column_stack([north, north]), t)
    np.testing.assert_allclose(sampled, exact, rtol=0, atol=3e-4 * np.abs(exact).max())


# --- bad input ----------------------------------------------------------------------------------


def test_bad_input_is_a_parameter_error_naming_it() -> None:
    s = ps.paper_sample()
    eq29 = ps.linear_analysis(s)
    t = np.linspace(0.0, 1.0, 5)
    good = np.zeros((t.size, 2))
    cases = [
        (lambda: ps.linear_response("lin", good, t), "linear"),
        (lambda: ps.linear_response(eq29, np.zeros((t.size, 3)), t), "wind"),
        (lambda: ps.linear_response(eq29, "gust", t), "wind"),
        (lambda: ps.linear_response(eq29, good, t[::-1]), "t = "),
        (lambda: ps.linear_response(eq29, good, [[0.0, 1.0]]), "t = "),
        (lambda: ps.linear_response(eq29, good, t, x0=np.zeros(6)), "x0"),
        (lambda: ps.linear_response(eq29, good, t, position=[0.0, 1.0]), "position"),
        (lambda: ps.linear_response(eq29, good, t, rtol=0.0), "rtol"),
        (lambda: ps.pitch_input_matrix(ps.linearize(s, ps.reference_state(s))), "linear"),
        (lambda: ps.wind_jacobian(s, np.zeros(3)), "y"),
        (lambda: ps.wind_jacobian(s, ps.reference_state(s), t=float("nan")), "t"),
        (lambda: ps.wind_jacobian(s, ps.reference_state(s), wind=3.0), "wind"),
    ]
    for call, name in cases:
        with pytest.raises(ps.ParameterError, match=name):
            call()
