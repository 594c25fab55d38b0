"""aardock.compiled: the options every kernel is compiled with."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from aardock.compiled import OPTIONS, kernel


def _ratio(a, b):
    return a / b


def test_a_zero_divisor_gives_ieee_inf_and_nan_not_an_exception():
    f = kernel(_ratio)
    assert f(1.0, 0.0) == math.inf and f(-1.0, 0.0) == -math.inf and math.isnan(f(0.0, 0.0))


def test_a_non_zero_divisor_gives_the_default_model_s_result_bit_for_bit():
    f, ref = kernel(_ratio), njit(cache=False)(_ratio)
    rng = np.random.default_rng(3)
    for a, b in rng.standard_normal((200, 2)) * 10.0 ** rng.integers(-300, 300, (200, 2)):
        assert f(a, b) == ref(a, b) or (math.isnan(f(a, b)) and math.isnan(ref(a, b)))
    assert OPTIONS["cache"] is True
