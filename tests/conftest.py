"""Shared test setup: headless rendering, registered env."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import pytest  # noqa: E402

import lorentz_gym  # noqa: E402,F401  (registers LorentzPendulum-v0)


@pytest.fixture(scope="module")
def module_dp_cache(tmp_path_factory):
    """A DP cache folder of the test module's own ($LORENTZ_GYM_CACHE), shared by its tests: each target's DP is
    solved once per module, and nothing of the user's cache is read or written."""
    mp = pytest.MonkeyPatch()
    mp.setenv("LORENTZ_GYM_CACHE", str(tmp_path_factory.mktemp("lorentz_cache")))
    yield
    mp.undo()
