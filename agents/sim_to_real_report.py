"""The tables of a sim-to-real run (the JSON of ``benchmarks/sim_to_real.py``).

Shared by that script (its markdown report) and the control benchmark (its "Sim-to-real" section),
so the table is written once. ``runs`` maps ``"policy/action_type/plant"`` to a run with a
``summary``; ``plants`` lists the plant keys in column order (``"planar"``, ``"3d-TILT"``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["load_sim_to_real", "pairs", "plant_label", "success_table"]


def plant_label(key: str) -> str:
    """The column label of a plant key: ``planar`` -> ``planar v0``, ``3d-9.5`` -> ``3-D 9.5°``."""
    return "planar v0" if key == "planar" else f"3-D {key.removeprefix('3d-')}°"


def pairs(runs: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The (policy, action type) rows of ``runs``, in the order they first appear."""
    out: list[tuple[str, str]] = []
    for key in runs:
        name, at, _ = key.split("/", 2)
        if (name, at) not in out:
            out.append((name, at))
    return out


def _header(plants: Sequence[str]) -> list[str]:
    return [
        "| policy | action | " + " | ".join(plant_label(p) for p in plants) + " |",
        "|---|---|" + "---|" * len(plants),
    ]


def success_table(runs: Mapping[str, Any], plants: Sequence[str], rows: Sequence[tuple[str, str]]) -> list[str]:
    """Successes / episodes per policy row and plant column, the in-plane rule alone in brackets."""
    out = _header(plants)
    for n, a in rows:
        cells = []
        for p in plants:
            s = runs[f"{n}/{a}/{p}"]["summary"]
            cells.append(f"{s['successes']}/{s['episodes']} ({s['in_plane_successes']})")
        out.append(f"| {n} | {a} | " + " | ".join(cells) + " |")
    return out


def load_sim_to_real(path: str | Path) -> dict[str, Any]:
    """A sim-to-real results JSON, checked (``ValueError`` naming the file and what is wrong)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"--sim-to-real-results {str(p)!r}: cannot read a JSON document ({exc})") from None
    plants, runs = (doc.get("plants"), doc.get("runs")) if isinstance(doc, dict) else (None, None)
    if not (isinstance(plants, list) and isinstance(runs, dict) and runs):
        raise ValueError(f"--sim-to-real-results {str(p)!r}: expected a sim-to-real report with 'plants' and 'runs'")
    for n, a in pairs(runs):
        for plant in plants:
            s = runs.get(f"{n}/{a}/{plant}", {}).get("summary")
            if not (
                isinstance(s, dict)
                and all(isinstance(s.get(k), int) for k in ("successes", "episodes", "in_plane_successes"))
            ):
                raise ValueError(f"--sim-to-real-results {str(p)!r}: no summary for {n}/{a}/{plant}")
    return doc
