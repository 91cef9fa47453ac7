"""benchmarks/training_throughput.py: the --variant configurations and the CLI's argument errors."""

from __future__ import annotations

import re

import pytest
from _benchmark_scripts import load_benchmark

pytest.importorskip("stable_baselines3")


def _script():
    return load_benchmark("training_throughput")


def test_variant_replaces_keys_of_the_shipped_entry():
    script = _script()
    shipped = script._configs()["shipped"]
    name, cfg = script.parse_variant('fast={"n_epochs": 3, "batch_size": 4096, "width": 16}', shipped)
    assert name == "fast"
    assert cfg["n_epochs"] == 3 and cfg["batch_size"] == 4096
    assert "width" not in cfg
    assert script._net(cfg["policy_kwargs"]) == "16-16"
    assert script._net(shipped["policy_kwargs"]) != "16-16"
    # everything not named is the shipped entry's
    for key in ("n_envs", "n_steps", "vec_env", "vec_env_wrapper"):
        assert cfg[key] == shipped[key]

    def without_nets(kwargs: str) -> str:
        return re.sub(r"(pi|vf)=\[[0-9, ]*\]", r"\1=[]", kwargs)

    assert without_nets(cfg["policy_kwargs"]) == without_nets(shipped["policy_kwargs"])
    assert "vf=[16, 16]" in cfg["policy_kwargs"]


def test_configurations_run_on_their_own_threads():
    script = _script()
    configs = script._configs()
    assert configs["shipped"]["torch_threads"] >= 1  # the entry's 2, capped at the usable cores
    assert configs["shipped-1-thread"]["torch_threads"] == 1
    assert configs["previous"].get("torch_threads", 1) == 1  # as the old trainer ran
    _, cfg = script.parse_variant('t1={"torch_threads": 1}', configs["shipped"])
    assert cfg["torch_threads"] == 1


def test_discrete_variant_starts_from_the_shipped_discrete_entry():
    script = _script()
    configs = script._configs()
    text = 'dfast={"action_type": "discrete", "n_envs": 1024, "n_epochs": 4, "width": 32}'
    name, cfg = script.parse_variant(text, configs["shipped"], configs["shipped-discrete"])
    assert name == "dfast" and cfg["action_type"] == "discrete"
    assert cfg["n_envs"] == 1024 and cfg["n_epochs"] == 4 and script._net(cfg["policy_kwargs"]) == "32-32"
    for key in ("batch_size", "n_steps", "vec_env_wrapper"):
        assert cfg[key] == configs["shipped-discrete"][key]
    assert cfg["vec_env_wrapper"] != configs["shipped"]["vec_env_wrapper"]  # not the continuous entry's


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("fast", "NAME=JSON"),
        ("fast={n_epochs: 4}", "must be a JSON object"),
        ("fast=[4]", "must be a JSON object"),
        ('fast={"gamma": 0.9}', "unknown key(s) ['gamma']"),
        ('fast={"width": 0}', "width must be an integer in [1, 1024]"),
        ('fast={"width": 32, "policy_kwargs": "dict(net_arch=[128, 128])"}', "width needs a policy_kwargs"),
        ('fast={"action_type": "multi"}', "action_type must be 'continuous' or 'discrete'"),
        ('fast={"torch_threads": 0}', "--variant fast: torch_threads must be in [1, 256], got 0"),
        ('fast={"torch_threads": null}', "--variant fast: torch_threads must be an integer in [1, 256]"),
    ],
)
def test_bad_variant_is_a_value_error(text, message):
    script = _script()
    configs = script._configs()
    with pytest.raises(ValueError) as err:
        script.parse_variant(text, configs["shipped"], configs["shipped-discrete"])
    assert message in str(err.value)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--variant", "shipped={}"], "the name is taken"),
        (["--variant", "x={"], "must be a JSON object"),
        (["--torch-threads", "0"], "--torch-threads must be in [1, 256]"),
        (["--steps", "100"], "--steps >= 16384"),
    ],
)
def test_cli_errors_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    assert _script().main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not (tmp_path / "out").exists()  # nothing written before the arguments are checked


@pytest.mark.usefixtures("module_dp_cache")
def test_a_configuration_with_demonstrations_is_timed_with_its_warm_start_apart():
    """The shipped continuous entry's ``imitation`` trains as the trainer does (warm start timed apart, the cloning
    inside ``learn``); a configuration without one, or with ``"imitation": null``, has no warm start."""
    script = _script()
    configs = script._configs()
    assert configs["shipped"]["imitation"] is not None and configs["previous"].get("imitation") is None
    small = '{"imitation": {"aux_fraction": 0.8, "n_targets": 4, "steps": 8}, "n_envs": 64, "torch_threads": 1}'
    _, demos = script.parse_variant(f"demos={small}", configs["shipped"])
    _, plain = script.parse_variant('plain={"imitation": null, "n_envs": 64, "torch_threads": 1}', configs["shipped"])
    sps, _, _, _, warm_s = script.measure(demos, 16_384)
    assert sps > 0 and warm_s > 0
    sps, _, _, _, warm_s = script.measure(plain, 16_384)
    assert sps > 0 and warm_s == 0.0
