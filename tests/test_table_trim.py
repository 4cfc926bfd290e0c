"""A tabulated canopy that glides (issue 18, Deliver 1's Done-when): C_N = 0 at 0 and at
±15° with a negative slope at 0, as a flat circular canopy's. Its gliding trim is found,
its modes agree with the eigenvalues of the reference's finite-difference Jacobian, and a
nonlinear run released near it settles as the linear analysis says."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import parastab as ps
from parastab import _core
from parastab import reference as ref
from parastab.linearization import _reduction

N = int(_core.LAYOUT["n_dynamic"])
DEGREES = [0, 5, 10, 15, 20, 30, 45, 60, 90, 120, 150, 180]
#: C_N falls to −0.04 at 10°, crosses zero upwards at 15° and peaks broadside; C_T falls
#: with incidence and reverses past 90°. The payload's centre of pressure is at its CG
#: (r4T = 0), so the payload adds no static instability of its own.
CANOPY = ps.aero.Table(
    alpha=np.radians(DEGREES),
    cn=[0.0, -0.030, -0.040, 0.0, 0.05, 0.15, 0.30, 0.40, 0.45, 0.3, 0.15, 0.0],
    ct=[0.8, 0.8, 0.79, 0.77, 0.75, 0.7, 0.6, 0.45, 0.2, -0.2, -0.5, -0.6],
)
SYSTEM = ps.paper_sample(r4T=0.0).replace(aero_parachute=CANOPY)


@pytest.fixture(scope="module")
def glide() -> ps.Trim:
    found = ps.trims(SYSTEM, (0.0, 1.2), n_starts=7)
    assert len(found) == 2
    vertical, glide = found
    # Vertical descent is a trim, statically unstable (a real root, the C_N slope < 0).
    assert vertical.alpha1 == 0.0
    assert vertical.linearize().roots[np.abs(vertical.linearize().roots.imag) == 0].real.max() > 0.1
    return glide


def test_the_table_canopy_trims_near_15_degrees(glide: ps.Trim) -> None:
    assert glide.residual_norm < 1e-12
    # The parachute trims a little past C_N's zero (the riser and payload pull it on).
    assert math.degrees(glide.alpha1) == pytest.approx(16.50, abs=0.01)
    assert math.degrees(glide.glide_angle) == pytest.approx(3.01, abs=0.01)
    assert glide.riser_force > 0.0


def test_its_modes_agree_with_the_reference_finite_difference_jacobian(glide: ps.Trim) -> None:
    lin = glide.linearize()
    theirs = ref.linearize(SYSTEM, glide.state)  # Richardson differences, orthonormal basis
    assert theirs.roots.size == lin.roots.size == 14
    left = list(theirs.roots)
    paired = []
    for z in lin.roots:
        k = int(np.argmin([abs(w - z) for w in left]))
        paired.append(left.pop(k))
    # The Done-when's 1e-6; measured 2.3e-13 (the differences are good to ~1e-12 of |J|).
    np.testing.assert_allclose(np.array(paired), lin.roots, rtol=0, atol=1e-6)
    # The glide is stable, though its fast parachute pair only just (Re = −1.5e-5).
    assert lin.lambda_p < 0.0
    assert lin.lambda_p == pytest.approx(-1.5e-5, abs=1e-6)


def test_a_run_released_near_the_glide_settles_as_the_analysis_says(glide: ps.Trim) -> None:
    lin = glide.linearize()
    r = _reduction(SYSTEM, glide.state)  # the kept states x of lin.state_matrix, and S
    t = np.linspace(0.0, 300.0, 301)

    def deviation(eps: float) -> float:
        # A small pitch of the parachute, put on the riser constraint's tangent space.
        dz = np.zeros(N)
        dz[ps.STATE_NAMES.index("th1")] = eps
        x0 = r.reader @ dz
        y0 = glide.state.copy()
        y0[:N] += r.basis @ x0
        run = ps.simulate(SYSTEM, (0.0, 300.0), y0, rtol=1e-12, atol=1e-15, t_eval=t)
        x = r.reader @ (run.y[:N] - glide.state[:N, None])
        linear = np.array([scipy.linalg.expm(lin.state_matrix * tk) @ x0 for tk in t[::10]]).T
        x = x[:, ::10]
        return float(np.abs(x - linear).max())

    # The nonlinear run follows x(t) = exp(A t) x0 to second order in the disturbance.
    small, smaller = deviation(1e-4), deviation(5e-5)
    assert small < 0.05 * 1e-4
    assert small / smaller == pytest.approx(4.0, rel=0.1)
    # Released 0.5° off, it stays by the glide over t* 0–2000 and settles towards it: the
    # swing of θ1 about the trim falls from 1.04° to 0.37°, the better-damped modes gone
    # and the fast parachute pair left, which decays at 1.5e-5 per t* (over ~1e5 t*).
    y0 = glide.state.copy()
    y0[ps.STATE_NAMES.index("th1")] += math.radians(0.5)
    run = ps.simulate(
        SYSTEM, (0.0, 2000.0), y0, rtol=1e-10, atol=1e-13, t_eval=np.linspace(0, 2000, 4001)
    )
    off = np.degrees(
        np.abs(run.y[ps.STATE_NAMES.index("th1")] - glide.state[ps.STATE_NAMES.index("th1")])
    )
    assert off.max() < 1.1
    assert off[-400:].max() < 0.4 * off[:400].max()
