"""Reproduction of Yamakawa, Hachiyama & Bando (2012), sections 5.2-5.4: what ``lorentz-gym reproduce`` runs.

The paper's mathematics (equilibria, Table 1, the section 5.4 numbers) is in :mod:`lorentz_gym.paper`;
this package adds what needs scipy and matplotlib, next to the ``reproduce`` command:

* :mod:`agents.reproduction.simulation`: the switching manoeuvre integrated with scipy's DOP853
  (:func:`simulate_manoeuvre`) and quadrature times on level sets (:func:`arc_time`);
* :mod:`agents.reproduction.figures`: Figs. 6-12 (:func:`plot_phase_portrait`) and Fig. 13
  (:func:`plot_manoeuvre`) as PNGs;
* :mod:`agents.reproduction.report`: :func:`reproduce`, which writes the figures, ``report.json``
  and ``report.md`` (:mod:`agents.reproduction.findings`, :mod:`agents.reproduction.markdown`).

scipy and matplotlib are imported inside the functions that use them.
"""

from __future__ import annotations

from agents.reproduction.figures import plot_manoeuvre, plot_phase_portrait
from agents.reproduction.markdown import render_report_md
from agents.reproduction.report import reproduce
from agents.reproduction.simulation import arc_time, simulate_manoeuvre

__all__ = ["arc_time", "plot_manoeuvre", "plot_phase_portrait", "render_report_md", "reproduce", "simulate_manoeuvre"]
