import numpy as np
import pytest

import frogtongue


@pytest.fixture(scope="session")
def plant():
    return frogtongue.Plant.preset()


@pytest.fixture(scope="session")
def paper_plant():
    """The 2001 model (no mouth, fixed hyoid): for balances that have no contact terms."""
    return frogtongue.Plant.preset("mallett-2001")


def bare_chain_dict(gravity: bool):
    """The 2001 model's chain with muscles, limits and the strike removed (a conservative system)."""
    d = frogtongue.Plant.preset("mallett-2001").to_dict()
    d["muscle"] = []
    d["limit"] = []
    d["strike"] = {"start_time_s": 0.0}
    d["initial"] = {"q_rad": [-0.2, 2.0, 0.3, -0.4], "u_rad_s": [-20.0, 60.0, -30.0, 45.0]}
    d["gravity"] = {"enabled": gravity, "vector_m_s2": [0.0, -9.81]}
    return d


@pytest.fixture()
def rng():
    return np.random.default_rng(20011)


# Hypothesis budgets (tests/test_properties_*.py): "ci" (the default; what CI runs, a few seconds
# per test) and "long" for local runs: FROGTONGUE_HYPOTHESIS_PROFILE=long python -m pytest tests/.
# No example database in CI (nothing written to the checkout); the long profile keeps one.
import os as _os

from hypothesis import HealthCheck as _HealthCheck, settings as _settings

_settings.register_profile("ci", max_examples=40, deadline=None, database=None, derandomize=False,
                           suppress_health_check=[_HealthCheck.too_slow, _HealthCheck.data_too_large])
_settings.register_profile("long", max_examples=2000, deadline=None,
                           suppress_health_check=[_HealthCheck.too_slow, _HealthCheck.data_too_large])
_settings.load_profile(_os.environ.get("FROGTONGUE_HYPOTHESIS_PROFILE", "ci"))
