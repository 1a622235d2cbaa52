"""The report page: one self-contained HTML file (images inlined, no network) that shows
the statistics of stats.json as tables and every figure, with links to its PNG and PDF."""

from __future__ import annotations

import base64
from html import escape
from pathlib import Path

from porofilm.analysis.findings import format_number

SECTIONS = (
    ("design", "Design space"),
    ("history", "Sampling history"),
    ("front", "Several objectives: the Pareto front"),
    ("characterization", "Characterization"),
    ("best", "Best designs against unconfined growth"),
    ("runs", "Simulation outputs"),
)

CSS = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #111;
       line-height: 1.45; padding: 0 1em; }
.wide { overflow-x: auto; }
table { border-collapse: collapse; margin: 0.6em 0 1.4em; font-size: 0.85em; }
th, td { border-bottom: 1px solid #bbb; padding: 0.25em 0.7em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
figure { margin: 1.2em 0 2em; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #333; }
.gallery figure { display: inline-block; max-width: 48%; margin: 0.3em; }
section ul { padding-left: 1.2em; }
.note { font-size: 0.9em; color: #333; }
"""

# Sets data-images on <body> once every image has loaded, e.g. "ok 7/7"; a headless
# browser's dumped DOM shows it.
CHECK_SCRIPT = """
window.addEventListener('load', function () {
  var images = Array.prototype.slice.call(document.images);
  var decoded = images.filter(function (img) { return img.complete && img.naturalWidth > 0; });
  document.body.setAttribute('data-images',
    (decoded.length === images.length ? 'ok ' : 'broken ') + decoded.length + '/' + images.length);
});
"""


def _fmt(value, digits: int = 4) -> str:
    if isinstance(value, list):
        return ", ".join(_fmt(v, digits) for v in value)
    if isinstance(value, str):
        return escape(value)
    return escape(format_number(value, digits))


def _span(pair) -> str:
    return f"{format_number(pair[0])}-{format_number(pair[1])}"


def _table(headers: list[str], rows: list[list]) -> str:
    head = "".join(f"<th>{escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(v)}</td>" for v in row) + "</tr>" for row in rows)
    return f"<div class='wide'><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>"


def _img(path: Path, alt: str, scale: float = 0.5) -> str:
    """An <img> with the PNG inlined; figures are drawn at 200 dpi and shown at ``scale`` of
    their pixel width (about 100 dpi on screen)."""
    data = path.read_bytes()
    width = int.from_bytes(data[16:20], "big") if data[:8] == b"\x89PNG\r\n\x1a\n" else 0
    shown = f" width='{max(int(width * scale), 1)}'" if width else ""
    source = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    return f"<img alt='{escape(alt)}'{shown} src='{source}'>"


def _study_tables(stats: dict) -> str:
    parts = []
    rows = []
    run_studies = stats.get("run", {}).get("studies", {})
    for name, s in stats["studies"].items():
        best = s.get("best_trial", {})
        post = s.get("best_posterior_mean", {})
        objective = run_studies.get(name, {}).get("objective", {}).get("name", "objective")
        rows.append([name, s["family"], objective, s["direction"], s["acquisition"], s["n_complete"],
                     s["n_failed"], s["mean"], s["variance"], best.get("objective"), best.get("n_unit"),
                     best.get("d_bar"), post.get("value"), post.get("n_unit"), post.get("d_bar")])
    if rows:
        parts.append("<h3>Studies</h3>" + _table(
            ["study", "family", "objective", "direction", "acquisition", "complete", "failed", "mean",
             "variance (ddof 1)", "best", "best n_unit", "best d_bar", "best GP mean",
             "at n_unit", "at d_bar"], rows))
    grid_rows = [[n, s["max_posterior_mean_grid"]["value"], s["max_posterior_mean_grid"]["n_unit"],
                  s["max_posterior_mean_grid"]["d_bar"]]
                 for n, s in stats["studies"].items() if "max_posterior_mean_grid" in s]
    if grid_rows:
        parts.append("<p>Best GP posterior mean over the whole grid (highest, or lowest for a study "
                     "that minimizes; may overshoot next to cliffs in the sampled objective):</p>"
                     + _table(["study", "GP mean", "n_unit", "d_bar"], grid_rows))
    target_rows = [[n, _span(s["target_region"]["n_unit"]), _span(s["target_region"]["d_bar"]),
                    s["target_region"]["window"], s["target_region"]["observed"],
                    s["target_region"]["expected_uniform"], s["target_region"]["improvement_percent"]]
                   for n, s in stats["studies"].items() if "target_region" in s]
    notes = [f"{n}: {s['target_region']['note']}." for n, s in stats["studies"].items()
             if s.get("target_region", {}).get("note")]
    notes += [f"{n}: no target-region comparison; {s['target_region_note']}." for n, s in stats["studies"].items()
              if s.get("target_region_note")]
    bases = [f"{n}: {s['target_region']['basis']}." for n, s in stats["studies"].items() if "target_region" in s]
    if target_rows or notes:
        parts.append("<h3>Target-region efficiency</h3>")
    if target_rows:
        parts.append(_table(["study", "n_unit range", "d_bar range", "last samples", "in region",
                             "uniform expectation", "change (%)"], target_rows)
                     + "".join(f"<p class='note'>Target region of {escape(b)}</p>" for b in bases))
    parts.extend(f"<p class='note'>{escape(n)}</p>" for n in notes)
    if stats["comparisons"]:
        parts.append("<h3>Studies compared</h3>" + _table(
            ["study", "against", "variance higher (%)", "mean higher (%)", "best higher (%)"],
            [[c["study"], c["reference"], c["variance_higher_percent"], c["mean_higher_percent"],
              c["best_higher_percent"]] for c in stats["comparisons"]]))
    return "".join(parts)


def _best_table(stats: dict) -> str:
    table = stats.get("best_designs") or {}
    rows = [[r["family"], r["n_unit"], r["d_bar"], r["best"], r["replicates_mean"],
             r["replicates_std"], r["replicates_n"], r["replicates_seeds"],
             r.get("improvement_percent")] for r in table.get("rows", [])]
    unconfined = table.get("unconfined")
    if unconfined:
        rows.append(["unconfined", None, None, None, unconfined["mean"], unconfined["std"],
                     unconfined["n"], unconfined["seeds"], None])
    if not rows:
        return ""
    return _table(["family", "n_unit", "d_bar", "best N_bio", "mean", "std", "runs", "seeds",
                   "vs unconfined (%)"], rows)


def _characterization_table(stats: dict) -> str:
    rows = [[c["study"], c["sweep"], ", ".join(f"{k} = {v:g}" for k, v in c["fixed"].items()),
             c["values"], c["mean"], c["n_runs"], c["n_failed"]] for c in stats["characterization"]]
    if not rows:
        return ""
    return _table(["study", "sweep", "fixed", "values", "mean N_bio", "runs", "failed"], rows)


def _runs_table(stats: dict) -> str:
    rows = [[r["label"], r["summary"].get("n_bio"), r["final_particles"], r["summary"].get("steps"),
             r["summary"].get("wall_s")] for r in stats["runs"]]
    if not rows:
        return ""
    return _table(["run", "N_bio", "total particles at end", "steps", "wall time (s)"], rows)


def _growth_table(stats: dict) -> str:
    block = stats.get("growth_comparison")
    if not block:
        return ""
    cross = block["crossover"]
    design, reference = block["design_regions"], block["reference_regions"]
    rows = [[block["design"], design["n"], _fmt(design["material"]), _fmt(design["objective"]),
             _fmt(cross["design_total_at_end"])],
            ["unconfined", reference["n"], _fmt(reference["material"]), _fmt(reference["objective"]),
             _fmt(cross["reference_total_at_end"])]]
    ahead = cross["design_ahead_from"]
    note = (f"<p>The design's mean total is ahead of unconfined growth from step {ahead} on"
            + (f" (unconfined ahead or level until step {cross['reference_ahead_until']})"
               if cross["reference_ahead_until"] is not None else "")
            + ".</p>") if ahead is not None else "<p>The design's mean total does not end ahead of unconfined growth.</p>"
    steps = ", ".join(str(s) for s in sorted(set(design["step"] + reference["step"])))
    return (f"<h3>Against unconfined growth (region counts at step {escape(steps)})</h3>" + _table(
        ["runs of", "n", "material region (mean)", "objective region (mean)", "total at the end (mean)"], rows)
        + note)


def _front_tables(stats: dict) -> str:
    """Each study of several objectives: its front, and the designs dominating the optimum."""
    parts = []
    for name, front in stats.get("fronts", {}).items():
        names = front["objectives"]
        design_keys = sorted({k for r in front["front"] for k in r["design"]})
        headers = ["trial", *design_keys, *names]

        def rows(entries):
            return [[r["trial"], *(r["design"].get(k) for k in design_keys), *(r[n] for n in names)] for r in entries]

        hv = front["hypervolume"][-1] if front["hypervolume"] else None
        parts.append(f"<h3>{escape(name)}</h3><p class='note'>{len(front['front'])} designs on the front; "
                     f"hypervolume {_fmt(hv)} after {len(front['hypervolume'])} evaluations.</p>")
        parts.append(_table(headers, rows(front["front"])))
        optimum = front.get("optimum")
        if optimum is not None:
            values = ", ".join(f"{n} {_fmt(optimum[n])}" for n in names)
            parts.append(f"<p class='note'>Designs that dominate the best design of {escape(optimum['study'])} "
                         f"(trial {optimum['trial']}: {values}): {len(front['dominating_optimum'])}.</p>")
            if front["dominating_optimum"]:
                parts.append(_table(headers, rows(front["dominating_optimum"])))
    return "".join(parts)


def _block(block_id: str, title: str, lines: list[str]) -> str:
    items = "".join(f"<li>{escape(line)}</li>" for line in lines)
    return f"<section id='{block_id}'><h2>{escape(title)}</h2><ul>{items}</ul></section>"


def write_index(out: Path, stats: dict, figures: list[dict], run_images: list[dict]) -> Path:
    """Write out/index.html; figures: dicts with id, title, caption, section, png, pdf. The
    page opens with the "What was run" and "What it found" blocks (stats["run"]["text"] and
    stats["findings"]["text"])."""
    body = ["<h1>porofilm study report</h1>",
            "<p>Every number on this page is in <a href='stats.json'>stats.json</a>; every figure "
            "is also available as PNG and PDF.</p>"]
    if "run" in stats:
        body.append(_block("what-was-run", "What was run", stats["run"]["text"]))
    if "findings" in stats:
        body.append(_block("what-it-found", "What it found", stats["findings"]["text"]))
    body.append(_study_tables(stats))
    design_notes = "".join(f"<p class='note'>{escape(name)}: {escape(s['design_space_note'])}.</p>"
                           for name, s in stats["studies"].items() if s.get("design_space_note"))
    extra = {"design": design_notes, "characterization": _characterization_table(stats),
             "best": _best_table(stats), "runs": _runs_table(stats) + _growth_table(stats),
             "front": _front_tables(stats)}
    for key, title in SECTIONS:
        items = [f for f in figures if f["section"] == key]
        content = extra.get(key, "")
        gallery = [r for r in run_images] if key == "runs" else []
        if not items and not content and not gallery:
            continue
        body.append(f"<h2>{escape(title)}</h2>{content}")
        for f in items:
            body.append(
                f"<figure id='{escape(f['id'])}'>{_img(out / f['png'], f['title'])}"
                f"<figcaption><b>{escape(f['title'])}.</b> "
                f"{escape(f['caption'])} [<a href='{escape(f['png'])}'>PNG</a>, "
                f"<a href='{escape(f['pdf'])}'>PDF</a>]</figcaption></figure>")
        if gallery:
            cards = []
            for r in gallery:
                alt = f"{r['kind']} step {r['step']}"
                cards.append(f"<figure>{_img(out / r['png'], alt, 1.0)}<figcaption>"
                             f"{escape(r['run'])}: {escape(alt)}</figcaption></figure>")
            body.append("<div class='gallery'>" + "".join(cards) + "</div>")
    page = ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<title>porofilm study report</title>"
            f"<style>{CSS}</style><script>{CHECK_SCRIPT}</script></head><body>"
            + "\n".join(body) + "</body></html>")
    path = out / "index.html"
    path.write_text(page, encoding="utf-8")
    return path
