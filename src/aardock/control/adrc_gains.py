"""Scenario section ``[controller.adrc]``: the bandwidths of the linear ADRC docking controller
(``control.adrc``). Every default is stated with its reason in the field comments.

Loops: ``vk`` ground speed (throttle), ``1`` position y, z, ``2`` flight path chi, gamma,
``3`` attitude alpha_k, beta_k, mu, ``4`` body rates p, q, r; one bandwidth per loop, shared by
its components (the layout of Table 1's H gains). All in rad/s.

Rule for the defaults (Gao 2003, "Scaling and bandwidth-parameterization based controller
tuning"): the controller bandwidth w_c of each loop is the scenario's own FLC/BHOSM loop gain
``controller.gains.H_*`` of that loop (each loop of the cascade is first order, so H is its
closed-loop bandwidth), so that ADRC starts from the same loop bandwidths as the controllers it
is compared with; the observer bandwidth is w_o = wo_ratio * w_c with wo_ratio = 4, the middle
of Gao's 3-5 range. Nothing here is tuned against a run.
"""

from __future__ import annotations

from pydantic import Field, field_validator

from ..io.strict import StrictModel

_F = {"allow_inf_nan": False}
# w_c <= 100 rad/s: the bound of the H gains (the 50 Hz controller's Nyquist rate is 157 rad/s;
# a faster loop is not a sampled-data design). w_o <= 300 rad/s: the ESO is discretised exactly,
# so it is stable at any w_o, but beyond about twice that Nyquist rate e^(-w_o h) < 0.003 at
# h = 0.02 s and the observer is a one-step finite difference of the measurement.
LOOPS = ("_vk", "1", "2", "3", "4")  # field suffixes, loop order of Table 1
_WC = {"gt": 0, "le": 100, **_F}
WO_MAX = 300.0
_WO = {"gt": 0, "le": WO_MAX, **_F}


class AdrcGains(StrictModel):
    """Linear ADRC bandwidths (see ``control.adrc``), rad/s."""

    # controller bandwidths w_c per loop (None: the scenario's controller.gains.H_vk .. H4)
    wc_vk: float | None = Field(None, **_WC)
    wc1: float | None = Field(None, **_WC)
    wc2: float | None = Field(None, **_WC)
    wc3: float | None = Field(None, **_WC)
    wc4: float | None = Field(None, **_WC)
    # observer bandwidths w_o per loop (None: wo_ratio * w_c of that loop)
    wo_vk: float | None = Field(None, **_WO)
    wo1: float | None = Field(None, **_WO)
    wo2: float | None = Field(None, **_WO)
    wo3: float | None = Field(None, **_WO)
    wo4: float | None = Field(None, **_WO)
    # w_o / w_c where w_o is not given: Gao's rule w_o = 3-5 w_c, its middle; >= 1 keeps each
    # observer at least as fast as the loop it serves, <= 20 is far beyond the rule
    wo_ratio: float = Field(4.0, ge=1, le=20, **_F)

    def tuning_start(self, scn, field: str):
        """The value an unset field takes in scenario scn (what a tuner starts it from): a w_c the
        H gain of its loop (``control.adrc.bandwidths``); None for a w_o, which stays
        wo_ratio * w_c."""
        if not field.startswith("wc"):
            return None
        from .adrc import bandwidths

        return bandwidths(scn)[0][LOOPS.index(field[2:])]

    @field_validator("wo_ratio")
    @classmethod
    def _derived_wo_bounded(cls, v, info):
        # an explicit w_c with the ratio's w_o: the bound of the w_o fields applies to it too
        # (wo_ratio is declared last, so every w_c and w_o is in info.data)
        for loop in LOOPS:
            wc, wo = info.data.get(f"wc{loop}"), info.data.get(f"wo{loop}")
            if wc is not None and wo is None and v * wc > WO_MAX:
                raise ValueError(f"wo_ratio * wc{loop} = {v * wc:g} rad/s exceeds the observer bound "
                                 f"{WO_MAX:g} rad/s; lower wo_ratio or give wo{loop}")
        return v
