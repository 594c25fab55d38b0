"""The drogue acceleration the cascade feeds forward (``[controller.gains] drogue_accel``): from
the navigation filter it reaches the flight only at ref_order >= 1, and what is logged of it
follows the true drogue's acceleration with its sign (the frame and the wiring, end to end)."""

from __future__ import annotations

import numpy as np

import aardock
from aardock.io.scenario import load_scenario

DT = 0.02


def _run(ref_order: int, source: str):
    scn = load_scenario("case2-moderate-real-bhosm-tuned").with_updates(
        timing={"duration_s": 50.0}, flows={"seed": 6040},
        controller={"kind": "bhosm", "gains": {"ref_order": ref_order, "drogue_accel": source}})
    return aardock.simulate(scn, "bhosm")


def test_the_source_matters_only_when_the_acceleration_is_fed_forward():
    """At ref_order 0 the source of an acceleration nobody feeds forward leaves the run
    bitwise as it was; at ref_order 1 the filter's estimate moves the surfaces."""
    td0, nav0 = _run(0, "td"), _run(0, "navigation")
    assert np.array_equal(td0["aileron"].values, nav0["aileron"].values)
    nav1 = _run(1, "navigation")
    assert not np.array_equal(td0["aileron"].values, nav1["aileron"].values)


def test_the_logged_filter_estimate_follows_the_true_drogue_acceleration():
    """In moderate turbulence (realistic sensors), the logged filter estimate of the eq-12
    command's acceleration against the true drogue's (second differences of its logged
    position, smoothed over 0.2 s) after 30 s: the same sign sideways and vertically
    (correlation > 0.5), and the scale within a factor of 2: the truth regressed on the estimate
    has slope 0.5-2 (1 for a conditional mean; measured 0.61 sideways and 1.03 vertically on
    this run, the pendulum model being approximate). What it catches: a sign or axis error, a
    missing factor w (3.4) or a doubled term, not the estimate's quality
    (docs/DROGUE-ACCELERATION.md measures that)."""
    ds = _run(0, "navigation")
    t = ds["time"].values
    m = t >= 30.0
    k = np.ones(10) / 10
    for ax, col in (("y", "drogue_east"), ("z", "drogue_down")):
        x = ds[col].values
        a = np.zeros_like(x)
        a[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / DT ** 2
        a = np.convolve(a, k, mode="same")
        est = ds[f"drogue_acc_nav_{ax}"].values
        r = np.corrcoef(est[m], a[m])[0, 1]
        slope = np.dot(est[m] - est[m].mean(), a[m] - a[m].mean()) / np.sum((est[m] - est[m].mean()) ** 2)
        assert r > 0.5, (ax, r)
        assert 0.5 < slope < 2.0, (ax, slope)
