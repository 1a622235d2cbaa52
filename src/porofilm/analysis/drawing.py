"""Matplotlib drawings of the report's figures (Agg backend, no display).

Each ``draw_*`` function takes the numbers from ``porofilm.analysis.figure_data`` and returns
a Figure; ``save_figure`` writes it as PNG and PDF. Colour maps are perceptually uniform with
monotone lightness (cividis, grey), and lines differ by style and marker as well as colour,
so the figures print in greyscale.
"""

from __future__ import annotations

import textwrap
from contextlib import contextmanager
from itertools import cycle
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from porofilm.analysis.describe import FAMILY_VARIABLES, StudyLabels  # noqa: E402
from porofilm.analysis.figure_data import DensityData, DesignSpaceData, SweepData  # noqa: E402
from porofilm.analysis.findings import format_number  # noqa: E402

FAMILY_LABELS = StudyLabels(
    objective="N_bio", objective_axis=r"$N_\mathrm{bio}$ (particles in the objective region)",
    objective_text="N_bio (particles in the objective region)",
    variables={name: (f"{words} {symbol}", short) for name, (words, symbol, short) in FAMILY_VARIABLES.items()},
    description="scaffold family study", unit="particles", maximize=True)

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


def _labels(labels: StudyLabels | None) -> StudyLabels:
    return labels if labels is not None else FAMILY_LABELS


def _axis_int(ax, axis: str = "x") -> None:
    (ax.xaxis if axis == "x" else ax.yaxis).set_major_locator(MaxNLocator(integer=True))


def _no_data(ax, text: str, width: int = 30) -> None:
    ax.text(0.5, 0.5, "\n".join(textwrap.wrap(text, width)), transform=ax.transAxes, ha="center",
            va="center", fontsize=9, color="0.25")
    ax.set_xticks([])
    ax.set_yticks([])


def _map_panel(ax, data: DesignSpaceData, n_range, d_range, vmin, vmax, marker_size, labels: StudyLabels):
    s = data.surface
    n_edges = np.concatenate([s.n_values - 0.5, [s.n_values[-1] + 0.5]])
    d_step = s.d_values[1] - s.d_values[0]
    d_edges = np.concatenate([s.d_values - d_step / 2, [s.d_values[-1] + d_step / 2]])
    mesh = ax.pcolormesh(n_edges, d_edges, data.normalized_mean.T, cmap=MAP, vmin=vmin, vmax=vmax,
                         shading="flat", rasterized=True)
    for (label, n, d), style in zip(data.batches, BATCH_STYLES):
        inside = (n >= n_range[0]) & (n <= n_range[1]) & (d >= d_range[0]) & (d <= d_range[1])
        ax.scatter(n[inside], d[inside], s=marker_size, linewidths=0.6, label=label, clip_on=False,
                   marker=style["marker"], facecolors=style["facecolor"], edgecolors=style["edgecolor"],
                   zorder=3)
    ax.set_xlim(*n_range)
    ax.set_ylim(*d_range)
    _axis_int(ax)
    ax.set_xlabel(labels.axis("n_unit"))
    ax.set_ylabel(labels.axis("d_bar"))
    return mesh


def design_space_colour_limits(data: DesignSpaceData) -> tuple[float, float]:
    """Colour range of figure 1: from the 5th percentile of the normalized posterior mean up
    to the best sampled objective over the normalizer (a maximizing study), or from the best
    sampled objective up to the 95th percentile (a minimizing one), so that GP overshoot next
    to cliffs in the objective saturates instead of washing out the map (the colour bar shows
    both ends as extended)."""
    values = data.normalized_mean
    best = data.best_objective / data.normalizer
    if data.maximize:
        return min(float(np.percentile(values, 5)), best - 1e-6), best
    return best, max(float(np.percentile(values, 95)), best + 1e-6)


def draw_design_space(data: DesignSpaceData, labels: StudyLabels | None = None):
    """Figure 1: the (normalized) GP posterior mean with the sampled batches, and a zoom on
    the target region or, where no sample lies in it, on the last trials."""
    labels = _labels(labels)
    with figure_style():
        fig, (ax_map, ax_zoom) = plt.subplots(1, 2, figsize=(7.6, 3.7), layout="constrained",
                                              gridspec_kw={"width_ratios": [1.2, 1]})
        vmin, vmax = design_space_colour_limits(data)
        b, t = data.bounds, data.target
        mesh = _map_panel(ax_map, data, (b.n_min - 0.5, b.n_max + 0.5), (b.d_min, b.d_max),
                          vmin, vmax, 11, labels)
        if t is not None:
            ax_map.add_patch(Rectangle((t.n_lo - 0.5, t.d_lo), t.n_hi - t.n_lo + 1, t.d_hi - t.d_lo,
                                       fill=False, linestyle="--", linewidth=1.3, edgecolor="white"))
        ax_map.set_title(f"(a) GP posterior mean, {data.study}", loc="left")
        n_zoom, d_zoom, title = data.zoom
        if n_zoom is None:
            _no_data(ax_zoom, title)
            ax_zoom.set_title("(b) zoom", loc="left")
            for side in ("left", "bottom"):
                ax_zoom.spines[side].set_visible(False)
        else:
            _map_panel(ax_zoom, data, n_zoom, d_zoom, vmin, vmax, 20, labels)
            ax_zoom.set_title(title, loc="left")
        colourbar = fig.colorbar(mesh, ax=[ax_map, ax_zoom], pad=0.02, fraction=0.05, extend="both")
        colourbar.set_label(f"GP mean / mean sampled {labels.objective}" if data.normalizer != 1.0
                            else f"GP mean of {labels.objective}")
        fig.legend(*ax_map.get_legend_handles_labels(), loc="outside lower center", ncol=3,
                   frameon=False, title="sampled designs", title_fontsize=8.5, markerscale=1.6)
    return fig


def draw_sampling_density(data: DensityData, labels: StudyLabels | None = None):
    """Figure 2: share of samples per design-space bin, in percent."""
    labels = _labels(labels)
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.4, 3.4))
        mesh = ax.pcolormesh(data.n_edges, data.d_edges, data.percent.T, cmap="Greys", vmin=0,
                             shading="flat")
        ax.set_xlabel(labels.axis("n_unit") + (" (before flooring)" if data.continuous else ", bin [n, n + 1)"))
        _axis_int(ax)
        ax.set_ylabel(labels.axis("d_bar"))
        ax.set_title(f"sampling density, {data.study}")
        fig.colorbar(mesh, ax=ax, pad=0.02).set_label("share of samples (%)")
    return fig


def draw_histories(histories, by_acquisition: dict[str, np.ndarray], labels: list[StudyLabels] | None = None):
    """Figure 3a-b: objective against iteration, one panel per study with its running best
    (in the study's direction), and box plots of the sampled objectives per acquisition.
    histories: (study, iteration, objective, best so far) per study; labels: per study."""
    labels = labels or [FAMILY_LABELS] * len(histories)
    with figure_style():
        rows = len(histories)
        mosaic = [[f"h{k}", "box"] for k in range(rows)]
        fig = plt.figure(layout="constrained", figsize=(7.2, 1.5 + 1.5 * rows))
        axes = fig.subplot_mosaic(mosaic, width_ratios=[2.2, 1], sharex=False)
        handles = None
        for k, ((name, iteration, values, best), lab, (colour, _, _)) in enumerate(
                zip(histories, labels, _styles())):
            ax = axes[f"h{k}"]
            ax.plot(iteration, values, color=colour, linewidth=0.7, marker=".", markersize=2.5,
                    label="sampled")
            ax.plot(iteration, best, color="black", linestyle="--", linewidth=1.1,
                    label=f"best so far (running {'maximum' if lab.maximize else 'minimum'})")
            ax.set_title(name, loc="left", fontsize=9.5)
            ax.set_ylabel(lab.objective_axis if rows == 1 else lab.objective, fontsize=9)
            _axis_int(ax)
            if k < rows - 1:
                ax.tick_params(labelbottom=False)
            if k == 0:
                handles = ax.get_legend_handles_labels()
        if rows > 1:
            for k in range(1, rows):
                axes[f"h{k}"].sharex(axes["h0"])
        axes[f"h{rows - 1}"].set_xlabel("iteration")
        fig.legend(*handles, loc="outside upper center", ncol=2, frameon=False)
        ax_b = axes["box"]
        keys = list(by_acquisition)
        ax_b.boxplot([by_acquisition[k] for k in keys], tick_labels=keys, widths=0.55,
                     medianprops={"color": "black"}, flierprops={"marker": ".", "markersize": 3})
        names = {lab.objective_axis for lab in labels}
        ax_b.set_ylabel(names.pop() if len(names) == 1 else "objective", fontsize=9)
        ax_b.set_xlabel("acquisition")
        ax_b.tick_params(axis="x", rotation=20)
    return fig


def draw_design_strip(name: str, strip: np.ndarray, labels: StudyLabels | None = None):
    """Figure 3c: normalized design variables against iteration as a heat strip."""
    labels = _labels(labels)
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(7.2, 1.5))
        n = strip.shape[1]
        mesh = ax.pcolormesh(np.arange(n + 1) + 0.5, np.arange(3), strip, cmap=MAP, vmin=0, vmax=1,
                             shading="flat", rasterized=True)
        ax.set_yticks([0.5, 1.5], [labels.short("n_unit"), labels.short("d_bar")])
        ax.set_xlabel("iteration")
        _axis_int(ax)
        ax.set_title(f"normalized design variables, {name}")
        fig.colorbar(mesh, ax=ax, pad=0.01, aspect=8).set_label("scaled to bounds")
    return fig


def draw_target_efficiency(rows: list[dict]):
    """Figure 4: last-window samples in the target region against the uniform expectation;
    each study's bar carries "observed / expected" and the change in percent."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(max(3.6, 1.5 * len(rows) + 1.6), 3.2))
        x = np.arange(len(rows))
        observed = [r["observed"] for r in rows]
        expected = [r["expected_uniform"] for r in rows]
        ax.bar(x - 0.18, observed, 0.36, color="0.25", label="study")
        ax.bar(x + 0.18, expected, 0.36, color="white", edgecolor="black", hatch="//",
               label="uniform grid")
        for xi, r in zip(x, rows):
            ax.annotate(f"{r['observed']} / {format_number(r['expected_uniform'], 3)}\n"
                        f"{r['improvement_percent']:+.1f} %", (xi, max(r["observed"], r["expected_uniform"])),
                        textcoords="offset points", xytext=(0, 3), ha="center", va="bottom", fontsize=8)
        ax.set_xticks(x, [r["study"] for r in rows], rotation=15)
        ax.set_ylim(0, 1.3 * max(max(observed), max(expected), 1))
        _axis_int(ax, "y")
        ax.set_ylabel("samples in the target region\n(of the last " +
                      ", ".join(sorted({str(r["window"]) for r in rows})) + ")")
        fig.legend(*ax.get_legend_handles_labels(), loc="outside upper center", ncol=2, frameon=False)
    return fig


def draw_characterization(data: SweepData, labels: StudyLabels | None = None):
    """Figure 5: simulated objective along a sweep (mean and spread) over the GP surface."""
    labels = _labels(labels)
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.2, 3.4))
        if data.gp_values is not None:
            ax.plot(data.gp_values, data.gp_mean, color="0.45", linestyle="--", linewidth=1.2,
                    label="GP posterior mean")
        ax.scatter(*data.points, s=9, color="0.6", marker=".", label="runs")
        ax.errorbar(data.values, data.mean, yerr=data.std, color="black", marker="o", markersize=4,
                    linestyle="-", linewidth=1, capsize=2.5, label="simulated mean")
        fixed = ", ".join(f"{labels.short(k)} = {v:g}" for k, v in data.fixed.items())
        ax.set_xlabel(labels.axis(data.sweep))
        if data.sweep == "n_unit":
            _axis_int(ax)
        ax.set_ylabel(labels.objective_axis, fontsize=9)
        ax.set_title(f"{data.study} ({fixed})", fontsize=9)
        fig.legend(*ax.get_legend_handles_labels(), loc="outside upper center", ncol=3, frameon=False)
    return fig


def draw_best_designs(table: dict, labels: StudyLabels | None = None):
    """Figure 6: best design of each family against unconfined growth, bars from zero, error
    bars (sample standard deviation) only where a bar holds more than one run, n printed."""
    labels = _labels(labels)
    with figure_style():
        rows = table["rows"]
        bars_data = [(f"{r['family']}\n{labels.short('n_unit')} {r['n_unit']}, "
                      f"{labels.short('d_bar')} {r['d_bar']:.3g}",
                      r["replicates_mean"], r["replicates_std"], r["replicates_n"], "") for r in rows]
        if table["unconfined"] is not None:
            u = table["unconfined"]
            bars_data.append(("unconfined", u["mean"], u["std"], u["n"], "//"))
        fig, ax = plt.subplots(layout="constrained", figsize=(max(3.4, 1.35 * len(bars_data) + 1.2), 3.3))
        x = np.arange(len(bars_data))
        means = [b[1] for b in bars_data]
        spreads = [b[2] if b[3] > 1 and b[2] is not None else 0.0 for b in bars_data]
        bars = ax.bar(x, means, 0.6, color="0.55", edgecolor="black")
        for xi, bar, (_, mean, _, n, hatch), spread in zip(x, bars, bars_data, spreads):
            bar.set_hatch(hatch)
            if hatch:
                bar.set_facecolor("white")
            if n > 1:
                ax.errorbar(xi, mean, yerr=spread, color="black", capsize=3, linewidth=1)
            ax.annotate(f"{format_number(mean)}\nn = {n}", (xi, mean + spread), textcoords="offset points",
                        xytext=(0, 3), ha="center", va="bottom", fontsize=8)
        ax.set_xticks(x, [b[0] for b in bars_data])
        ax.set_ylabel(labels.objective_axis, fontsize=9)
        high = max([m + s for m, s in zip(means, spreads)] + [1.0])
        ax.set_ylim(0.0, 1.25 * high)
    return fig


def draw_particle_histories(histories, dt_s: float | None = None):
    """Figure 7a: total particles (HET + EPS) against step; ``dt_s``: the runs' time step (s)
    where they share one."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.6, 3.4))
        for (label, step, total), (colour, style, _) in zip(histories, _styles()):
            ax.plot(step, total, color=colour, linestyle=style, linewidth=1.2, label=label)
        ax.set_xlabel(f"step ({format_number(dt_s)} s each)" if dt_s else "step")
        ax.set_ylabel("total particles (HET + EPS)")
        _axis_int(ax)
        _axis_int(ax, "y")
        fig.legend(*ax.get_legend_handles_labels(), loc="outside upper center", ncol=1, frameon=False,
                   fontsize=7.5)
    return fig


def draw_z_profiles(profiles):
    """Figure 7b: particle counts in the z slices at the chosen step."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.6, 3.4))
        for (label, step, centres, counts), (colour, style, _) in zip(profiles, _styles()):
            ax.plot(counts, centres * 1e6, color=colour, linestyle=style, linewidth=1.2,
                    label=f"{label}, step {step}")
        ax.set_xlabel("particles per z slice")
        ax.set_ylabel(r"height $z$ ($\mu$m)")
        _axis_int(ax)
        fig.legend(*ax.get_legend_handles_labels(), loc="outside upper center", ncol=1, frameon=False,
                   fontsize=7.5)
    return fig


def _objective_axis(name: str, direction: str) -> str:
    return f"{name} ({'more' if direction == 'maximize' else 'less'} is better)"


def draw_front(data, slices: dict):
    """The front of a study of several objectives (the first two objectives): every trial,
    the feasible non-dominated ones joined and numbered, the single-objective optimum (star)
    and the trials dominating it (ringed); beside it, each numbered design cut by a plane
    (``slices``: front index -> :class:`~porofilm.analysis.front.DesignSlice`)."""
    shown = [i for i in data.front if i in slices]
    columns = 3 if len(shown) > 6 else 2
    rows = max(1, -(-len(shown) // columns))
    with figure_style():
        fig = plt.figure(layout="constrained", figsize=(4.6 + 1.5 * columns, max(3.8, 1.55 * rows)))
        grid = fig.add_gridspec(rows, 1 + columns, width_ratios=[3.0] + [1.0] * columns)
        ax = fig.add_subplot(grid[:, 0])
        x, y = data.values[:, 0], data.values[:, 1]
        if not data.feasible.all():
            ax.scatter(x[~data.feasible], y[~data.feasible], marker="x", color="0.6", s=18,
                       label="violates a constraint")
        ax.scatter(x[data.feasible], y[data.feasible], marker="o", facecolor="white", edgecolor="0.45", s=18,
                   label="evaluated")
        ax.plot(x[data.front], y[data.front], color=COLOURS[0], marker="o", linewidth=1.2, markersize=5,
                drawstyle="steps-post" if data.directions[0] != data.directions[1] else "default",
                label="front")
        for label, i in enumerate(data.front, start=1):
            ax.annotate(str(label), (x[i], y[i]), textcoords="offset points", xytext=(4, 4), fontsize=7.5)
        if data.optimum is not None and np.all(np.isfinite(data.optimum.values[:2])):
            ax.scatter(*data.optimum.values[:2], marker="*", s=120, color=COLOURS[1], zorder=5,
                       label=f"optimum of {data.optimum.study}")
            if data.dominating.size:
                ax.scatter(x[data.dominating], y[data.dominating], s=80, facecolor="none", edgecolor=COLOURS[1],
                           linewidth=1.2, label="dominates that optimum")
        ax.set_xlabel(_objective_axis(data.names[0], data.directions[0]))
        ax.set_ylabel(_objective_axis(data.names[1], data.directions[1]))
        ax.legend(loc="best", fontsize=7.5)
        for k, i in enumerate(shown):
            cut = slices[i]
            small = fig.add_subplot(grid[k // columns, 1 + k % columns])
            small.imshow(np.where(cut.solid, 0.62, 1.0), cmap="gray", vmin=0, vmax=1, origin="lower",
                         extent=cut.extent_um, interpolation="nearest")
            label = list(data.front).index(i) + 1
            small.set_title(f"{label}: {format_number(x[i])}, {format_number(y[i])}", fontsize=7.5)
            small.set_xticks([])
            small.set_yticks([])
    return fig


def draw_hypervolume(data):
    """The hypervolume of the feasible trials so far against evaluations."""
    with figure_style():
        fig, ax = plt.subplots(layout="constrained", figsize=(4.6, 3.2))
        ax.plot(np.arange(1, len(data.hypervolume) + 1), data.hypervolume, color=COLOURS[0], linewidth=1.4)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("hypervolume")
        _axis_int(ax)
    return fig
