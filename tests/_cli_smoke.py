"""The argv of a seconds-long `lorentz-gym train` run with a vec_env_wrapper list (for the wrapper tests)."""

from __future__ import annotations

from pathlib import Path

#: a tiny PPO: 128-step rollouts of 4 envs, one epoch, a 16-unit network, no DP demonstrations (the continuous
#: entry's ``imitation``; a test that wants them passes its own ``imitation=...`` after these)
TINY_PPO_HP = ("n_steps=128", "batch_size=256", "n_epochs=1", "policy_kwargs=dict(net_arch=[16])", "imitation=null")


def tiny_train_argv(out: Path, action_type: str, wrapper: str, extra_hp: tuple[str, ...] = ()) -> list[str]:
    """``train`` argv: PPO, seed 1, 1 024 steps, evaluations of 2 episodes, ``--hp vec_env_wrapper=WRAPPER``."""
    argv = ["train", "--algo", "ppo", "--action-type", action_type, "--seed", "1", "--out", str(out)]
    argv += ["--log-dir", str(out / "logs"), "--timesteps", "1024", "--n-envs", "4", "--eval-freq", "1024"]
    argv += ["--eval-episodes", "2", "--final-episodes", "2", "--no-progress-bar"]
    for hp in (*TINY_PPO_HP, *extra_hp):
        argv += ["--hp", hp]
    return argv + ["--hp", f"vec_env_wrapper={wrapper}"]
