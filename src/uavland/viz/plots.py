"""Figures of recorded landings (matplotlib, imported lazily: ``pip install uavland[viz]``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from uavland.errors import ParameterError

if TYPE_CHECKING:
    from uavland.scenarios import LandingResult


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ParameterError("--plot", "needs matplotlib: pip install 'uavland[viz]'") from exc
    return plt


def plot_drop(result: LandingResult, path: str | Path, leg: int = 1) -> Path:
    """Figure 7's four curves: roll, vertical velocity, leg normal force and cushion stroke.

    Args:
        result: A landing (e.g. from :func:`uavland.scenarios.drop_test`).
        path: Output file (.png, .pdf, .svg).
        leg: The leg whose force and stroke are drawn (the paper shows leg 1).
    """
    plt = _pyplot()
    tr = result.trajectory
    if not (1 <= leg <= tr.normal_force.shape[1]):
        raise ParameterError("leg", f"must be 1 to {tr.normal_force.shape[1]}, got {leg!r}")
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    t = tr.time
    axes[0, 0].plot(t, tr.roll_deg)
    axes[0, 0].set_ylabel("roll angle [deg]")
    axes[0, 1].plot(t, tr.vertical_velocity)
    axes[0, 1].set_ylabel("vertical velocity [m/s] (down +)")
    axes[1, 0].plot(t, tr.normal_force[:, leg - 1])
    axes[1, 0].set_ylabel(f"normal force, leg {leg} [N]")
    if tr.stroke.shape[1] >= leg:
        axes[1, 1].plot(t, 1e3 * tr.stroke[:, leg - 1])
        axes[1, 1].set_ylabel(f"cushion stroke, leg {leg} [mm]")
    else:
        axes[1, 1].plot(t, result.stability.d_min)
        axes[1, 1].set_ylabel("stability distance [m]")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    s = result.settings
    fig.suptitle(
        f"{s.get('gear', '')} gear on {s.get('terrain', '')}: descent {s.get('vz_mps')} m/s, "
        f"horizontal {s.get('vy_mps')} m/s"
    )
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
