import pytest
from stable_baselines3 import DQN, PPO

from smembed.agents.registry import ALGOS, algorithm_name, resolve_algorithm


def test_known_names_resolve():
    assert resolve_algorithm("ppo") is PPO
    assert resolve_algorithm("DQN") is DQN
    assert resolve_algorithm("stable_baselines3:PPO") is PPO
    assert algorithm_name(PPO) == "ppo"


def test_a_plugin_named_like_a_known_class_keeps_its_path():
    # Its module only starts with "stable_baselines3": it is not SB3's PPO (train.py would
    # otherwise load ppo.yml for it, and a plug-in "LSPI" would be run as ours).
    plugin = type("PPO", (), {"__module__": "stable_baselines3_plugins.algo"})
    assert algorithm_name(plugin) == "stable_baselines3_plugins.algo:PPO"
    lspi_like = type("LSPI", (), {"__module__": "smembed.agents.lspi_v2"})
    assert algorithm_name(lspi_like) == "smembed.agents.lspi_v2:LSPI"


def test_sb3_contrib_names_resolve():
    pytest.importorskip("sb3_contrib")
    from sb3_contrib import QRDQN

    assert resolve_algorithm("qrdqn") is QRDQN


def test_unknown_name_lists_close_matches():
    with pytest.raises(ValueError, match=r"got 'ppp'\. Did you mean 'ppo'"):
        resolve_algorithm("ppp")
    with pytest.raises(ValueError, match="algo must be one of"):
        resolve_algorithm("zzzzzz")


@pytest.mark.parametrize(
    ("name", "exc", "match"),
    [
        ("no_such_module_xyz:Algo", ImportError, "cannot import module 'no_such_module_xyz'"),
        ("stable_baselines3:Nope", ValueError, "has no class 'Nope'"),
        ("collections:OrderedDict", ValueError, "lacks learn, predict, save"),
        (":Algo", ValueError, "must look like 'package.module:ClassName'"),
        ("", ValueError, "non-empty string"),
    ],
)
def test_bad_paths(name, exc, match):
    with pytest.raises(exc, match=match):
        resolve_algorithm(name)


def test_registry_names_are_lowercase():
    assert all(k == k.lower() for k in ALGOS)
