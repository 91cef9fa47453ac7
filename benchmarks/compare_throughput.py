"""Env-steps per second of this checkout's envs side by side with another commit's, in one run.

Usage::

    python benchmarks/compare_throughput.py --baseline REF [--repeats 7] [--block-s 0.5] [--out FILE]

The baseline's ``lorentz_gym/`` is exported with ``git archive REF`` into a temporary folder;
one worker process per tree imports its own ``lorentz_gym`` (PYTHONPATH) and runs timed
blocks on request, so the two are measured alternately (A, B, A, B, ...) on the same
machine under the same load, after the same warm-up (numba compiles excluded), each block timed
in CPU seconds of its worker process (``time.process_time``), so that the time a loaded machine's
scheduler keeps a worker waiting does not count (cache and memory-bandwidth contention still do;
the note gives the load average). Cases: the
single env through ``gym.make`` with each compute path, and the native vector env at
N = 4096 with each compute path. The old spellings of the compute paths ("python",
"numpy") are used for commits before they were renamed. The table gives medians and the
ratio new / baseline.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: name -> (kind, backend (new name), backend (old name), num_envs)
CASES = {
    "single, reference": ("single", "reference", "python", 1),
    "single, numba": ("single", "numba", "numba", 1),
    "vector N=4096, reference": ("vector", "reference", "numpy", 4096),
    "vector N=4096, numba": ("vector", "numba", "numba", 4096),
}

WORKER = r"""
import json, sys, time, warnings
import numpy as np, gymnasium as gym
warnings.simplefilter("ignore")
import lorentz_gym
import os
NEW = os.path.exists(os.path.join(os.path.dirname(lorentz_gym.__file__), "backends.py"))  # the renamed vocabulary
cases = json.loads(sys.argv[1])
steppers = {}
for name, (kind, new, old, n) in cases.items():
    backend = new if NEW else old
    if kind == "single":
        env = gym.make("LorentzPendulum-v0", backend=backend)
        env.reset(seed=0)
        a = np.array([0.3], dtype=np.float32)
        def step(env=env, a=a):
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()
        per = 1
    else:
        env = gym.make_vec("LorentzPendulum-v0", num_envs=n, backend=backend)
        env.reset(seed=0)
        a = np.random.default_rng(0).uniform(-1, 1, (n, 1)).astype(np.float32)
        def step(env=env, a=a):
            env.step(a)
        per = n
    for _ in range(200 if kind == "single" else 20):  # warm-up: compilation, caches
        step()
    steppers[name] = (step, per)
print("ready", flush=True)
for line in sys.stdin:
    name, seconds = line.rsplit(" ", 1)
    step, per = steppers[name]
    calls, t0 = 0, time.process_time()
    while time.process_time() - t0 < float(seconds):
        for _ in range(50 if per == 1 else 2):
            step()
        calls += 50 if per == 1 else 2
    print(calls * per / (time.process_time() - t0), flush=True)
"""


def _export(ref: str, dest: Path) -> None:
    archive = dest / "tree.tar"
    with archive.open("wb") as fh:
        subprocess.run(["git", "-C", str(ROOT), "archive", ref, "lorentz_gym"], check=True, stdout=fh)
    with tarfile.open(archive) as tar:
        tar.extractall(dest, filter="data")


def _worker(tree: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    proc = subprocess.Popen(
        [sys.executable, "-c", WORKER, json.dumps(CASES)],
        cwd=str(tree),
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    line = proc.stdout.readline().strip()
    if line != "ready":
        raise RuntimeError(f"worker for {tree} failed to start (got {line!r})")
    return proc


def _ask(proc: subprocess.Popen, name: str, seconds: float) -> float:
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write(f"{name} {seconds}\n")
    proc.stdin.flush()
    return float(proc.stdout.readline())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--baseline", required=True, help="git ref of the baseline (e.g. the commit before a change)")
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--block-s", type=float, default=0.5, help="seconds per timed block")
    p.add_argument("--out", type=Path, default=None, help="also write the markdown table here")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    with tempfile.TemporaryDirectory() as tmp:
        base_tree = Path(tmp)
        _export(args.baseline, base_tree)
        new = _worker(ROOT)
        old = _worker(base_tree)
        rates: dict[str, dict[str, list[float]]] = {name: {"new": [], "old": []} for name in CASES}
        for _ in range(args.repeats):
            for name in CASES:
                rates[name]["old"].append(_ask(old, name, args.block_s))
                rates[name]["new"].append(_ask(new, name, args.block_s))
        for proc in (new, old):
            proc.stdin.close()  # type: ignore[union-attr]
            proc.wait()
    lines = [
        f"Side by side, `python benchmarks/compare_throughput.py --baseline {args.baseline} --repeats {args.repeats}`"
        f" (this tree at {head.stdout.strip()}{' + changes' if _dirty() else ''}; load {os.getloadavg()[0]:.2f}):",
        "",
        "| case | baseline steps per CPU s | this tree steps per CPU s | ratio (median of per-round ratios) |",
        "|---|---|---|---|",
    ]
    for name, r in rates.items():
        ratios = [a / b for a, b in zip(r["new"], r["old"], strict=True)]
        lines.append(
            f"| {name} | {statistics.median(r['old']):,.0f} | {statistics.median(r['new']):,.0f} | "
            f"{statistics.median(ratios):.3f} (range {min(ratios):.2f}-{max(ratios):.2f}) |"
        )
    text = "\n".join(lines)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")
    return 0


def _dirty() -> bool:
    out = subprocess.run(
        ["git", "-C", str(ROOT), "status", "--porcelain", "lorentz_gym"], capture_output=True, text=True
    )
    return bool(out.stdout.strip())


if __name__ == "__main__":
    sys.exit(main())
