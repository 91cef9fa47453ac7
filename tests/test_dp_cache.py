"""The DP solution cache: every read checked, bad entries moved aside and solved again, unusable folders."""

from __future__ import annotations

import threading
import warnings
import zipfile

import numpy as np
import pytest

from agents.policies import optimal as opt
from lorentz_gym.config import EnvConfig

GRID = {"n_theta": 40, "n_v": 20, "horizon": 60}
CFG = EnvConfig.from_kwargs()
TARGET = 1.0


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("LORENTZ_GYM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(opt, "_USABLE", {})
    return tmp_path / "cache" / "dp"


def _entry(cache) -> object:
    """Solve once (cached) and return the cache file and the reference solution."""
    ref = opt.solve(CFG, TARGET, **GRID)
    (path,) = cache.glob("*.npz")
    return path, ref


def _assert_recovers(path, ref, caplog) -> None:
    with pytest.warns(RuntimeWarning, match="bad DP cache entry") as rec:
        sol = opt.solve(CFG, TARGET, **GRID)
    assert str(path) in str(rec[0].message)
    assert str(path) in caplog.text
    np.testing.assert_array_equal(sol.steps, ref.steps)
    assert path.with_name(path.name + ".bad").exists()
    # the entry was solved again and rewritten: the next read is clean
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = opt.solve(CFG, TARGET, **GRID)
    np.testing.assert_array_equal(again.steps, ref.steps)


def test_good_entry_is_read_back(cache):
    path, ref = _entry(cache)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = opt.solve(CFG, TARGET, **GRID)
    np.testing.assert_array_equal(sol.steps, ref.steps)
    assert sol.iterations == ref.iterations
    with np.load(path, allow_pickle=False) as f:  # no pickles, and the settings are in the file
        assert '"target"' in str(f["settings"])


@pytest.mark.parametrize("damage", ["truncated", "empty", "crc", "garbage"])
def test_damaged_file_is_moved_aside_and_solved_again(cache, caplog, damage):
    path, ref = _entry(cache)
    raw = path.read_bytes()
    if damage == "truncated":
        path.write_bytes(raw[: len(raw) // 2])
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "crc":
        with zipfile.ZipFile(path) as z:
            info = z.getinfo("steps.npy")
        start = info.header_offset + 30 + len(info.filename) + len(info.extra)
        data = bytearray(raw)
        mid = start + info.compress_size // 2
        data[mid] ^= 0xFF
        path.write_bytes(bytes(data))
    else:
        path.write_bytes(b"not a zip file at all" * 10)
    _assert_recovers(path, ref, caplog)


@pytest.mark.parametrize(
    "change",
    ["shape", "dtype", "nan", "negative", "settings", "old-format", "iterations", "pickled"],
)
def test_wrong_content_is_rejected(cache, caplog, change):
    path, ref = _entry(cache)
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files}
    if change == "shape":
        arrays["steps"] = np.zeros((10, 10), np.float32)
    elif change == "dtype":
        arrays["steps"] = arrays["steps"].astype(np.float64)
    elif change == "nan":
        arrays["steps"] = arrays["steps"].copy()
        arrays["steps"][3, 4] = np.nan
    elif change == "negative":
        arrays["steps"] = arrays["steps"] - 1000.0
    elif change == "settings":  # a solution for another target copied over this one
        arrays["settings"] = np.array(str(arrays["settings"]).replace('"target": 1.0', '"target": 2.0'))
    elif change == "old-format":
        del arrays["settings"]
    elif change == "iterations":
        arrays["iterations"] = np.int64(10**6)
    else:
        arrays["iterations"] = np.array([object()], dtype=object)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    _assert_recovers(path, ref, caplog)


def test_cache_folder_under_a_regular_file_falls_back_to_temp(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("in the way")
    monkeypatch.setenv("LORENTZ_GYM_CACHE", str(blocker / "cache"))
    monkeypatch.setattr(opt, "_USABLE", {})
    monkeypatch.setattr(opt.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    with pytest.warns(RuntimeWarning, match="not usable"):
        sol = opt.solve(CFG, TARGET, **GRID)
    assert list((tmp_path / "tmp").glob("lorentz_gym-*/dp/*.npz"))
    np.testing.assert_array_equal(sol.steps, opt.solve(CFG, TARGET, **GRID, use_cache=False).steps)


def test_cache_folder_without_permission_falls_back_to_temp(tmp_path, monkeypatch):
    # tests run as root, for whom mode 000 blocks nothing: the folder's write probe raises instead
    denied = tmp_path / "denied"
    monkeypatch.setenv("LORENTZ_GYM_CACHE", str(denied))
    monkeypatch.setattr(opt, "_USABLE", {})
    monkeypatch.setattr(opt.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    real = opt.tempfile.NamedTemporaryFile

    def probe(*args, dir=None, **kwargs):  # noqa: A002 - tempfile's name
        if dir is not None and str(dir).startswith(str(denied)):
            raise PermissionError(13, "Permission denied", str(dir))
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(opt.tempfile, "NamedTemporaryFile", probe)
    with pytest.warns(RuntimeWarning, match="PermissionError"):
        folder = opt.cache_dir()
    assert str(folder).startswith(str(tmp_path / "tmp"))
    opt.solve(CFG, TARGET, **GRID)
    assert list(folder.glob("*.npz")) and not list(denied.rglob("*.npz"))


def test_concurrent_writes_leave_one_valid_entry(cache):
    path, ref = _entry(cache)
    settings = opt._cache_settings(CFG, TARGET, opt.dp_alphas(CFG, TARGET), ref.grid, GRID["horizon"])
    errors: list[BaseException] = []

    def write() -> None:
        try:
            for _ in range(5):
                opt._write_cache(path, settings, ref.steps, ref.iterations, ref.solve_seconds)
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    threads = [threading.Thread(target=write) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert sorted(p.name for p in cache.iterdir()) == [path.name]  # no temp files left
    hit = opt._read_cache(path, settings, ref.grid, GRID["horizon"])
    assert hit is not None and np.array_equal(hit[0], ref.steps)


def test_cache_size_is_bounded(cache, monkeypatch):
    monkeypatch.setenv("LORENTZ_GYM_CACHE_MAX_ENTRIES", "2")
    for target in (0.5, 1.0, 1.5, 2.0):
        opt.solve(CFG, target, **GRID)
    assert len(list(cache.glob("*.npz"))) == 2


def test_policy_memory_is_bounded(cache, monkeypatch):
    policy = opt.OptimalPolicy(CFG, **GRID)
    policy.max_solutions_in_memory = 2
    for target in (0.5, 1.0, 1.5):
        policy.solution(target)
    assert len(policy._solutions) == 2
    assert policy.min_time(2.0, 0.001, 0.5) == opt.OptimalPolicy(CFG, **GRID).min_time(2.0, 0.001, 0.5)


def test_evaluate_survives_a_damaged_cache(cache):
    """The issue's case: a damaged entry used to crash every later run, even of policies without DP."""
    from agents.evaluate import compute_optimal_times
    from agents.scenarios import Scenario

    policy = opt.OptimalPolicy(CFG, **GRID)
    sc = [Scenario("a", 2.0, 0.001, 1.0)]
    ref = compute_optimal_times(sc, {}, policy)
    for p in cache.glob("*.npz"):
        p.write_bytes(b"")
    with pytest.warns(RuntimeWarning, match="bad DP cache entry"):
        got = compute_optimal_times(sc, {}, opt.OptimalPolicy(CFG, **GRID))
    assert got == ref
