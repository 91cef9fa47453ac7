"""``lorentz-gym reproduce``: regenerate the paper's Table 1, Figs. 6-13 and section 5.4 numbers.

A thin wrapper over :func:`agents.reproduction.report.reproduce`, which does the work and
writes ``report.md``, ``report.json`` and one PNG per figure into ``--out``.
"""

from __future__ import annotations

import argparse
import time

HELP = "reproduce Yamakawa et al. (2012): Table 1, Figs. 6-13 and the section 5.4 manoeuvre (report.md/.json + PNGs)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="reproduce", help="output folder (default: reproduce/)")


def run(args: argparse.Namespace) -> int:
    from agents.outputs import check_output_dir
    from agents.reproduction.report import reproduce

    out = check_output_dir(args.out, "--out")
    t0 = time.perf_counter()
    print(f"reproducing Yamakawa, Hachiyama & Bando (2012) sections 5.2-5.4 into {out}/")
    report = reproduce(out, progress=print)
    s = report["section54"]
    print(
        f"  R = {report['R']:.4e} s^-2, J3 = {report['J3']:.4e} s^-2, J-1 = {report['J_minus1']:.4e} s^-2, "
        f"|q/m|(alpha=1) = {report['q_over_m_alpha1']:.4e} C/kg"
    )
    print(
        f"  theta1 = {s['theta1_over_pi']:.4f} pi (derived; printed eq. 30 gives {s['theta1_paper_over_pi']:.4f} pi), "
        f"switch at t = {report['switch_time_s']:.1f} s, closest approach d = {report['closest_approach']:.2e} "
        f"at t = {report['closest_approach_time_s']:.0f} s"
    )
    print(f"  Table 1: {'all 7 rows agree' if report['table1_all_agree'] else 'DISAGREEMENT, see report.md'}")
    print(f"wrote {out / 'report.md'}, {out / 'report.json'} and {len(report['figures'])} PNGs in {out}/")
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 0
