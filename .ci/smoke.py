"""Smoke test of an installed parastab wheel (.ci/wheels runs it in fresh virtualenvs).

It checks that the installed package, not a source tree, is the one imported, and that the
extension's linear analysis, one short run and one small batch (SIMD lanes and scalar)
agree with the pure-Python reference or with each other. It prints one line per check and
closes with ``smoke: N passed, N failed``; the exit status is the number of failures.
"""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import traceback
from collections.abc import Callable
from pathlib import Path

import numpy as np

import parastab as ps
from parastab import reference as ref

CHECKS: list[Callable[[], str]] = []


def check(f: Callable[[], str]) -> Callable[[], str]:
    CHECKS.append(f)
    return f


@check
def installed() -> str:
    # The wheel's copy, in this interpreter's site-packages, and the compiled extension.
    here = Path(ps.__file__).resolve()
    site = Path(sysconfig.get_paths()["purelib"]).resolve()
    assert site in here.parents, f"parastab imported from {here}, not from {site}"
    core = Path(ps._core.__file__).resolve()
    assert core.suffix == ".so" and site in core.parents, core
    return f"{here.parent} ({core.name})"


@check
def config() -> str:
    ps.show_config()
    out = subprocess.run(
        [str(Path(sys.executable).with_name("parastab")), "--version"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert out.startswith(f"parastab {ps.__version__}"), out
    return "show_config and the parastab --version entry point"


@check
def linear() -> str:
    # The paper's sample against the reference's independent linear analysis: the same
    # seven roots (both are eigenvalues of the same 7x7 A, ~1e-12 apart in practice) and
    # hence the same lambda_p; the sample diverges, CNa1 = 1.0 makes it stable.
    for system, unstable in ((ps.paper_sample(), True), (ps.paper_sample(CNa1=1.0), False)):
        lin, r = ps.linear_analysis(system), ref.linear_analysis(system)
        assert lin.roots.shape == (7,) and np.all(np.isfinite(lin.roots))
        a = lin.roots[np.lexsort((lin.roots.imag, lin.roots.real))]
        b = np.asarray(r.roots)[np.lexsort((np.imag(r.roots), np.real(r.roots)))]
        np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-10)
        assert abs(lin.lambda_p - r.lambda_p) <= 1e-10 + 1e-8 * abs(r.lambda_p)
        assert (lin.lambda_p > 0) == unstable, lin.lambda_p
    sweep = ps.lambda_p(CNa1=np.array([0.3, 1.0]))
    assert sweep.shape == (2,)
    return f"lambda_p {ps.linear_analysis(ps.paper_sample()).lambda_p:+.6f} = reference's"


@check
def simulate() -> str:
    # Fig. 9's system pitched 5 degrees, t* 0-10, against the reference through solve_ivp:
    # at rtol 1e-10 both are within ~1e-8 of the exact solution, so 1e-6 is a safe bound.
    fig9 = ps.paper_sample("cubic")
    y0 = ps.pitched_state(fig9, 5.0)
    t = np.linspace(0.0, 10.0, 21)
    rust = ps.simulate(fig9, (0.0, 10.0), y0, rtol=1e-10, atol=1e-12, t_eval=t)
    python = ref.simulate(fig9, (0.0, 10.0), y0, rtol=1e-10, atol=1e-12, t_eval=t)
    assert rust.status == 0 and python.status == 0
    assert rust.y.shape == (len(ps.STATE_NAMES), len(t))
    np.testing.assert_allclose(rust.y, python.y, rtol=0, atol=1e-6)
    np.testing.assert_allclose(rust.riser_force, python.riser_force, rtol=0, atol=1e-6)
    return f"{rust.nfev} evaluations, max |dy| {np.max(np.abs(rust.y - python.y)):.1e}"


@check
def batch() -> str:
    # Eight runs, two chunks of lanes: the SIMD ensembles and the scalar integrator differ
    # by rounding only (the lanes' sin, cos and atan2 are polynomials), so at rtol 1e-8
    # over t* 150 the summaries agree to ~1e-9; 1e-6 relative catches any real difference.
    fig9 = ps.paper_sample("cubic")
    y0 = np.array([ps.pitched_state(fig9, d) for d in np.linspace(1.0, 12.0, 8)])
    lanes, scalar = (
        ps.simulate_batch(fig9, (0.0, 150.0), y0, rtol=1e-8, atol=1e-10, n_threads=2, simd=simd)
        for simd in (True, False)
    )
    assert len(lanes) == 8 and list(lanes.status) == list(scalar.status)
    assert list(lanes.diverged) == list(scalar.diverged)
    for column in ("max_abs_th1", "max_abs_th3", "final_th1", "final_th3", "t_final"):
        np.testing.assert_allclose(lanes[column], scalar[column], rtol=1e-6, atol=1e-8)
    return f"8 runs, {int(lanes.diverged.sum())} diverged, lanes = scalar"


def main() -> int:
    failed = 0
    for f in CHECKS:
        try:
            print(f"ok   {f.__name__}: {f()}", flush=True)
        except Exception:
            failed += 1
            print(f"FAIL {f.__name__}", flush=True)
            traceback.print_exc()
    print(f"smoke: {len(CHECKS) - failed} passed, {failed} failed")
    return failed


if __name__ == "__main__":
    sys.exit(main())
