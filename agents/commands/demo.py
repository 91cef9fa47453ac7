"""``lorentz-gym demo``: one episode of the paper's manoeuvre, printed and saved as a frame."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

HELP = "run one episode from the paper's start (pi, 0.0015 rad/s) toward 5pi/3 and save a rendered frame"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="out/demo", help="folder for the rendered frame (default: out/demo)")
    p.add_argument("--steps", type=int, default=400, help="control steps (default 400)")


def run(args: argparse.Namespace) -> int:
    import gymnasium as gym
    import numpy as np

    import lorentz_gym  # noqa: F401  (registers the env)
    from lorentz_gym.physics import energy

    env = gym.make("LorentzPendulum-v0", action_type="discrete", render_mode="rgb_array", max_episode_steps=args.steps)
    levels = list(env.unwrapped.config.alpha_levels)
    target = 5 * math.pi / 3
    _, info = env.reset(seed=0, options={"theta": math.pi, "theta_dot": 0.0015, "target": target})
    R = env.unwrapped.config.R
    # the paper's rule (section 5.4): alpha = 3 until the alpha=3 energy curve meets the
    # alpha=-1 separatrix through (5pi/3, 0), then alpha = -1
    j3 = energy(math.pi, 0.0015, 3.0, R)
    jm1 = energy(target, 0.0, -1.0, R)
    theta1 = 2 * math.pi - math.acos(1 - (j3 - jm1) / (4 * R))
    print(f"paper's manoeuvre: alpha=3 until theta1 = {theta1 / math.pi:.4f} pi, then alpha=-1")
    alpha_idx = levels.index(3.0)
    for k in range(args.steps):
        if alpha_idx == levels.index(3.0) and info["theta"] >= theta1 - 0.5 * info["theta_dot"] * env.unwrapped.dt:
            alpha_idx = levels.index(-1.0)
            print(f"  switch to alpha=-1 at t = {info['time']:.0f} s, theta = {info['theta'] / math.pi:.4f} pi")
        _, _, term, trunc, info = env.step(alpha_idx)
        if k % 50 == 0 or term or trunc:
            print(
                f"  t={info['time']:7.0f} s  theta={info['theta'] / math.pi:.4f} pi  "
                f"rate={info['theta_dot']:+.2e} rad/s  alpha={info['alpha']:+.0f}  d={info['distance']:.3f}"
            )
        if term or trunc:
            break
    frame = env.render()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from lorentz_gym.render import import_pyplot

    plt = import_pyplot()
    path = out / "demo_frame.png"
    plt.imsave(path, np.asarray(frame))
    print(f"wrote {path}")
    env.close()
    return 0
