"""Hyperparameter tuning and seed sweeps on Optuna: ``lorentz-gym tune`` and ``lorentz-gym sweep``.

Every worker, on any machine, runs the same command against one study in one storage; Optuna
hands out the trials. Nothing here schedules.

* Storage: ``--storage URL``. Default: the SQLite file ``runs/tune/<study>.db``
  (``sqlite:///runs/tune/<study>.db``), so it works with nothing running. Any SQLAlchemy URL
  works (``postgresql://user:pw@host/db``, ``mysql+pymysql://...``) for many machines; SQLite and
  RDB storages get a heartbeat (``--heartbeat`` s): a worker killed mid-trial (SIGKILL) stops
  beating, its trial is marked FAIL after the grace period (2 heartbeats) by the next worker that
  asks for a trial, and Optuna's retry callback re-queues its parameters once, so the study
  still reaches ``--trials`` finished trials.
* Sampler: TPE (seeded with ``--seed`` mixed with the worker's host and process id, so that
  workers running the same command sample different trials); pruner: median (``MedianPruner``: 2 startup trials, no
  pruning before the second periodic evaluation) on the periodic evaluations.
* Objective: the success rate (captured and held, :func:`agents.evaluate.capture_step`) of the
  trial's model after training, on held-out episodes that neither training, model selection nor
  the trainer's own final evaluation use (seed :data:`TUNE_EVAL_SEED` + i); ties are broken by the
  median capture time (objective = success − median capture time / 10⁷ s, maximized).
* ``--trials N``: the number of finished (complete or pruned) trials the study should reach,
  shared by every worker; a worker stops when the study has them (with W workers racing, at most
  W − 1 extra trials can start at the very end).
* ``lorentz-gym sweep``: the recipe over seeds, one trial per seed (``seed`` its only parameter).
  A sweep evaluates, it does not search: each periodic checkpoint is scored on the learning-curve
  draw (:data:`agents.learned_eval.CURVE_EVAL_SEED` + i) and the points are kept in the trial
  (user attribute ``curve``), so ``benchmarks/learning.py --from-study NAME --storage URL`` builds
  the learning-curve report from a sweep spread over any number of machines (:func:`sweep_runs`).
* ``--export FILE``: the best trial as a Zoo-format YAML entry (the algorithm's shipped entry with
  the trial's values), which ``lorentz-gym train --hyperparams FILE`` reads unchanged.

Optuna is imported only here (install the ``tune`` extra).
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import socket
import sys
import warnings
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.checks import require_integers
from agents.learned import check_algo_action_type
from agents.learned_hparams import ENV_IDS, load_hyperparams, parse_override

__all__ = [
    "TUNE_EVAL_SEED",
    "default_storage",
    "export_best",
    "open_study",
    "run_sweep",
    "run_tune",
    "sweep_runs",
]

#: first episode seed of the tuning objective's held-out episodes
TUNE_EVAL_SEED = 30_000_000
TUNE_DIR = Path("runs") / "tune"


def default_storage(study: str) -> str:
    """``sqlite:///runs/tune/<study>.db`` (the folder is created)."""
    TUNE_DIR.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{TUNE_DIR / (study + '.db')}"


def _storage(url: str, heartbeat: int | None) -> Any:
    import optuna

    if not isinstance(url, str) or "://" not in url:
        raise ValueError(f"--storage must be a URL like sqlite:///path.db or postgresql://host/db, got {url!r}")
    if url.startswith("grpc://"):
        from optuna.storages import GrpcStorageProxy

        host, _, port = url[len("grpc://") :].partition(":")
        return GrpcStorageProxy(host=host, port=int(port or 13000))
    kwargs: dict[str, Any] = {}
    # the heartbeat and its retry callback are Optuna features marked experimental, chosen on purpose
    # (agents/README.md, "Tuning and seed sweeps"): their ExperimentalWarning is silenced here only
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if heartbeat:
            retry_cls = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None)
            if retry_cls is not None:
                kwargs = {"heartbeat_interval": heartbeat, "heartbeat_stale_trial_callback": retry_cls(max_retry=1)}
            else:  # optuna < 5
                kwargs = {
                    "heartbeat_interval": heartbeat,
                    "failed_trial_callback": optuna.storages.RetryFailedTrialCallback(1),
                }
            kwargs["grace_period"] = 2 * heartbeat
        try:
            return optuna.storages.RDBStorage(
                url, engine_kwargs={"connect_args": {"timeout": 60}} if url.startswith("sqlite") else None, **kwargs
            )
        except Exception as exc:  # noqa: BLE001 - SQLAlchemy's many errors for a bad URL
            raise ValueError(f"--storage {url!r}: cannot open it ({type(exc).__name__}: {exc})") from exc


def open_study(study: str, storage: str | None, seed: int, heartbeat: int | None = 10) -> Any:
    """Create or load the study (maximize; TPE seeded with ``seed``; median pruner)."""
    import optuna

    url = storage or default_storage(study)
    # every worker runs the same command, so --seed alone would make them sample the same trials:
    # mix in the host and the process id (parallel TPE is not bit-reproducible in any case)
    worker = zlib.crc32(f"{seed}:{socket.gethostname()}:{os.getpid()}".encode())
    sampler = optuna.samplers.TPESampler(seed=worker, n_startup_trials=5)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=1)
    return optuna.create_study(
        study_name=study,
        storage=_storage(url, heartbeat),
        sampler=sampler,
        pruner=pruner,
        direction="maximize",
        load_if_exists=True,
    )


def _finished(study: Any) -> int:
    import optuna

    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    return len(study.get_trials(deepcopy=False, states=states))


def _as_override(key: str, value: Any) -> str:
    """``KEY=VALUE`` that :func:`agents.learned_hparams.parse_override` (YAML) reads back as ``value``."""
    text = json.dumps(value)
    if isinstance(value, float) and "e" in text and "." not in text:
        text = text.replace("e", ".0e", 1)  # YAML 1.1 reads 1e-08 as a string, 1.0e-08 as a float
    return f"{key}={text}"


def _objective(
    algo: str,
    action_type: str,
    timesteps: int,
    eval_freq: int,
    eval_episodes: int,
    fixed: dict[str, Any] | None,
    extra: dict[str, Any],
    hyperparams: str | None,
    seeds_per_trial: int = 1,
) -> Any:
    import optuna

    from agents.hyperparams.search_spaces import suggest
    from agents.learned_eval import CURVE_EVAL_SEED, evaluate_policy_success
    from agents.train import train

    # tuning scores on its own held-out draw; a sweep (fixed parameters) is an evaluation, not a
    # search, so it scores on the learning-curve draw and benchmarks/learning.py reads its points
    eval_seed = TUNE_EVAL_SEED if fixed is None else CURVE_EVAL_SEED

    def objective(trial: Any) -> float:
        if fixed is None:
            params = suggest(algo, trial, action_type)
            seeds = list(range(seeds_per_trial))  # the same training seeds for every trial
        else:
            params = dict(fixed)
            seeds = [int(trial.suggest_int("seed", 0, 1_000_000))]
        params.update(extra)  # --hp: fixed overrides on top of the search space
        trial.set_user_attr("hyperparams", params)
        run_dir = TUNE_DIR / "trials" / f"{trial.study.study_name}-{trial.number}"
        step = {"i": 0}
        last: dict[str, float] = {}

        points: list[dict[str, Any]] = []

        def on_eval(row: dict[str, Any], predict: Callable[[np.ndarray], np.ndarray]) -> None:
            ev = evaluate_policy_success(predict, {"action_type": action_type}, eval_episodes, eval_seed)
            cap = ev["median_capture_time_s"]
            value = ev["success_rate"] - (0.0 if math.isnan(cap) else cap / 1e7)
            last.update(value=value, success=ev["success_rate"], capture=cap, timesteps=row["timesteps"])
            if fixed is not None:  # a sweep: the learning-curve point, as benchmarks/learning.py records it
                points.append(
                    {
                        "timesteps": row["timesteps"],
                        "train_wall_time_s": row["train_wall_time_s"],
                        "success_rate": ev["success_rate"],
                        "capture_time_s": [None if math.isnan(c) else c for c in ev["capture_time_s"]],
                        "model_selection_success_rate": row["success_rate"],
                    }
                )
            trial.report(value, step["i"])
            step["i"] += 1
            if fixed is None and trial.should_prune():
                raise optuna.TrialPruned(f"pruned at {row['timesteps']} steps (value {value:.3f})")

        verb = "sweep" if fixed is not None else "tune"
        per_seed: list[dict[str, float]] = []
        for seed in seeds:
            # seed after seed; the pruner sees one sequence of reports (step i continues), the same
            # sequence for every trial of the study, so trials are compared seed by seed
            manifest = train(
                action_type,
                timesteps=timesteps,
                seed=seed,
                out_dir=run_dir if len(seeds) == 1 else run_dir / f"s{seed}",
                log_dir=(run_dir if len(seeds) == 1 else run_dir / f"s{seed}") / "logs",
                eval_freq=eval_freq,
                n_final_episodes=20 if fixed is None else 200,  # a sweep seed may be shipped: the full final eval
                hyperparams_path=hyperparams,
                overrides=[_as_override(k, v) for k, v in params.items()],
                progress_bar=False,
                command=f"lorentz-gym {verb} (study {trial.study.study_name}, trial {trial.number}, seed {seed})",
                verbose=False,
                algo=algo,
                on_eval=on_eval,
                torch_threads=1,  # trials often run side by side (--jobs), one thread each
            )
            per_seed.append(dict(last))
        if fixed is not None:
            trial.set_user_attr(
                "curve",
                {
                    "curve_eval": {"seed": eval_seed, "n_episodes": eval_episodes},
                    "points": points,
                    "selected_timesteps": manifest["best_checkpoint"]["timesteps"],
                    "timesteps_trained": manifest["timesteps_trained"],
                    "train_wall_time_s": manifest["train_wall_time_s"],
                    "steps_per_second": manifest["steps_per_second"],
                    "n_envs": manifest["n_envs"],
                    "hyperparams": manifest["hyperparams"],
                    "trainer_final_eval": manifest["final_eval"],
                    "machine": manifest["machine"],
                },
            )
        captures = [r["capture"] for r in per_seed if not math.isnan(r["capture"])]
        trial.set_user_attr("seeds", seeds)
        trial.set_user_attr("seed_success_rates", [r["success"] for r in per_seed])
        trial.set_user_attr("seed_values", [r["value"] for r in per_seed])
        trial.set_user_attr("success_rate", float(np.mean([r["success"] for r in per_seed])))
        trial.set_user_attr("median_capture_time_s", float(np.mean(captures)) if captures else None)
        trial.set_user_attr("timesteps", manifest["timesteps_trained"])
        trial.set_user_attr("train_wall_time_s", manifest["train_wall_time_s"])
        # the objective: the mean over the trial's seeds of the last evaluation's value
        return float(np.mean([r["value"] for r in per_seed]))

    return objective


def _worker(
    study_name: str,
    storage: str | None,
    seed: int,
    algo: str,
    action_type: str,
    n_trials: int,
    timesteps: int,
    eval_freq: int,
    eval_episodes: int,
    heartbeat: int | None,
    fixed: dict[str, Any] | None,
    extra: dict[str, Any],
    hyperparams: str | None,
    seeds_per_trial: int = 1,
) -> None:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = open_study(study_name, storage, seed, heartbeat)
    objective = _objective(
        algo, action_type, timesteps, eval_freq, eval_episodes, fixed, extra, hyperparams, seeds_per_trial
    )
    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    stop = optuna.study.MaxTrialsCallback(n_trials, states=states)
    while _finished(study) < n_trials:
        study.optimize(objective, n_trials=1, callbacks=[stop], catch=())


def run_tune(
    algo: str,
    action_type: str,
    n_trials: int,
    timesteps: int,
    study: str | None = None,
    storage: str | None = None,
    seed: int = 0,
    jobs: int = 1,
    eval_freq: int | None = None,
    eval_episodes: int = 50,
    heartbeat: int | None = 10,
    overrides: Sequence[str] = (),
    hyperparams: str | None = None,
    enqueue: Sequence[dict[str, Any]] = (),
    seeds_per_trial: int = 1,
) -> Any:
    """Run ``jobs`` local workers on the study until it has ``n_trials`` finished trials; returns the study.

    ``enqueue``: trials' parameters (search-space names) to run first, once per study (e.g. a
    known-good recipe for TPE to start from; Optuna's ``enqueue_trial``, skipped if already there).
    ``seeds_per_trial``: each trial trains seeds 0 .. K-1 one after the other and its value is the
    mean of their last evaluations (a one-seed objective picks lucky configurations).
    """
    check_algo_action_type(algo, action_type)
    counts = [("--trials", n_trials), ("--timesteps", timesteps), ("--jobs", jobs)]
    require_integers([*counts, ("--seeds-per-trial", seeds_per_trial)], none_ok=False)
    study = study or f"{algo}-{action_type}"
    eval_freq = eval_freq or max(timesteps // 4, 1)
    extra = dict(parse_override(o) for o in overrides)
    load_hyperparams(algo, action_type, hyperparams)  # a bad file fails before any work
    args = (study, storage, seed, algo, action_type, n_trials, timesteps, eval_freq, eval_episodes, heartbeat, None)
    args += (extra, hyperparams, seeds_per_trial)
    opened = open_study(study, storage, seed, heartbeat)  # validates the storage before any work
    opened.set_user_attr("seeds_per_trial", seeds_per_trial)
    if hyperparams is not None:
        opened.set_user_attr("hyperparams_file", str(hyperparams))
    for params in enqueue:
        if not isinstance(params, dict):
            raise ValueError(f"--enqueue must be a JSON object of search-space parameters, got {params!r}")
        opened.enqueue_trial(params, skip_if_exists=True)
    _run_workers(args, jobs)
    return opened


def _run_workers(args: tuple, jobs: int) -> None:
    if jobs == 1:
        _worker(*args)
        return
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_worker, args=args) for _ in range(jobs)]
    for p in procs:
        p.start()
    for p in procs:
        p.join()


def run_sweep(
    algo: str,
    action_type: str,
    seeds: Sequence[int],
    timesteps: int | None = None,
    study: str | None = None,
    storage: str | None = None,
    jobs: int = 1,
    eval_freq: int = 100_000,
    eval_episodes: int = 100,
    hyperparams: str | None = None,
    heartbeat: int | None = 10,
    overrides: Sequence[str] = (),
) -> Any:
    """The algorithm's YAML recipe over ``seeds``, one trial per seed (enqueued once) in the study."""
    import optuna

    check_algo_action_type(algo, action_type)
    # before the study is opened (timesteps None: the YAML's budget; 0 was taken for that before)
    counts = [("--timesteps", timesteps), ("--jobs", jobs), ("--eval-freq", eval_freq)]
    require_integers([*counts, ("--eval-episodes", eval_episodes)])
    if not seeds:
        raise ValueError("--seeds must name at least one seed")
    raw = load_hyperparams(algo, action_type, hyperparams)
    total = int(timesteps or float(raw["n_timesteps"]))
    extra = dict(parse_override(o) for o in overrides)
    study_name = study or f"sweep-{algo}-{action_type}"
    s = open_study(study_name, storage, 0, heartbeat)
    meta = {"algo": algo, "action_type": action_type, "overrides": list(overrides), "eval_freq": eval_freq}
    meta.update(timesteps=total, eval_episodes=eval_episodes, hyperparams=hyperparams)
    s.set_user_attr("sweep", meta)
    if hyperparams is not None:
        s.set_user_attr("hyperparams_file", str(hyperparams))
    finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    done = {t.params.get("seed") for t in s.get_trials(deepcopy=False, states=finished)}
    for seed in seeds:
        if seed not in done:
            s.enqueue_trial({"seed": int(seed)}, skip_if_exists=True)
    n = len(done | {int(x) for x in seeds})
    args = (study_name, storage, 0, algo, action_type, n, total, eval_freq, eval_episodes, heartbeat, {}, extra)
    _run_workers((*args, hyperparams), jobs)
    return optuna.load_study(study_name=study_name, storage=s._storage)


def sweep_runs(study_name: str, storage: str | None = None) -> list[dict[str, Any]]:
    """The complete trials of a sweep study as learning-curve runs (``benchmarks/learning.py``'s curve.json).

    Each run: algo, action_type, seed, curve_eval, points, final, selected (the checkpoint the
    trainer shipped), timesteps_trained, train_wall_time_s, steps_per_second, n_envs,
    hyperparams, overrides, trainer_final_eval, command, machine. ``ValueError`` if the study does
    not exist or is not a sweep.
    """
    import optuna

    url = storage or default_storage(study_name)
    try:
        study = optuna.load_study(study_name=study_name, storage=_storage(url, None))
    except KeyError as exc:
        raise ValueError(f"no study {study_name!r} in {url}") from exc
    meta = study.user_attrs.get("sweep")
    if meta is None:
        raise ValueError(f"study {study_name!r} is not a sweep (made by lorentz-gym sweep)")
    command = f"lorentz-gym sweep --algo {meta['algo']} --action-type {meta['action_type']} --study {study_name}"
    for key in ("timesteps", "eval_freq", "eval_episodes", "hyperparams"):
        if meta.get(key) is not None:  # recorded since the sweep writes them
            command += f" --{key.replace('_', '-')} {meta[key]}"
    command += "".join(f" --hp {o}" for o in meta["overrides"])
    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    seeds = sorted(int(t.params["seed"]) for t in complete if t.user_attrs.get("curve"))
    command += " --seeds " + ",".join(map(str, seeds))
    runs = []
    for t in complete:
        curve = t.user_attrs.get("curve")
        if curve is None or not curve["points"]:
            continue  # a sweep trial from before the points were recorded
        points = curve["points"]
        selected = next(p for p in points if p["timesteps"] == curve["selected_timesteps"])
        runs.append(
            {
                "algo": meta["algo"],
                "action_type": meta["action_type"],
                "seed": int(t.params["seed"]),
                "curve_eval": curve["curve_eval"],
                "points": points,
                "final": points[-1],
                "selected": selected,
                "timesteps_trained": curve["timesteps_trained"],
                "train_wall_time_s": curve["train_wall_time_s"],
                "steps_per_second": curve["steps_per_second"],
                "n_envs": curve["n_envs"],
                "hyperparams": curve["hyperparams"],
                "overrides": meta["overrides"],
                "trainer_final_eval": curve["trainer_final_eval"],
                "command": command,
                "machine": curve["machine"],
            }
        )
    return sorted(runs, key=lambda r: r["seed"])


def export_best(study: Any, algo: str, action_type: str, path: str | Path) -> dict[str, Any]:
    """Write the best trial as a Zoo YAML entry (the shipped entry with its values); returns the entry."""
    import yaml

    best = study.best_trial
    entry = load_hyperparams(algo, action_type, study.user_attrs.get("hyperparams_file"))
    entry.update(best.user_attrs["hyperparams"])
    header = (
        f"# best trial {best.number} of Optuna study {study.study_name!r}: objective {best.value:.4f} "
        f"(held-out success {best.user_attrs.get('success_rate')}, median capture "
        f"{best.user_attrs.get('median_capture_time_s')} s)\n"
        f"# train with: lorentz-gym train --algo {algo} --action-type {action_type} --hyperparams {path}\n"
    )
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(header + yaml.safe_dump({ENV_IDS[action_type]: entry}, sort_keys=False))
    return entry


def summary_table(study: Any, top: int = 5) -> str:
    """The best trials and (with >= 2 complete trials) the parameter importances, as text."""
    import optuna

    trials = [t for t in study.get_trials(deepcopy=False) if t.state == optuna.trial.TrialState.COMPLETE]
    trials.sort(key=lambda t: -t.value)
    counts: dict[str, int] = {}
    for t in study.get_trials(deepcopy=False):
        counts[t.state.name] = counts.get(t.state.name, 0) + 1
    lines = [f"study {study.study_name}: " + ", ".join(f"{k.lower()} {v}" for k, v in sorted(counts.items()))]
    lines.append(f"{'trial':>5}  {'objective':>9}  {'success':>7}  {'capture s':>9}  params")
    for t in trials[:top]:
        cap = t.user_attrs.get("median_capture_time_s")
        lines.append(
            f"{t.number:>5}  {t.value:>9.4f}  {t.user_attrs.get('success_rate', float('nan')):>7.3f}  "
            f"{cap if cap is not None else float('nan'):>9.0f}  {json.dumps(t.params)}"
        )
    if len(trials) >= 2 and any(len(t.distributions) for t in trials):
        try:
            imp = optuna.importance.get_param_importances(study)
            lines.append("importances: " + ", ".join(f"{k} {v:.2f}" for k, v in imp.items()))
        except (RuntimeError, ValueError) as exc:
            lines.append(f"importances: n/a ({exc})")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    sys.exit("use `lorentz-gym tune` or `lorentz-gym sweep`")
