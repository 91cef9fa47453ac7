"""Tests for the deprecated lorentz_gym.analysis shim (one release): it warns and re-exports lorentz_gym.paper.

The tests of the mathematics are in tests/test_paper.py; those of the simulation, the figures
and the report writer (moved to agents.reproduction) in tests/test_reproduction.py.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
import warnings
from types import ModuleType

import pytest

from lorentz_gym import paper


def _import_analysis() -> ModuleType:
    """A fresh import of the shim (its warning is raised at import time, once per process otherwise)."""
    sys.modules.pop("lorentz_gym.analysis", None)
    return importlib.import_module("lorentz_gym.analysis")


@pytest.fixture
def analysis() -> ModuleType:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        yield _import_analysis()
    sys.modules.pop("lorentz_gym.analysis", None)


def test_import_warns_and_says_where_things_went() -> None:
    sys.modules.pop("lorentz_gym.analysis", None)
    with pytest.warns(DeprecationWarning, match="lorentz_gym.analysis is deprecated") as rec:
        import lorentz_gym.analysis  # noqa: F401
    sys.modules.pop("lorentz_gym.analysis", None)
    text = str(rec[0].message)
    for where in (
        "lorentz_gym.paper",
        "agents.reproduction.simulation",
        "agents.reproduction.figures",
        "agents.reproduction.report",
    ):
        assert where in text, where
    assert rec[0].filename == __file__  # attributed to the importer, not to importlib


def test_reexports_the_paper_maths(analysis: ModuleType) -> None:
    assert analysis.__all__ == paper.__all__
    for name in paper.__all__:
        assert getattr(analysis, name) is getattr(paper, name), name
    assert analysis.equilibria(2.0) == [(0.0, "stable"), (3.141592653589793, "unstable")]
    assert analysis.section54()["theta1"] == paper.section54()["theta1"]


@pytest.mark.parametrize(
    ("name", "where"),
    [
        ("simulate_manoeuvre", "agents.reproduction.simulation"),
        ("arc_time", "agents.reproduction.simulation"),
        ("plot_phase_portrait", "agents.reproduction.figures"),
        ("plot_manoeuvre", "agents.reproduction.figures"),
        ("reproduce", "agents.reproduction.report"),
        ("render_report_md", "agents.reproduction.markdown"),
    ],
)
def test_moved_names_point_to_their_new_module(analysis: ModuleType, name: str, where: str) -> None:
    with pytest.raises(AttributeError, match=f"moved to {where}"):
        getattr(analysis, name)
    assert hasattr(importlib.import_module(where), name)
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        analysis.nonexistent  # noqa: B018


def test_shim_imports_neither_agents_nor_scipy() -> None:
    code = (
        "import sys, warnings\n"
        "warnings.simplefilter('error', DeprecationWarning)\n"
        "try:\n"
        "    import lorentz_gym.analysis\n"
        "except DeprecationWarning:\n"
        "    pass\n"
        "else:\n"
        "    raise SystemExit('no DeprecationWarning')\n"
        "warnings.simplefilter('ignore', DeprecationWarning)\n"
        "import lorentz_gym.analysis\n"
        "bad = [m for m in ('agents', 'matplotlib', 'scipy', 'torch') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
