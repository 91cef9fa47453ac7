"""The paper's figures reproduced as PNGs: phase portraits (Figs. 6-12) and the manoeuvre (Fig. 13).

:func:`plot_phase_portrait` draws the energy contours of eq. (20) at one alpha with the
equilibria of :func:`lorentz_gym.paper.equilibria`; :func:`plot_manoeuvre` draws curves 1 and 2
of section 5.4 and the paths of :func:`agents.reproduction.simulation.simulate_manoeuvre`.
matplotlib (the ``render`` extra) is imported inside the functions; PNGs are quantized to a
128-colour palette with Pillow so the committed copies stay small.

Axes: theta/pi horizontal, theta_dot in rad/s vertical; R in s^-2.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from lorentz_gym.paper import MANOEUVRE_START, MANOEUVRE_TARGET, STABLE, UNSTABLE, equilibria, resolve_params, section54
from lorentz_gym.physics import SCALAR, TWO_PI, SatelliteParams, energy, potential
from lorentz_gym.validate import finite_real, integer_in_range

__all__ = ["FIG_NUMBERS", "MANOEUVRE_FIGURE", "phase_portrait_filename", "plot_manoeuvre", "plot_phase_portrait"]

#: The paper's figure number of the phase portrait of each Table 1 alpha (Figs. 6-12).
FIG_NUMBERS: dict[float, int] = {3.0: 6, 2.0: 7, 1.0: 8, 0.0: 9, -1.0: 10, -2.0: 11, -3.0: 12}
#: File name of the reproduced Fig. 13.
MANOEUVRE_FIGURE = "fig13_manoeuvre.png"


def phase_portrait_filename(alpha: float) -> str:
    """File name of the reproduced phase portrait of a Table 1 alpha, e.g. ``fig10_phase_alpha_m1.png``."""
    return f"fig{FIG_NUMBERS[alpha]:02d}_phase_alpha_{alpha:+g}.png".replace("+", "p").replace("-", "m")


def _figure(width: float, height: float, dpi: int) -> Any:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'lorentz-gym[render]'") from exc
    fig = Figure(figsize=(width, height), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _save_png(fig: Any, path: str | Path) -> Path:
    """Save a figure as a small PNG (quantized to a 128-colour palette when Pillow is present)."""
    import io

    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        path.write_bytes(buf.getvalue())
        return path
    buf.seek(0)
    with Image.open(buf) as img:
        img.convert("RGB").quantize(colors=128).save(path, format="PNG", optimize=True)
    return path


def _rate_limit(alpha: float, R: float) -> float:
    """Vertical half-range for a phase portrait, rad/s: 1.35 x the largest separatrix speed."""
    vals = [float(potential(t, alpha, R, SCALAR)) for t, _ in equilibria(alpha)]
    return max(1.35 * math.sqrt(2.0 * (max(vals) - min(vals))), 0.0025)


def plot_phase_portrait(
    alpha: float,
    path: str | Path,
    params: SatelliteParams | None = None,
    theta_over_pi: tuple[float, float] = (-0.1, 2.1),
    rate_max: float | None = None,
    dpi: int = 100,
) -> Path:
    """Phase portrait of eq. (20) at constant ``alpha`` as contours of the energy J, saved as a PNG.

    Axes as in the paper's Figs. 6-12: theta/pi horizontal, theta_dot (rad/s) vertical.
    J comes from :func:`lorentz_gym.physics.energy`; separatrices (the level sets through
    the unstable equilibria) are drawn thick in red; stable equilibria filled black,
    unstable open red (the paper's convention). Returns the path written.
    """
    a = finite_real("alpha", alpha)
    p = resolve_params(params)
    R = p.R
    lo = finite_real("theta_over_pi[0]", theta_over_pi[0])
    finite_real("theta_over_pi[1]", theta_over_pi[1], low=lo, low_open=True)
    wmax = (
        _rate_limit(a, R)
        if rate_max is None
        else finite_real("rate_max", rate_max, low=0.0, low_open=True, unit="rad/s")
    )
    dpi = integer_in_range("dpi", dpi, 1)
    th = np.linspace(theta_over_pi[0] * math.pi, theta_over_pi[1] * math.pi, 661)
    w = np.linspace(-wmax, wmax, 441)
    TH, W = np.meshgrid(th, w)
    J = energy(TH, W, a, R)
    eqs = equilibria(a, p)
    sep_levels = sorted({round(float(potential(t, a, R, SCALAR)) / R, 12) * R for t, k in eqs if k == UNSTABLE})
    fig = _figure(7.0, 4.4, dpi)
    ax = fig.add_subplot(1, 1, 1)
    levels = np.linspace(float(J.min()), float(J.max()), 22)[1:-1]
    ax.contour(TH / math.pi, W, J / R, levels=levels / R, colors="0.55", linewidths=0.7, linestyles="solid")
    if sep_levels:
        ax.contour(TH / math.pi, W, J / R, levels=[s / R for s in sep_levels], colors="tab:red", linewidths=1.8,
                   linestyles="solid")  # fmt: skip
    ax.plot([], [], color="tab:red", lw=1.8, label="separatrix (J at unstable equilibria)")
    ax.plot([], [], color="0.55", lw=0.7, label="J = const")
    for k in range(-1, 3):
        for t, kind in eqs:
            x = (t + k * TWO_PI) / math.pi
            if theta_over_pi[0] - 1e-9 <= x <= theta_over_pi[1] + 1e-9:
                if kind == STABLE:
                    ax.plot(x, 0.0, "o", ms=7, mfc="black", mec="black", zorder=5)
                else:
                    ax.plot(x, 0.0, "o", ms=7, mfc="white", mec="tab:red", mew=1.8, zorder=5)
    ax.plot([], [], "o", mfc="black", mec="black", ls="none", label="stable (centre)")
    ax.plot([], [], "o", mfc="white", mec="tab:red", mew=1.8, ls="none", label="unstable")
    ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
    ax.set_xlim(*theta_over_pi)
    ax.set_ylim(-wmax, wmax)
    ax.set_xlabel(r"$\theta/\pi$")
    ax.set_ylabel(r"$\dot\theta$ (rad/s)")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    fig_no = FIG_NUMBERS.get(a)
    title = f"Fig. {fig_no} (reproduced): " if fig_no else ""
    ax.set_title(f"{title}phase portrait, $\\alpha$ = {a:g}  (R = {R:.3e} s$^{{-2}}$)")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.9)
    fig.tight_layout()
    return _save_png(fig, path)


def plot_manoeuvre(
    path: str | Path,
    sim: dict[str, Any],
    sim_paper: dict[str, Any] | None = None,
    params: SatelliteParams | None = None,
    dpi: int = 100,
) -> Path:
    """Fig. 13 reproduced as a PNG at ``path``; returns the path written.

    Curve 1 (alpha = 3 through (pi, 0.0015 rad/s)), curve 2 (alpha = -1 through (5 pi/3, 0)),
    point 1 (the crossing theta1), point 2 (the target), the paper's printed theta1, and the
    simulated path(s) ``sim`` (and ``sim_paper``) from
    :func:`agents.reproduction.simulation.simulate_manoeuvre`.
    """
    p = resolve_params(params)
    dpi = integer_in_range("dpi", dpi, 1)
    R = p.R
    s = section54(p)
    th = np.linspace(0.0, TWO_PI, 721)
    wmax = 0.0062
    w = np.linspace(-wmax, wmax, 481)
    ytop = 0.0092  # room for the legend above the curves
    TH, W = np.meshgrid(th, w)
    fig = _figure(7.6, 4.8, dpi)
    ax = fig.add_subplot(1, 1, 1)
    ax.contour(TH / math.pi, W, energy(TH, W, 3.0, R) - s["J3"], levels=[0.0], colors="tab:blue", linewidths=1.4)
    ax.contour(
        TH / math.pi, W, energy(TH, W, -1.0, R) - s["J_minus1"], levels=[0.0], colors="tab:orange", linewidths=1.4
    )
    ax.plot([], [], color="tab:blue", label=r"curve 1: $\alpha=3$, $J=J_3$")
    ax.plot([], [], color="tab:orange", label=r"curve 2: $\alpha=-1$, $J=J_{-1}$")

    def path_until_exit(sim_: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        t, x, v = sim_["t"], sim_["theta"], sim_["theta_dot"]
        stop = sim_["closest_approach_time_s"] + 0.5 * (sim_["closest_approach_time_s"] - sim_["switch_time_s"])
        keep = (t <= stop) & (x <= TWO_PI)
        return x[keep], v[keep]

    if sim_paper is not None:
        x, v = path_until_exit(sim_paper)
        ax.plot(x / math.pi, v, "--", color="0.35", lw=1.2, label=r"simulated, switch at printed $\theta_1$ (eq. 30)")
    x, v = path_until_exit(sim)
    ax.plot(x / math.pi, v, color="black", lw=1.0, label=r"simulated, switch at derived $\theta_1$ (event)")
    ax.plot(MANOEUVRE_START[0] / math.pi, MANOEUVRE_START[1], "s", color="black", ms=5, label="start (pi, 0.0015)")
    ax.plot(s["theta1"] / math.pi, s["rate_at_theta1"], "o", ms=8, mfc="tab:green", mec="black",
            label=f"point 1: $\\theta_1$ = {s['theta1_over_pi']:.4f}$\\pi$ (eq. 29)")  # fmt: skip
    ax.plot(s["theta1_paper"] / math.pi, s["rate_at_theta1_paper_curve1"], "D", ms=6, mfc="white", mec="tab:purple",
            mew=1.5, label=f"printed eq. 30: {s['theta1_paper_over_pi']:.4f}$\\pi$")  # fmt: skip
    ax.plot(MANOEUVRE_TARGET / math.pi, 0.0, "o", ms=8, mfc="white", mec="tab:red", mew=1.8,
            label=r"point 2: target $(5\pi/3, 0)$ (saddle of $\alpha=-1$)")  # fmt: skip
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.set_xlim(0.0, 2.0)
    ax.set_ylim(-wmax, ytop)
    ax.set_xlabel(r"$\theta/\pi$")
    ax.set_ylabel(r"$\dot\theta$ (rad/s)")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    ax.set_title(r"Fig. 13 (reproduced): switching $\alpha$ = 3 $\to$ $-1$ at the crossing of the two curves")
    ax.legend(loc="upper center", fontsize=7, framealpha=0.95, ncol=2)
    fig.tight_layout()
    return _save_png(fig, path)
