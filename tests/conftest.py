import pytest

import trackride as tr


@pytest.fixture(scope="session")
def station():
    return tr.load_station("representative-mbt")
