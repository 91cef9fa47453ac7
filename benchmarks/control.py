"""The control benchmark: ``python benchmarks/control.py [--quick] ...`` (the same as ``lorentz-gym benchmark``).

The implementation is :mod:`agents.benchmark` (imports run ``benchmarks -> agents -> lorentz_gym``);
see its docstring for what it runs and writes.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # `python benchmarks/control.py` from anywhere in a checkout
    sys.path.insert(0, str(ROOT))

from agents.benchmark import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
