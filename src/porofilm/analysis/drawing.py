"""Matplotlib drawings of the report's figures (Agg backend, no display).

Each ``draw_*`` function takes the numbers from ``porofilm.analysis.figure_data`` and returns
a Figure; ``save_figure`` writes it as PNG and PDF. Colour maps are perceptually uniform with
monotone lightness (cividis, grey), and lines differ by style and marker as well as colour,
so the figures print in greyscale.
"""

from __future__ import annotations

from contextlib import contextmanager
from itertools import cycle
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from porofilm.analysis.figure_data import DensityData, DesignSpaceData, SweepData  # noqa: E402

STYLE = {
    "font.size": 10,
    "axes.labelsize": 10.5,
    "axes.titlesize": 10.5,
    "legend.fontsize": 8.5,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "savefig.bbox": "tight",
    "pdf.fonttype": 42,
}
MAP = "cividis"
LINE_STYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P")
COLOURS = ("#1b3a6b", "#c1632f", "#5a8f3d", "#7b4a9e", "#444444", "#b8860b")
BATCH_STYLES = (
    {"marker": "o", "facecolor": "white", "edgecolor": "black"},
    {"marker": "s", "facecolor": "0.55", "edgecolor": "black"},
    {"marker": "^", "facecolor": "black", "edgecolor": "white"},
)
N_LABEL = r"unit cells per side $N_\mathrm{unit}$"
D_LABEL = r"size ratio $\bar{D}$"
BIO_LABEL = r"$N_\mathrm{bio}$ (particles in objective region)"


@contextmanager
def figure_style():
    with plt.rc_context(STYLE):
        yield


def save_figure(figure, out_dir: Path, stem: str) -> dict[str, str]:
    """Write ``stem.png`` (200 dpi) and ``stem.pdf`` into out_dir; returns their names."""
    out_dir.mkdir(parents=True, exist_ok=True)
    figure.savefig(out_dir / f"{stem}.png", dpi=200, bbox_inches="tight")
    figure.savefig(out_dir / f"{stem}.pdf", bbox_inches="tight")
    plt.close(figure)
    return {"png": f"{stem}.png", "pdf": f"{stem}.pdf"}


def _styles():
    return zip(cycle(COLOURS), cycle(LINE_STYLES), cycle(MARKERS))


def _map_panel(ax, data: DesignSpaceData, n_range, d_range, vmin, vmax, marker_size):
    s = data.surface
    n_edges = np.concatenate([s.n_values - 0.5, [s.n_values[-1] + 0.5]])
    d_step = s.d_values[1] - s.d_values[0]
    d_edges = np.concatenate([s.d_values - d_step / 2, [s.d_values[-1] + d_step / 2]])
    mesh = ax.pcolormesh(n_edges, d_edges, data.normalized_mean.T, cmap=MAP, vmin=vmin, vmax=vmax,
                         shading="flat", rasterized=True)
    for (label, n, d), style in zip(data.batches, BATCH_STYLES):
        inside = (n >= n_range[0]) & (n <= n_range[1]) & (d >= d_range[0]) & (d <= d_range[1])
        ax.scatter(n[inside], d[inside], s=marker_size, linewidths=0.6, label=label,
                   marker=style["marker"], facecolors=style["facecolor"], edgecolors=style["edgecolor"])
    ax.set_xlim(*n_range)
    ax.set_ylim(*d_range)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel(N_LABEL)
    ax.set_ylabel(D_LABEL)
    return mesh


def design_space_colour_limits(data: DesignSpaceData) -> tuple[float, float]:
    """Colour range of figure 1: from the 5th percentile of the normalized posterior mean up
    to the best sampled objective over the mean, so that GP overshoot next to cliffs in the
    objective saturates instead of washing out the map (the colour bar shows both ends as
    extended)."""
    values = data.normalized_mean
    vmax = data.best_objective / (data.mean_objective or 1.0)
    vmin = min(float(np.percentile(values, 5)), vmax - 1e-6)
    return vmin, vmax


def draw_design_space(data: DesignSpaceData):
    """Figure 1: the normalized GP posterior mean with the sampled batches, and a zoom on
    the target region."""
    with figure_style():
        fig, (ax_map, ax_zoom) = plt.subplots(1, 2, figsize=(7.6, 3.7), layout="constrained",
                                              gridspec_kw={"width_ratios": [1.2, 1]})
        vmin, vmax = design_space_colour_limits(data)
        b, t = data.bounds, data.target
        mesh = _map_panel(ax_map, data, (b.n_min - 0.5, b.n_max + 0.5), (b.d_min, b.d_max),
                          vmin, vmax, 11)
        ax_map.add_patch(Rectangle((t.n_lo - 0.5, t.d_lo), t.n_hi - t.n_lo + 1, t.d_hi - t.d_lo,
                                   fill=False, linestyle="--", linewidth=1.3, edgecolor="white"))
        ax_map.set_title(f"(a) GP posterior mean, {data.study}", loc="left")
        n_zoom = (max(t.n_lo, b.n_min) - 0.5, min(t.n_hi, b.n_max) + 0.5)
        d_zoom = (max(t.d_lo, b.d_min), min(t.d_hi, b.d_max))
        _map_panel(ax_zoom, data, n_zoom, d_zoom, vmin, vmax, 20)
        ax_zoom.set_title("(b) target design region", loc="left")
        colourbar = fig.colorbar(mesh, ax=[ax_map, ax_zoom], pad=0.02, fraction=0.05, extend="both")
        colourbar.set_label(r"GP mean / mean sampled $N_\mathrm{bio}$")
        fig.legend(*ax_map.get_legend_handles_labels(), loc="outside lower center", ncol=3,
                   frameon=False, title="sampled designs", title_fontsize=8.5, markerscale=1.6)
    return fig


def draw_sampling_density(data: DensityData):
    """Figure 2: share of samples per design-space bin, in percent."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.4, 3.4))
        mesh = ax.pcolormesh(data.n_edges, data.d_edges, data.percent.T, cmap="Greys", vmin=0,
                             shading="flat")
        ax.set_xlabel(N_LABEL + r" (before flooring)")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel(D_LABEL)
        ax.set_title(f"sampling density, {data.study}")
        fig.colorbar(mesh, ax=ax, pad=0.02).set_label("share of samples (%)")
    return fig


def draw_histories(histories, by_acquisition: dict[str, np.ndarray]):
    """Figure 3a-b: objective against iteration, one panel per study with its running best,
    and box plots of the sampled objectives per acquisition."""
    with figure_style():
        rows = len(histories)
        mosaic = [[f"h{k}", "box"] for k in range(rows)]
        fig = plt.figure(layout="constrained", figsize=(7.2, 1.2 + 1.5 * rows))
        axes = fig.subplot_mosaic(mosaic, width_ratios=[2.2, 1], sharex=False)
        for k, ((name, iteration, values), (colour, _, _)) in enumerate(zip(histories, _styles())):
            ax = axes[f"h{k}"]
            ax.plot(iteration, values, color=colour, linewidth=0.7, marker=".", markersize=2.5,
                    label="sampled")
            ax.plot(iteration, np.maximum.accumulate(values), color="black", linestyle="--",
                    linewidth=1.1, label="best so far")
            ax.set_title(name, loc="left", fontsize=9.5)
            ax.set_ylabel(r"$N_\mathrm{bio}$")
            if k < rows - 1:
                ax.tick_params(labelbottom=False)
            if k == 0:
                ax.legend(frameon=False, loc="lower right", ncol=2)
        if rows > 1:
            for k in range(1, rows):
                axes[f"h{k}"].sharex(axes["h0"])
        axes[f"h{rows - 1}"].set_xlabel("iteration")
        ax_b = axes["box"]
        labels = list(by_acquisition)
        ax_b.boxplot([by_acquisition[k] for k in labels], tick_labels=labels, widths=0.55,
                     medianprops={"color": "black"}, flierprops={"marker": ".", "markersize": 3})
        ax_b.set_ylabel(r"$N_\mathrm{bio}$ (particles)")
        ax_b.set_xlabel("acquisition")
        ax_b.tick_params(axis="x", rotation=20)
    return fig


def draw_design_strip(name: str, strip: np.ndarray):
    """Figure 3c: normalized design variables against iteration as a heat strip."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(7.2, 1.5))
        n = strip.shape[1]
        mesh = ax.pcolormesh(np.arange(n + 1) + 0.5, np.arange(3), strip, cmap=MAP, vmin=0, vmax=1,
                             shading="flat", rasterized=True)
        ax.set_yticks([0.5, 1.5], [r"$N_\mathrm{unit}$", r"$\bar{D}$"])
        ax.set_xlabel("iteration")
        ax.set_title(f"normalized design variables, {name}")
        fig.colorbar(mesh, ax=ax, pad=0.01, aspect=8).set_label("scaled to bounds")
    return fig


def draw_target_efficiency(rows: list[dict]):
    """Figure 4: last-window samples in the target region against the uniform expectation."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(max(3.2, 1.3 * len(rows) + 1.6), 3.0))
        x = np.arange(len(rows))
        observed = [r["observed"] for r in rows]
        expected = [r["expected_uniform"] for r in rows]
        ax.bar(x - 0.18, observed, 0.36, color="0.25", label="study")
        ax.bar(x + 0.18, expected, 0.36, color="white", edgecolor="black", hatch="//",
               label="uniform grid")
        for xi, r in zip(x, rows):
            ax.text(xi - 0.18, r["observed"], f"{r['improvement_percent']:+.2f} %", ha="center",
                    va="bottom", fontsize=8)
        ax.set_xticks(x, [r["study"] for r in rows], rotation=15)
        ax.set_ylabel(f"of the last {rows[0]['window']} samples\nin the target region")
        ax.legend(frameon=False, loc="upper right", bbox_to_anchor=(1.0, 1.15), ncol=2)
    return fig


def draw_characterization(data: SweepData):
    """Figure 5: simulated objective along a sweep (mean and spread) over the GP surface."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.2, 3.1))
        if data.gp_values is not None:
            ax.plot(data.gp_values, data.gp_mean, color="0.45", linestyle="--", linewidth=1.2,
                    label="GP posterior mean")
        ax.scatter(*data.points, s=9, color="0.6", marker=".", label="runs")
        ax.errorbar(data.values, data.mean, yerr=data.std, color="black", marker="o", markersize=4,
                    linestyle="-", linewidth=1, capsize=2.5, label="simulated mean")
        fixed = ", ".join(f"{k} = {v:g}" for k, v in data.fixed.items())
        ax.set_xlabel(N_LABEL if data.sweep == "n_unit" else D_LABEL)
        ax.set_ylabel(BIO_LABEL)
        ax.set_title(f"{data.study} ({fixed})")
        ax.legend(frameon=False)
    return fig


def draw_best_designs(table: dict):
    """Figure 6: best design of each family against unconfined growth."""
    with figure_style():
        rows = table["rows"]
        labels = [f"{r['family']}\nN={r['n_unit']}, D={r['d_bar']:.3g}" for r in rows]
        means = [r["replicates_mean"] for r in rows]
        spreads = [r["replicates_std"] or 0.0 for r in rows]
        hatches = ["" for _ in rows]
        if table["unconfined"] is not None:
            labels.append("unconfined")
            means.append(table["unconfined"]["mean"])
            spreads.append(table["unconfined"]["std"] or 0.0)
            hatches.append("//")
        fig, ax = plt.subplots(layout="constrained", figsize=(max(3.4, 1.25 * len(labels) + 1.2), 3.1))
        x = np.arange(len(labels))
        bars = ax.bar(x, means, 0.6, yerr=spreads, capsize=3, color="0.55", edgecolor="black")
        for bar, hatch in zip(bars, hatches):
            bar.set_hatch(hatch)
            if hatch:
                bar.set_facecolor("white")
        ax.set_xticks(x, labels)
        ax.set_ylabel(BIO_LABEL)
        low = min(m - s for m, s in zip(means, spreads))
        high = max(m + s for m, s in zip(means, spreads))
        # a truncated axis (as the paper's) only when every bar stays well above it
        bottom = 0.9 * low if low > 0.5 * high else 0.0
        ax.set_ylim(max(0.0, bottom), 1.08 * high)
        for xi, mean in zip(x, means):
            ax.annotate(f"{mean:.0f}", (xi, mean), textcoords="offset points", xytext=(0, 3),
                        ha="center", fontsize=8)
    return fig


def draw_particle_histories(histories):
    """Figure 7a: total particles (HET + EPS) against step."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.4, 3.1))
        for (label, step, total), (colour, style, _) in zip(histories, _styles()):
            ax.plot(step, total, color=colour, linestyle=style, linewidth=1.2, label=label)
        ax.set_xlabel("step (10 s each)")
        ax.set_ylabel("total particles (HET + EPS)")
        ax.legend(frameon=False, fontsize=7.5)
    return fig


def draw_z_profiles(profiles):
    """Figure 7b: particle counts in the z slices at the chosen step."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.4, 3.1))
        for (label, step, centres, counts), (colour, style, _) in zip(profiles, _styles()):
            ax.plot(counts, centres * 1e6, color=colour, linestyle=style, linewidth=1.2,
                    label=f"{label}, step {step}")
        ax.set_xlabel("particles per z slice")
        ax.set_ylabel(r"height $z$ ($\mu$m)")
        ax.legend(frameon=False, fontsize=7.5)
    return fig
