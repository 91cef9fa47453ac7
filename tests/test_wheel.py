"""The built wheel, installed outside the checkout, works: every subpackage, the suites, the shipped agents.

Fast path (about a minute): ``pip wheel --no-deps --no-build-isolation`` of a copy of the sources, a
fresh venv (``--without-pip``) into which the wheel alone is installed with ``--no-deps``, and a
``.pth`` line that lends it the running environment's site-packages (numpy, gymnasium, torch, SB3;
nothing is reinstalled; the running env's editable install is not activated by a plain path line).
Everything then runs from a temp working directory with an audit hook that fails on any file opened
inside the source checkout (outside its ``.venv``).

Reduced benchmark: ``lorentz-gym benchmark --quick --no-optimal --policies energy-switching ppo
--no-figures`` (the quick suite by name, both action types, both quick variants, the shipped PPO
agents); the optimal policy's 32 dynamic programs (~2.5 min on 2 cores) are left out, and the DP is
exercised in the installed package by ``lorentz-gym evaluate --policy optimal`` on the paper's case
(one solve, written to and read back from a fresh cache).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import textwrap
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.wheel

GUARD = textwrap.dedent(
    """
    import sys
    ROOT, VENV = sys.argv[1], sys.argv[2]
    bad = []
    def hook(event, args):
        if event == "open" and isinstance(args[0], str):
            p = args[0]
            if (p == ROOT or p.startswith(ROOT + "/")) and not p.startswith(VENV):
                bad.append(p)
                raise RuntimeError(f"installed code opened a file of the source checkout: {p}")
    sys.addaudithook(hook)
    what = sys.argv[3]
    if what == "cli":
        from agents.cli import console
        rc = console(sys.argv[4:])
    else:
        exec(compile(open(what).read(), what, "exec"))
        rc = 0
    assert not bad, bad
    sys.exit(rc)
    """
)

MAKE_POLICIES = textwrap.dedent(
    """
    import importlib.resources, json
    import gymnasium as gym
    import numpy as np
    import agents, lorentz_gym
    from agents import make_policy
    trained = importlib.resources.files("agents") / "trained"
    manifests = sorted((p for p in trained.iterdir() if p.name.endswith(".manifest.json")), key=lambda p: p.name)
    assert manifests, "no shipped agents"
    done = []
    for m in manifests:
        man = json.loads(m.read_text())
        env = gym.make(man.get("env_id", "LorentzPendulum-v0"), **man.get("env_kwargs", {}))
        policy = make_policy(man["algo"], env)
        obs, _ = env.reset(seed=0)
        action, _ = policy.predict(obs, deterministic=True)
        space = env.action_space
        assert space.contains(np.asarray(action, dtype=space.dtype).reshape(space.shape)), action
        done.append(m.name)
    print("MADE", json.dumps(done))
    """
)


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 300) -> subprocess.CompletedProcess:
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"{cmd}\nstdout:\n{p.stdout[-3000:]}\nstderr:\n{p.stderr[-3000:]}"
    return p


def _packages(root: Path, top: str) -> set[str]:
    return {str(p.parent.relative_to(root)).replace(os.sep, ".") for p in (root / top).rglob("__init__.py")}


def test_wheel_installs_and_runs_outside_the_checkout(tmp_path):
    # -- build the wheel from a copy of the sources (keeps build/ and *.egg-info out of the checkout)
    src = tmp_path / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("lorentz_gym", "agents"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    dist = tmp_path / "dist"
    base_env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-q",
            "-w",
            dist,
            src,
        ],
        tmp_path,
        base_env,
    )
    (wheel,) = dist.glob("lorentz_gym-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    # every subpackage of the checkout, and the data the installed code reads
    for pkg in _packages(ROOT, "agents") | _packages(ROOT, "lorentz_gym"):
        assert pkg.replace(".", "/") + "/__init__.py" in names, f"{pkg} missing from the wheel"
    for data in ("agents/scenarios_data/standard.json", "agents/scenarios_data/quick.json"):
        assert data in names
    shipped = sorted(p.name for p in (ROOT / "agents" / "trained").iterdir() if p.is_file())
    assert shipped and all(f"agents/trained/{n}" in names for n in shipped)
    assert any(n.startswith("agents/hyperparams/") and n.endswith(".yml") for n in names)
    assert not any(n.startswith(("tests/", "benchmarks/")) for n in names)

    # -- a fresh venv outside the checkout, the wheel alone installed into it
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], tmp_path, base_env)
    vpy = venv / "bin" / "python"
    _run(
        [sys.executable, "-m", "pip", "--python", vpy, "install", "--no-deps", "--no-index", "-q", wheel],
        tmp_path,
        base_env,
    )
    site = Path(
        _run(
            [vpy, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path, base_env
        ).stdout.strip()
    )
    (site / "_lend_running_env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    work = tmp_path / "work"
    work.mkdir()
    env = {**base_env, "LORENTZ_GYM_CACHE": str(tmp_path / "cache"), "MPLBACKEND": "Agg", "PYTHONNOUSERSITE": "1"}
    guard = tmp_path / "guard.py"
    guard.write_text(GUARD)
    venv_of_checkout = str(Path(sys.prefix).resolve())

    def cli(*argv: str, timeout: float = 300) -> subprocess.CompletedProcess:
        return _run([vpy, guard, str(ROOT), venv_of_checkout, "cli", *argv], work, env, timeout)

    where = _run([vpy, "-c", "import agents, lorentz_gym; print(agents.__file__, lorentz_gym.__file__)"], work, env)
    assert all(Path(p).is_relative_to(venv) for p in where.stdout.split()), where.stdout
    # the console script itself
    p = _run([venv / "bin" / "lorentz-gym", "scenarios", "--check", "quick"], work, env)
    assert "16 valid scenarios" in p.stdout

    p = cli(
        "benchmark", "--quick", "--no-optimal", "--policies", "energy-switching", "ppo",
        "--no-figures", "--no-progress", "--jobs", "1", "--out-dir", "bench",
    )  # fmt: skip
    summary = json.loads((work / "bench" / "control.json").read_text())
    assert summary["scenarios"] == "agents/scenarios_data/quick.json" and summary["episodes_per_run"] == 16
    assert set(summary["runs"]) == {f"{n}/{a}" for n in ("energy-switching", "ppo") for a in ("continuous", "discrete")}
    assert not summary["unavailable"]

    paper = work / "paper.json"
    paper.write_text(json.dumps({"scenarios": [{"name": "paper", "theta": 3.141592653589793, "theta_dot": 0.0015,
                                                "target": 5.235987755982989}]}))  # fmt: skip
    cli("evaluate", "--policy", "optimal", "--scenarios", str(paper), "--out", "opt.json", "--no-progress")
    doc = json.loads((work / "opt.json").read_text())
    assert doc["episodes"][0]["success"] and doc["episodes"][0]["optimal_time_s"] > 0
    assert list((tmp_path / "cache" / "dp").glob("*.npz"))
    cli("evaluate", "--policy", "ppo", "--action-type", "discrete", "--scenarios", "quick", "--no-optimal",
        "--out", "ppo.json", "--no-progress")  # fmt: skip
    assert json.loads((work / "ppo.json").read_text())["summary"]["episodes"] == 16

    cli("reproduce", "--out", "rep")
    assert json.loads((work / "rep" / "report.json").read_text())["table1_all_agree"]

    script = tmp_path / "make_policies.py"
    script.write_text(MAKE_POLICIES)
    p = _run([vpy, guard, str(ROOT), venv_of_checkout, str(script)], work, env)
    made = json.loads(p.stdout.split("MADE", 1)[1])
    assert made == sorted(p.name for p in (ROOT / "agents" / "trained").glob("*.manifest.json"))
