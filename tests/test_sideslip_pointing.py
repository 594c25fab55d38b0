"""Sideslip pointing (``Gains.sideslip_pointing``, ``control.cascade.sideslip_pointing``), a
departure from the paper's beta_k* = 0: beta_k* += sat(k e_py / l, limit).

Checked against the flight itself, not the formula: the probe sits ahead of the CG, so at a
fixed course a positive path sideslip (the velocity from the right of the nose, nose yawed
left) swings the probe west. In a turbulent run with the weight on, the commanded sideslip must
follow the probe's lateral error (NED east, probe minus drogue) with its sign, and the sideslip
flown must move the probe's error toward zero (its rate of the opposite sign). A sign error in
either the command or the geometry fails both."""

from __future__ import annotations

import math

import numpy as np
import pytest

import aardock
from aardock.io.scenario import load_scenario


def _run(k, limit_deg=3.0):
    ctrl = load_scenario("case2-moderate-real-bhosm-tuned").model_dump(exclude_unset=True)["controller"]
    scn = load_scenario("case2-moderate-real").with_updates(
        controller=ctrl, timing={"duration_s": 50.0}, flows={"seed": 6000})
    scn = scn.with_updates(controller={"gains": {"sideslip_pointing": k, "sideslip_pointing_max_deg": limit_deg}})
    ds = aardock.simulate(scn, "bhosm")
    assert not ds.attrs.get("diverged")
    w = ds["time"].values >= scn.timing.metrics_start_s
    return ds, w


def test_the_pointing_sideslip_has_the_sign_that_closes_the_probes_lateral_error():
    ds, w = _run(0.3)
    e_y = ds["e_y"].values[w]
    cmd = ds["cmd_beta_k"].values[w]
    beta = ds["beta_k"].values[w]
    assert np.corrcoef(cmd, e_y)[0, 1] > 0.8
    de_y = np.gradient(e_y, float(ds["time"].values[1] - ds["time"].values[0]))
    assert np.corrcoef(beta, de_y)[0, 1] < -0.5


def test_the_pointing_command_stays_within_its_limit():
    ds, w = _run(1.0, limit_deg=0.5)
    assert float(np.max(np.abs(ds["cmd_beta_k"].values[w]))) <= math.radians(0.5) + 1e-12


def test_weight_zero_is_the_paper_bitwise():
    ds0, _ = _run(0.0)
    ctrl = load_scenario("case2-moderate-real-bhosm-tuned").model_dump(exclude_unset=True)["controller"]
    ref = aardock.simulate(load_scenario("case2-moderate-real").with_updates(
        controller=ctrl, timing={"duration_s": 50.0}, flows={"seed": 6000}), "bhosm")
    np.testing.assert_array_equal(ds0["aileron"].values, ref["aileron"].values)
    assert float(np.max(np.abs(ds0["cmd_beta_k"].values))) == 0.0


@pytest.mark.parametrize("field, value", [("sideslip_pointing", 1.5), ("sideslip_pointing", -0.1),
                                          ("sideslip_pointing_max_deg", 0.0), ("sideslip_pointing_max_deg", 20.0)])
def test_out_of_range_pointing_is_refused(field, value):
    with pytest.raises(ValueError, match=field):
        load_scenario("case2-moderate-real").with_updates(controller={"gains": {field: value}})
