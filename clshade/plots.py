"""Plots written as PNG (matplotlib, headless)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import fog as fogmod  # noqa: E402
from .reference import fog_factor  # noqa: E402
from .scene import Fog, FogMode, SceneBuffers  # noqa: E402


def fog_curves(scene: SceneBuffers, path: str):
    """f(z) over the visible distances for linear, exp and exp2 with the scene's parameters
    (the scene's own mode drawn bold), as the lecture's "Fog curves" slide."""
    fog = scene.settings.fog
    z0, z1 = fogmod.table_range(scene.camera, fog)
    z = np.linspace(0, z1, 2000)
    fig, ax = plt.subplots(figsize=(7, 4), dpi=120)
    for mode in (FogMode.LINEAR, FogMode.EXP, FogMode.EXP2):
        f = fog_factor(Fog(mode=mode, start=fog.start, end=fog.end, density=fog.density), z)
        bold = mode == fog.mode
        label = {FogMode.LINEAR: f"linear (start {fog.start:g}, end {fog.end:g})",
                 FogMode.EXP: f"exp (density {fog.density:g})",
                 FogMode.EXP2: f"exp2 (density {fog.density:g})"}[mode]
        ax.plot(z, f, lw=2.5 if bold else 1.2, label=label + ("  [scene]" if bold else ""))
    ax.axvspan(z0, z1, color="0.9", zorder=0, label="visible distances")
    ax.set_xlabel(f"distance z ({fog.distance.name.lower()})")
    ax.set_ylabel("fog factor f  (1 = no fog)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlim(0, z1)
    ax.set_title(f"Fog curves: {scene.source}")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)
