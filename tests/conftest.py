"""Shared test setup: headless rendering, registered env."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import lorentz_gym  # noqa: E402,F401  (registers LorentzPendulum-v0)
