"""Allan deviation of the sampled IMU noise against its closed form, in data-sheet units."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from lunarnav.core.constants import DEG_PER_H, HOUR
from lunarnav.report.plots.style import GRID_ALPHA, suptitle

__all__ = ["allan_figure"]


def allan_figure(result, title=None):
    """Allan deviation of the sampled gyro and accelerometer noise, in data-sheet units.

    Parameters
    ----------
    result : dict
        :func:`lunarnav.core.allan.noise_allan` output (SI).
    title : str or None

    Returns
    -------
    matplotlib.figure.Figure
        Two log-log panels: gyro [deg/h] and accelerometer [m/s/h] against tau [s], one line
        per axis, the closed form dashed, tau = 1 h dotted (where sigma in deg/h equals the
        angle random walk in deg/sqrt(h), and in m/s/h the velocity random walk in m/s/sqrt(h)).
    """
    tau = result["tau"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    panels = (
        ("gyro", DEG_PER_H, "gyro Allan deviation [deg/h]", "ARW"),
        ("accel", 1.0 / HOUR, "accelerometer Allan deviation [m/s/h]", "VRW"),
    )
    for ax, (key, unit, label, walk) in zip(axes, panels):
        est, model = result[key] / unit, result[f"{key}_model"] / unit
        if not np.any(est > 0):
            ax.text(
                0.5,
                0.5,
                "no time-varying noise in this IMU model",
                ha="center",
                va="center",
                transform=ax.transAxes,
            )
            ax.set_xscale("log")
        else:
            for j, axis in enumerate("xyz"):
                ax.loglog(tau, est[:, j], lw=1.2, label=f"sampled, {axis} axis")
            if np.any(model > 0):
                ax.loglog(tau, model, "k--", lw=1.0, label="closed form")
            if tau[-1] >= HOUR:
                k = int(np.argmin(np.abs(tau - HOUR)))
                ax.axvline(HOUR, color="0.5", ls=":", lw=1.0)
                ax.annotate(
                    f"at 1 h: {np.mean(est[k]):.3g} (closed form {model[k]:.3g}; = {walk})",
                    (HOUR, np.mean(est[k])),
                    textcoords="offset points",
                    xytext=(-150, -25),
                    fontsize=8,
                    arrowprops={"arrowstyle": "->", "lw": 0.6},
                )
            ax.legend(fontsize=8)
        ax.set_xlabel("averaging time tau [s]")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=GRID_ALPHA)
    suptitle(fig, title, 10.0, 12.0)
    return fig
