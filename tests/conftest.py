import pytest

from swse_opt import load_params


@pytest.fixture(scope="session")
def params():
    return load_params("paper-1p5mw")


@pytest.fixture(scope="session")
def params60():
    return load_params("paper-1p5mw-ael60")
