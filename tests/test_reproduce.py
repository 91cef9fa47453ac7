"""End-to-end test of ``lorentz-gym reproduce`` and of the committed copy in docs/reproduction/."""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import pytest

from agents.cli import build_parser, main

REQUIRED = (
    "R",
    "q_over_m_alpha1",
    "J3",
    "J_minus1",
    "theta1",
    "theta1_paper",
    "switch_time_s",
    "closest_approach",
    "closest_approach_time_s",
    "stability",
)
DOCS = Path(__file__).resolve().parents[1] / "docs" / "reproduction"


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, str, Path]:
    out = tmp_path_factory.mktemp("repro") / "out"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["reproduce", "--out", str(out)])
    return rc, buf.getvalue(), out


def test_default_out_folder() -> None:
    assert build_parser().parse_args(["reproduce"]).out == "reproduce"


def test_reproduce_writes_report_and_figures(run: tuple[int, str, Path]) -> None:
    rc, stdout, out = run
    assert rc == 0
    report = json.loads((out / "report.json").read_text())
    for key in REQUIRED:
        assert key in report, key
    for key in REQUIRED[:-1]:
        assert isinstance(report[key], float) and math.isfinite(report[key]), key
    assert set(report["stability"]) == {"3", "2", "1", "0", "-1", "-2", "-3"}
    for rows in report["stability"].values():
        assert all(set(r) >= {"theta", "kind"} and r["kind"] in ("stable", "unstable") for r in rows)
    assert report["stability"]["2"] == [
        {"theta": 0.0, "theta_over_pi": 0.0, "kind": "stable"},
        {"theta": math.pi, "theta_over_pi": 1.0, "kind": "unstable"},
    ]
    assert report["table1_all_agree"] is True
    assert report["closest_approach"] < 1e-2
    assert abs(report["theta1"] - report["theta1_paper"]) > 0.1
    assert len(report["figures"]) == 8
    for name in report["figures"]:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert 5_000 < len(data) < 150_000, (name, len(data))
    md = (out / "report.md").read_text()
    assert "Table 1" in md and "eq. (30)" in md and "eq. (25)" in md
    for name in report["figures"]:
        assert f"]({name})" in md
    # one progress line per figure, and where it wrote things
    assert stdout.count("Fig.") == 8
    assert f"wrote {out / 'report.md'}" in stdout


#: absolute tolerances of the saddle-approach numbers across CPUs: 1e-7 rad, and one 30 s control period
SADDLE_TOLERANCE = {"closest_approach": 1e-7, "closest_approach_time_s": 30.0}


def test_committed_copy_is_current(run: tuple[int, str, Path]) -> None:
    """docs/reproduction/ is the output of ``lorentz-gym reproduce --out docs/reproduction``."""
    _, _, out = run
    fresh = json.loads((out / "report.json").read_text())
    committed = json.loads((DOCS / "report.json").read_text())
    for key in REQUIRED[:-1] + ("q_over_m_alpha3", "charge_per_end_mass_alpha1_C"):
        if key in SADDLE_TOLERANCE:
            # the closest approach (d_min ~ 2e-6 rad) and its time are what is left after the trajectory
            # runs into the saddle for ~9 000 s, which amplifies last-bit differences of the CPU's libm:
            # d_min 1.843e-6 at 8 939 s on one x86 CPU, 1.871e-6 at 8 930 s on another
            assert committed[key] == pytest.approx(fresh[key], abs=SADDLE_TOLERANCE[key]), key
            continue
        assert committed[key] == pytest.approx(fresh[key], rel=1e-6), key
    assert committed["stability"] == fresh["stability"]
    assert committed["table1"] == fresh["table1"]
    for name in fresh["figures"]:
        assert (DOCS / name).is_file(), name
