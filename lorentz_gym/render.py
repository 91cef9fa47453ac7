"""Rendering for LorentzPendulum: the dumbbell on its orbit and the phase plane.

matplotlib is imported lazily (the ``render`` extra): ``import lorentz_gym``
never pulls it in, and a missing install gives a clear error.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import energy

__all__ = ["FRAME_SHAPE", "PhaseRenderer", "import_pyplot"]

#: (height, width, 3) of a rendered frame, pixels.
FRAME_SHAPE = (400, 800, 3)
_DPI = 100


def import_pyplot(human: bool = False) -> Any:
    """Import matplotlib (non-interactive unless ``human``), or explain how to install it."""
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "rendering needs matplotlib: pip install 'lorentz-gym[render]' (or pip install matplotlib)"
        ) from exc
    if not human:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _interactive_backend(name: str) -> bool:
    """Whether the matplotlib backend ``name`` can show windows."""
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        return name.lower() in {b.lower() for b in backend_registry.list_builtin(BackendFilter.INTERACTIVE)}
    except ImportError:  # matplotlib < 3.9
        from matplotlib import rcsetup

        return name.lower() in {b.lower() for b in rcsetup.interactive_bk}


class PhaseRenderer:
    """Draws frames of the env: the satellite (left) and the phase plane (right)."""

    def __init__(self, config: EnvConfig, human: bool = False) -> None:
        self.config = config
        self.human = human
        self._plt = import_pyplot(human)
        self._fig = None
        self._contour_alpha: float | None = None
        #: False when "human" frames cannot be shown (no interactive matplotlib backend, e.g. headless)
        self.can_show = not human or _interactive_backend(self._plt.get_backend())
        if not self.can_show:
            # logged, not a Python warning: env checkers that turn warnings into errors create a
            # "human" env of every registered env to check it
            import logging

            logging.getLogger("lorentz_gym").warning(
                f"render_mode='human' needs an interactive matplotlib backend, but the backend is "
                f"{self._plt.get_backend()!r} (no display?): frames are not drawn. Use render_mode='rgb_array' "
                "to get frames, or set MPLBACKEND to an interactive backend (e.g. TkAgg, QtAgg)."
            )

    def _setup(self) -> None:
        plt = self._plt
        h, w, _ = FRAME_SHAPE
        if self.human:
            plt.ion()
            self._fig = plt.figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self._fig = Figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
            FigureCanvasAgg(self._fig)
        self._ax_sat = self._fig.add_axes((0.02, 0.08, 0.36, 0.84))
        self._ax_ph = self._fig.add_axes((0.47, 0.13, 0.5, 0.77))
        ax = self._ax_sat
        ax.set_xlim(-1.3, 1.3)
        ax.set_ylim(-1.3, 1.3)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.plot([0, 0], [-1.25, 1.25], ls="--", color="0.6", lw=1)
        ax.annotate("to Earth", (0, -1.25), xytext=(0.08, -1.2), fontsize=8, color="0.4")
        ax.annotate("", xy=(0, -1.28), xytext=(0, -1.05), arrowprops={"arrowstyle": "->", "color": "0.4"})
        (self._rod,) = ax.plot([], [], color="k", lw=3)
        self._mass_a = ax.scatter([], [], s=300, zorder=3)
        self._mass_b = ax.scatter([], [], s=300, zorder=3)
        self._sign_a = ax.text(0, 0, "", ha="center", va="center", color="w", fontsize=12, zorder=4, weight="bold")
        self._sign_b = ax.text(0, 0, "", ha="center", va="center", color="w", fontsize=12, zorder=4, weight="bold")
        self._title = ax.set_title("", fontsize=9)
        ph = self._ax_ph
        ph.set_xlim(0, 2)
        m = self.config.max_rate
        ph.set_ylim(-m, m)
        ph.set_xlabel(r"$\theta/\pi$")
        ph.set_ylabel(r"$\dot\theta/\omega_0$")
        (self._state_pt,) = ph.plot([], [], "o", color="tab:red", ms=7, zorder=5)
        (self._target_pt,) = ph.plot([], [], "*", color="tab:green", ms=14, zorder=5)
        self._contours = None

    def _draw_contours(self, alpha: float) -> None:
        if self._contour_alpha is not None and abs(alpha - self._contour_alpha) < 1e-3:
            return
        if self._contours is not None:
            self._contours.remove()
        R = self.config.true_R
        w0 = self.config.omega0
        m = self.config.max_rate
        th = np.linspace(0.0, 2.0 * math.pi, 181)
        rate = np.linspace(-m, m, 121)
        T, W = np.meshgrid(th, rate)
        J = energy(T, W * w0, alpha, R) / R
        self._contours = self._ax_ph.contour(T / math.pi, W, J, levels=24, linewidths=0.7, cmap="viridis")
        self._ax_ph.set_title(rf"energy contours $J/R$ at $\alpha$ = {alpha:+.2f}", fontsize=9)
        self._contour_alpha = alpha

    def draw(self, theta: float, theta_dot: float, target: float, alpha: float, time: float) -> np.ndarray:
        """Draw one frame and return it as a uint8 array of shape :data:`FRAME_SHAPE`."""
        if self._fig is None:
            self._setup()
        # pitch theta measured from the local vertical (up = away from Earth)
        x, y = math.sin(theta), math.cos(theta)
        self._rod.set_data([-x, x], [-y, y])
        # end A at +(x, y), the end theta points at: its charge is minus eq. (19)'s signed q/m
        # (that is end B's; SatelliteParams' sign convention), so q_A > 0 for alpha > 0
        q_a = -self.config.params.alpha_to_q_over_m(alpha)
        sign_a = "0" if q_a == 0 else ("+" if q_a > 0 else "-")
        sign_b = "0" if q_a == 0 else ("-" if q_a > 0 else "+")
        col = {"+": "tab:red", "-": "tab:blue", "0": "0.5"}
        self._mass_a.set_offsets([[x, y]])
        self._mass_a.set_color(col[sign_a])
        self._mass_b.set_offsets([[-x, -y]])
        self._mass_b.set_color(col[sign_b])
        self._sign_a.set_position((x, y))
        self._sign_a.set_text(sign_a)
        self._sign_b.set_position((-x, -y))
        self._sign_b.set_text(sign_b)
        orbits = time / self.config.params.orbital_period
        self._title.set_text(
            f"t = {time:7.0f} s ({orbits:.2f} orbits)\n"
            rf"$\alpha$ = {alpha:+.2f}, q/m (end A) = {q_a:+.2e} C/kg"
        )
        self._draw_contours(alpha)
        w0 = self.config.omega0
        self._state_pt.set_data([(theta % (2 * math.pi)) / math.pi], [theta_dot / w0])
        self._target_pt.set_data([target / math.pi], [0.0])
        canvas = self._fig.canvas
        canvas.draw()
        if self.human:
            canvas.flush_events()
            self._plt.pause(1.0 / 60)
        frame = np.asarray(canvas.buffer_rgba())[..., :3]
        return np.ascontiguousarray(frame)

    def close(self) -> None:
        """Release the figure."""
        if self._fig is not None and self.human:
            self._plt.close(self._fig)
        self._fig = None
        self._contour_alpha = None
