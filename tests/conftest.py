import numpy as np
import pytest

from aardock.aircraft import aircraft_params, load_aircraft


@pytest.fixture(scope="session")
def ac():
    return aircraft_params(load_aircraft("learjet24"))


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
