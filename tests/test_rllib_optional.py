"""Without RLlib installed, ``forl_ma.integrations.rllib`` still imports and names the extra it needs."""

from __future__ import annotations

import pytest


def test_the_rllib_integration_imports_without_ray_and_names_the_extra():
    try:
        import ray.rllib  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("RLlib is installed here: tests/test_rllib.py runs instead")
    import forl_ma.integrations.rllib as rllib

    with pytest.raises(ModuleNotFoundError, match=r'pip install -e "\.\[rllib\]"'):
        rllib.forl_ppo_config  # noqa: B018
    assert "forl_ppo_config" in rllib.__all__
