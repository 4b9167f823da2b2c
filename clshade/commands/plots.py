"""Plots written as PNG, through matplotlib's object API (Figure and its Agg canvas): nothing
global changes, so a notebook's backend and figures stay as they were. matplotlib is the
``report`` extra."""

from __future__ import annotations

import matplotlib.ticker
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..reference.shading import fog_factor
from ..scene import Fog, FogMode, SceneBuffers, fogtables


def _figure(**kw) -> Figure:
    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def _subplots(nrows=1, ncols=1, **kw):
    fig = _figure(**kw)
    axes = fig.subplots(nrows, ncols)
    return fig, axes


def fog_curves(scene: SceneBuffers, path: str):
    """f(z) over the visible distances for linear, exp and exp2 with the scene's parameters
    (the scene's own mode drawn bold), as the lecture's "Fog curves" slide."""
    fog = scene.settings.fog
    z0, z1 = fogtables.table_range(scene.camera, fog)
    z = np.linspace(0, z1, 2000)
    fig, ax = _subplots(figsize=(7, 4), dpi=120)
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


# ------------------------------------------------------------------------------------------------
# clshade report
# ------------------------------------------------------------------------------------------------

def error_vs_time(rows, front_rms, front_max, scene: SceneBuffers, path: str):
    """Log-log error against median frame time, the Pareto front drawn: RMS error on the left,
    maximum error on the right. Each point carries its row number in report.md (rows sorted by
    time), and the key on the right names every configuration."""
    fig = _figure(figsize=(15, 5.8), dpi=110)
    grid = fig.add_gridspec(1, 3, width_ratios=[1, 1, 0.55])
    axes = [fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])]
    colors = {"flat": "tab:red", "gouraud": "tab:orange", "phong": "tab:blue", "authored": "tab:green",
              "samples": "tab:purple", "transparency": "tab:brown"}    # the last two: edges' / layers' error
    number = {r["config"]: i + 1 for i, r in enumerate(rows)}
    on_front = {r["config"] for r in front_rms}
    for ax, key, front, title in ((axes[0], "error_rms", front_rms, "RMS error"),
                                  (axes[1], "error_max", front_max, "maximum error")):
        for r in rows:
            marker = "s" if r["precision"] == "double" else ("^" if not r["specialize"] else "o")
            x, y = r["frame_median_ms"], max(r[key], 1e-3)
            ax.scatter(x, y, color=colors.get(r["shading"], "k"), marker=marker, s=40, zorder=3,
                       edgecolors="k" if r["config"] in {f["config"] for f in front} else "none", linewidths=1.2)
            ax.annotate(str(number[r["config"]]), (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.step([r["frame_median_ms"] for r in front], [max(r[key], 1e-3) for r in front], where="post",
                color="k", lw=1.2, alpha=0.7, zorder=2)
        ax.axhline(1.0, color="0.5", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.FormatStrFormatter("%g"))   # few decades: label them
        ax.tick_params(axis="x", which="minor", labelsize=7)
        ax.set_xlabel("median warm frame time (ms)")
        ax.set_ylabel(f"{title} (8-bit steps)")
        ax.set_title(f"{title}; black line: Pareto front, dotted: one step", fontsize=9)
        ax.grid(True, which="both", alpha=0.25)
    handles = [Line2D([], [], color=c, marker="o", ls="", label=k) for k, c in colors.items()
               if any(r["shading"] == k for r in rows)]
    handles += [Line2D([], [], color="k", marker=m, ls="", label=l)
                for m, l in (("o", "single, specialised"), ("s", "double"), ("^", "generic kernels"))]
    key_ax = fig.add_subplot(grid[0, 2])
    key_ax.set_axis_off()
    key_ax.legend(handles=handles, fontsize=7, loc="lower left")
    text = "\n".join(f"{number[r['config']]:>2}  {r['config']}" + ("  *" if r["config"] in on_front else "") for r in rows)
    key_ax.text(0, 1, text + "\n\n*  on the RMS Pareto front", va="top", ha="left", family="monospace",
                fontsize=max(5.5, min(8, 190 / max(len(rows), 1))), transform=key_ax.transAxes)
    fig.suptitle(f"Error against run time: {scene.source}  ({scene.settings.width}x{scene.settings.height}, "
                 f"{scene.num_triangles} triangles)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="png")


def error_heat_map(image, exact, covered, title: str, path: str):
    """The configuration's image beside its per-pixel error (largest channel, 8-bit steps)."""
    err = np.abs(image[..., :3].astype(np.float64) - exact * 255.0).max(axis=-1)
    err = np.where(covered, err, np.nan)
    h, w = covered.shape
    fig, axes = _subplots(1, 2, figsize=(11, 11 * h / (2 * w) + 0.8), dpi=110)
    axes[0].imshow(image[..., :3])
    axes[0].set_title(title, fontsize=9)
    im = axes[1].imshow(err, cmap="magma", vmin=0, vmax=max(1.0, float(np.nanmax(err)) if covered.any() else 1.0))
    axes[1].set_title("error against the exact image (8-bit steps)", fontsize=9)
    for ax in axes:
        ax.set_axis_off()
    fig.colorbar(im, ax=axes[1], fraction=0.046, pad=0.02)
    fig.tight_layout()
    fig.savefig(path, format="png")


def tessellation(rows, path: str):
    """Gouraud's and Phong's error and time against triangle size in pixels."""
    fig, axes = _subplots(1, 2, figsize=(11, 4.2), dpi=110)
    for mode, color in (("gouraud", "tab:orange"), ("phong", "tab:blue")):
        sel = [r for r in rows if r["shading"] == mode]
        x = [r["pixels_per_triangle"] for r in sel]
        axes[0].plot(x, [max(r["error_max"], 1e-3) for r in sel], "o-", color=color, label=f"{mode}: max")
        axes[0].plot(x, [max(r["error_rms"], 1e-3) for r in sel], "o--", color=color, alpha=0.6,
                     label=f"{mode}: RMS")
        axes[1].plot(x, [r["frame_median_ms"] for r in sel], "o-", color=color, label=mode)
    for ax in axes:
        ax.set_xscale("log")
        ax.invert_xaxis()
        ax.axvline(1.0, color="0.5", ls=":", lw=1)
        ax.set_xlabel("mean screen area of a front-facing triangle, pixels (smaller to the right)")
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8)
    axes[0].set_yscale("log")
    axes[0].axhline(1.0, color="0.5", ls=":", lw=1)
    axes[0].set_ylabel("error against exact Phong (8-bit steps)")
    axes[1].set_ylabel("median frame time (ms)")
    fig.suptitle("Tessellation sweep: is Gouraud as good as Phong once triangles are smaller than pixels?",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="png")
