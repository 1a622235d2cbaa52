"""Write the generated tables of docs/reproduction.md and docs/optimize.md from the results under docs/results/.

Each table sits between ``<!-- begin generated: NAME -->`` and ``<!-- end generated: NAME -->``
and is rewritten from the CSV and JSON files it names; the text around it is left alone.
``--check`` rewrites nothing and exits 1 when a table is out of date. A table whose inputs are
missing is left as it is, with a warning. The optimizer's tables read the summaries that
benchmarks/bench_bo_suite.py and benchmarks/bench_bo_real.py write with ``--summary``.

    python docs/results/render.py [--check]
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import statistics
import sys
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).parent
DOCS = (HERE.parent / "reproduction.md", HERE.parent / "optimize.md")
QUANTITIES = (("het", "HET"), ("eps", "EPS"), ("zmax_um", "highest (um)"),
              ("n_material", "in material region"), ("n_objective", "in objective region"))


def read_rows(path: Path) -> list[dict]:
    with open(path) as handle:
        return list(csv.DictReader(handle))


def grouped(rows, *keys):
    """{(key values...): {quantity: [values over seeds]}}."""
    groups: dict = defaultdict(lambda: defaultdict(list))
    for row in rows:
        group = groups[tuple(row.get(k, "") for k in keys)]
        for quantity, _ in QUANTITIES:
            group[quantity].append(float(row[quantity]))
    return groups


def spread(values, decimals=0) -> str:
    """'mean [min, max]' over seeds."""
    fmt = f"{{:.{decimals}f}}"
    if len(values) == 1:
        return fmt.format(values[0])
    return f"{fmt.format(statistics.mean(values))} [{fmt.format(min(values))}, {fmt.format(max(values))}]"


def overlaps(a, b) -> bool:
    return min(a) <= max(b) and min(b) <= max(a)


def mean_difference(values, reference, decimals=0) -> str:
    """'porofilm's mean minus NUFEB's (that in standard errors)': the standard error of the
    difference is sqrt(s_a^2 / n_a + s_b^2 / n_b) with the sample variances over seeds."""
    fmt = f"{{:+.{decimals}f}}"
    difference = statistics.mean(values) - statistics.mean(reference)
    if len(values) < 2 or len(reference) < 2:
        return fmt.format(difference)
    error = (statistics.variance(values) / len(values) + statistics.variance(reference) / len(reference)) ** 0.5
    if error == 0.0:
        return fmt.format(difference) + (" (0)" if difference == 0.0 else "")
    return f"{fmt.format(difference)} ({difference / error:+.1f})"


def rank_test(values, reference) -> str:
    """Two-sided Mann-Whitney p that porofilm's and NUFEB's seeds come from one distribution
    ('-' when every value is the same): free of the normal shape that the standard error
    assumes, which the membrane's heavy-tailed counts do not have."""
    if len(set(values) | set(reference)) < 2:
        return "-"
    from scipy.stats import mannwhitneyu

    return f"{mannwhitneyu(values, reference, alternative='two-sided').pvalue:.2f}"


def nufeb_scaffold_table() -> str:
    folder = HERE / "nufeb-scaffold"
    nufeb = grouped(read_rows(folder / "nufeb.csv"), "design", "step")
    porofilm = grouped(read_rows(folder / "porofilm.csv"), "law", "design", "step")
    laws = sorted({key[0] for key in porofilm})
    designs = [d for d in ("membrane", "lattice", "spheres", "unconfined") if any(k[0] == d for k in nufeb)]
    steps = sorted({int(k[1]) for k in nufeb})
    seeds = {d: len(nufeb[(d, str(steps[0]))]["het"]) for d in designs}
    lines = []
    for design in designs:
        header = f"| {design}: step, quantity | NUFEB v1 ({seeds[design]} seeds) |"
        rule = "| --- | --- |"
        shown = [law for law in laws if (law, design, str(steps[0])) in porofilm]
        for law in shown:
            n = len(porofilm[(law, design, str(steps[0]))]["het"])
            header += f" porofilm `{law}` ({n} seeds) |"
            rule += " --- |"
        header += f" `{shown[0]}` minus NUFEB (in standard errors) | rank test p |"
        rule += " --- | --- |"
        lines += [header, rule]
        for step in steps:
            reference = nufeb[(design, str(step))]
            for quantity, label in QUANTITIES:
                decimals = 1 if quantity == "zmax_um" else 0
                cells = [spread(reference[quantity], decimals)]
                for law in shown:
                    values = porofilm[(law, design, str(step))][quantity]
                    mark = "" if overlaps(values, reference[quantity]) else " (outside)"
                    cells.append(spread(values, decimals) + mark)
                default = porofilm[(shown[0], design, str(step))][quantity]
                cells.append(mean_difference(default, reference[quantity], decimals))
                cells.append(rank_test(default, reference[quantity]))
                lines.append(f"| {step}, {label} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def designs_table(folder: str):
    """Per design of a measured set: objective-region count and highest particle per step."""
    return lambda: _designs_table(folder)


def _designs_table(folder: str) -> str:
    rows = read_rows(HERE / folder / "porofilm.csv")
    totals: dict = defaultdict(list)
    for row in rows:
        totals[(row["design"], row["step"])].append(float(row["total"]))
    groups = grouped(rows, "design", "step")
    designs = list(dict.fromkeys(r["design"] for r in rows))
    steps = sorted({int(r["step"]) for r in rows})
    seeds = len({r["seed"] for r in rows})
    lines = [f"| step: quantity ({seeds} seeds) | " + " | ".join(designs) + " |", "| --- |" + " --- |" * len(designs)]
    for step in steps:
        for label, values in (("in objective region", lambda d: groups[(d, str(step))]["n_objective"]),
                              ("particles", lambda d: totals[(d, str(step))]),
                              ("highest (um)", lambda d: groups[(d, str(step))]["zmax_um"])):
            decimals = 1 if label.startswith("highest") else 0
            lines.append(f"| {step}: {label} | " + " | ".join(spread(values(d), decimals) for d in designs) + " |")
    return "\n".join(lines) + "\n"


PAPER_TABLE_1 = {"membrane": "32655 at N 10-11, D 0.1", "lattice": "30096 at N 1, D 0.5",
                 "spheres": "31152 at N 7, D 1.1"}
PAPER_UNCONFINED = 28086


def _number(value, decimals=0) -> str:
    return "-" if value is None else f"{value:.{decimals}f}"


def _signed(percent) -> str:
    return "-" if percent is None else f"{percent:+.1f} %"


def _replicates(mean, std, n) -> str:
    if n is None or n == 0:
        return "-"
    if n == 1 or std is None:
        return f"{_number(mean)} (n 1)"
    return f"{_number(mean)} +- {_number(std)} (n {n})"


PAPER_TARGET_REGION = {"lattice": "62 of the last 100 against 32.14 expected (+92.89 %)",
                       "spheres": "89 of the last 100 against 27.55 expected (+223.04 %)"}
PAPER_PROFILE = {"material": (48643, 58482), "objective": (31404, 13764)}


def _target_region_lines(stats) -> list[str]:
    rows = [(name, study["target_region"]) for name, study in sorted(stats["studies"].items())
            if study.get("target_region")]
    if not rows:
        return []
    lines = ["", "| study | target region (N, D) | samples in it, of the last | expected on a uniform grid | "
             "gain | paper |", "| --- | --- | --- | --- | --- | --- |"]
    for name, region in rows:
        family = stats["studies"][name].get("family")
        n_low, n_high = region["n_unit"]
        d_low, d_high = region["d_bar"]
        lines.append(f"| {name} | N {n_low}-{n_high}, D {d_low:g}-{d_high:g} | {region['observed']} of "
                     f"{region['window']} | {region['expected_uniform']:.2f} | {_signed(region.get('improvement_percent'))} | "
                     f"{PAPER_TARGET_REGION.get(family, '-')} |")
    return lines


def _growth_lines(stats) -> list[str]:
    block = stats.get("growth_comparison")
    if not block:
        return []
    cross = block["crossover"]
    design, reference = block["design_regions"], block["reference_regions"]
    step = "/".join(str(s) for s in sorted(set(design["step"]) | set(reference["step"])))
    lines = ["", f"| z-profile at step {step} | paper: membrane / unconfined | porofilm: {block['design']} "
             f"(n {design['n']}) | unconfined (n {reference['n']}) |", "| --- | --- | --- | --- |"]
    for region in ("material", "objective"):
        paper = PAPER_PROFILE[region]
        lines.append(f"| particles in the {region} region | {paper[0]} / {paper[1]} | "
                     f"{_number(design[region])} ({', '.join(str(v) for v in design[region + '_runs'])}) | "
                     f"{_number(reference[region])} ({', '.join(str(v) for v in reference[region + '_runs'])}) |")
    if cross["design_ahead_from"] is None:
        crossing = (f"the best membrane's mean total particles does not end ahead of unconfined growth "
                    f"({_number(cross['design_total_at_end'])} against {_number(cross['reference_total_at_end'])} "
                    f"at step {cross['last_step']})")
    else:
        crossing = (f"the best membrane's mean total particles is ahead of unconfined growth from step "
                    f"{cross['design_ahead_from']} on (the paper: from about 13500)"
                    + (f", unconfined growth ahead until step {cross['reference_ahead_until']}"
                       if cross["reference_ahead_until"] is not None else ", and at every recorded step")
                    + f"; at step {cross['last_step']}: {_number(cross['design_total_at_end'])} against "
                    f"{_number(cross['reference_total_at_end'])}")
    return lines + ["", f"- Total particles: {crossing}."]


def study_tables(folder: str):
    """The tables of a reproduction whose report is docs/results/<folder>/report/stats.json."""
    def make() -> str:
        stats = json.loads((HERE / folder / "report" / "stats.json").read_text())
        table = stats["best_designs"]
        unconfined = table.get("unconfined") or {}
        lines = ["| | paper (50 um box) | porofilm: best sampled design, its runs (mean +- std) | against unconfined |",
                 "| --- | --- | --- | --- |",
                 f"| unconfined N_bio | {PAPER_UNCONFINED} | "
                 f"{_replicates(unconfined.get('mean'), unconfined.get('std'), unconfined.get('n'))} | |"]
        for row in table["rows"]:
            difference = row.get("difference") or {}
            ci = difference.get("ci")
            against = f"{_number(difference.get('difference'))}"
            if ci:
                against += f" (95 % CI {_number(ci[0])} to {_number(ci[1])})"
            lines.append(
                f"| best {row['family']} | {PAPER_TABLE_1.get(row['family'], '-')} | N {row['n_unit']}, "
                f"D {row['d_bar']:.3f}: best run {_number(row['best'])}; "
                f"{_replicates(row['replicates_mean'], row['replicates_std'], row['replicates_n'])} | {against} |")
        lines.append("")
        lines += ["| study | trials | mean N_bio | variance | best |", "| --- | --- | --- | --- | --- |"]
        for name, study in sorted(stats["studies"].items()):
            best = (study.get("best_trial") or {}).get("objective")
            lines.append(f"| {name} | {study.get('n_complete')} | {_number(study.get('mean'))} | "
                         f"{_number(study.get('variance'))} | {_number(best)} |")
        lines.append("")
        for c in stats.get("comparisons", []):
            lines.append(f"- {c['study']} against {c['reference']} (relative differences, the paper's UCB against EI: "
                         f"variance +32.08 %, mean -1.48 %): variance {_signed(c['variance_higher_percent'])}, "
                         f"sampled mean {_signed(c['mean_higher_percent'])}, best {_signed(c['best_higher_percent'])}.")
        lines += _target_region_lines(stats)
        lines += _growth_lines(stats)
        sweeps = [c for c in stats.get("characterization", []) if len(c["values"]) > 1]
        if sweeps:
            lines += ["", "| family | swept | fixed | values | mean N_bio per value |", "| --- | --- | --- | --- | --- |"]
            for c in sweeps:
                fixed = ", ".join(f"{k} {v:.3g}" for k, v in c["fixed"].items())
                values = " / ".join(f"{v:g}" for v in c["values"])
                means = " / ".join(_number(m) for m in c["mean"])
                lines.append(f"| {c['family']} | {c['sweep']} | {fixed} | {values} | {means} |")
        return "\n".join(lines) + "\n"
    return make


BO_METHODS = ("porofilm", "optuna-gp", "bayes_opt", "botorch", "random")
BO_CHECKPOINTS = ("10", "20", "40")


def _iqr(row, c) -> str:
    return f"{row['median'][c]:.2f} [{row['q25'][c]:.2f}, {row['q75'][c]:.2f}]"


BO_TABLE_HEAD = ("| problem | method | @10 | @20 | @40 | s / suggestion | seeds |",
                 "| --- | --- | --- | --- | --- | --- | --- |")


def _suite_half(half: str) -> tuple[dict, list[str]]:
    """The suite's summary and the names of its problems in ``half``."""
    summary = json.loads((HERE / "bo-suite" / "summary.json").read_text())
    problems = [name for name, entry in summary.items() if entry["half"] == half]
    if not problems:
        raise FileNotFoundError(2, "no problem of this half", str(HERE / "bo-suite" / "summary.json"))
    return summary, problems


def _method_row(problem: str, method: str, row: dict) -> str:
    cells = " | ".join(_iqr(row, c) for c in BO_CHECKPOINTS)
    return f"| {problem} | {method} | {cells} | {row['s_per_suggestion']:.2f} | {row['seeds']} |"


def bo_suite_table(half: str):
    """Per problem of one half of the suite: median log10 regret [IQR] of each method, porofilm's rank."""
    def make() -> str:
        summary, problems = _suite_half(half)
        lines = list(BO_TABLE_HEAD)
        ranks = {c: [] for c in BO_CHECKPOINTS}
        gaps = {c: [] for c in BO_CHECKPOINTS}
        for name in problems:
            entry = summary[name]
            variants = sorted(set(entry["methods"]) - set(BO_METHODS))
            for method in [m for m in BO_METHODS if m in entry["methods"]] + variants:
                lines.append(_method_row(name, method, entry["methods"][method]))
            cells = " | ".join(f"{entry['rank'][c]} ({entry['gap'][c]:+.2f})" if c in entry["rank"] else "-"
                               for c in BO_CHECKPOINTS)
            lines.append(f"| {name} | porofilm's rank (its median minus the best peer's) | {cells} | | |")
            for c in BO_CHECKPOINTS:
                if c in entry["rank"]:
                    ranks[c].append(entry["rank"][c])
                    gaps[c].append(entry["gap"][c])
        lines.append("")
        lines.append(f"Over the {len(problems)} problems, porofilm's median rank at 10 / 20 / 40 evaluations: "
                     + " / ".join(f"{statistics.median(ranks[c]):g}" for c in BO_CHECKPOINTS)
                     + "; its largest lag behind the best peer: "
                     + " / ".join(f"{max(gaps[c]):+.2f}" for c in BO_CHECKPOINTS) + " decades.")
        return "\n".join(lines) + "\n"
    return make


def bo_head_to_head_table(half: str, variant: str):
    """Per problem of a half run without the peers: median log10 regret [IQR] of porofilm's
    default and of ``variant``, the variant's median minus the default's, and their means."""
    def make() -> str:
        summary, problems = _suite_half(half)
        lines = list(BO_TABLE_HEAD)
        differences = {c: [] for c in BO_CHECKPOINTS}
        for name in problems:
            methods = summary[name]["methods"]
            for method in ("porofilm", variant):
                lines.append(_method_row(name, method, methods[method]))
            difference = {c: methods[variant]["median"][c] - methods["porofilm"]["median"][c] for c in BO_CHECKPOINTS}
            cells = " | ".join(f"{difference[c]:+.2f}" for c in BO_CHECKPOINTS)
            lines.append(f"| {name} | {variant} minus porofilm | {cells} | | |")
            for c in BO_CHECKPOINTS:
                differences[c].append(difference[c])
        lines.append("")
        means = " / ".join(f"{statistics.mean(differences[c]):+.2f}" for c in BO_CHECKPOINTS)
        largest = " / ".join(f"{max(differences[c]):+.2f}" for c in BO_CHECKPOINTS)
        lines.append(f"Over the {len(problems)} problems, {variant}'s median minus porofilm's at 10 / 20 / 40 "
                     f"evaluations: mean {means}, largest {largest} decades.")
        return "\n".join(lines) + "\n"
    return make


def bo_real_table() -> str:
    summary = json.loads((HERE / "bo-real-objective" / "summary.json").read_text())
    lines = [f"Best design's seed mean N_bio {summary['best_mean']:.1f}, tolerance (one seed standard deviation) "
             f"{summary['tolerance']:.1f}; seeds per design {summary['seeds_per_design']}; "
             f"{summary['blocked_designs']} of {summary['designs']} designs blocked.", "",
             "| method | evaluations to the best design, median [IQR] | reached | regret @10 | @20 | @40 "
             "| blocked designs evaluated | s / suggestion |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    shown = ("porofilm", "porofilm-feasible", *BO_METHODS[1:])
    for method in [*shown, *sorted(set(summary["methods"]) - set(shown))]:
        row = summary["methods"].get(method)
        if row is None:
            continue
        regret = " | ".join(f"{row['regret'][c]:.1f}" if c in row["regret"] else "-" for c in BO_CHECKPOINTS)
        lines.append(f"| {method} | {row['evals_to_best_median']:.1f} [{row['evals_to_best_q25']:.1f}, "
                     f"{row['evals_to_best_q75']:.1f}] | {row['reached']} of {row['seeds']} | {regret} | "
                     f"{row['blocked_evaluations']:.1f} | {row['s_per_suggestion']:.2f} |")
    return "\n".join(lines) + "\n"


def bo_large_line() -> str:
    timing = json.loads((HERE / "bo-real-objective" / "large.json").read_text())
    seconds = timing["seconds"]
    return (f"One proposal with {timing['observations']} observations on the membrane's family space took "
            f"{seconds['porofilm']['cpu']:.2f} CPU-s ({seconds['porofilm']['wall']:.2f} s wall), and "
            f"{seconds['porofilm-feasible']['cpu']:.2f} CPU-s ({seconds['porofilm-feasible']['wall']:.2f} s wall) "
            "with the blocked-design check.\n")


def pareto_table(folder: str, name: str):
    """The front of study ``name``, of several objectives, reported in docs/results/<folder>/stats.json."""
    def make() -> str:
        stats = json.loads((HERE / folder / "stats.json").read_text())
        front = stats["fronts"][name]
        names = front["objectives"]
        hv = front["hypervolume"]
        marks = [c for c in (10, 20, 30, 40) if c <= len(hv)]
        reference = ", ".join(f"{n} {_number(v, 3)}" for n, v in zip(names, front["reference_point"]))
        count = len(front["front"])
        lines = [f"Study `{name}`: {len(hv)} evaluations, {count} design{'s' if count != 1 else ''} on the front. "
                 f"Hypervolume over the reference point ({reference}): "
                 + ", ".join(f"{hv[c - 1]:.1f} after {c}" for c in marks) + ".", "",
                 "| trial | N_unit | D | " + " | ".join(names) + " |", "| --- | --- | --- |" + " --- |" * len(names)]
        for row in front["front"]:
            lines.append(f"| {row['trial']} | {row['design']['n_unit']} | {row['design']['d_bar']:.3f} | "
                         + " | ".join(_number(row[n], 0 if float(row[n]).is_integer() else 3) for n in names) + " |")
        optimum = front.get("optimum")
        if optimum is not None:
            values = ", ".join(f"{n} {_number(optimum[n], 0 if float(optimum[n]).is_integer() else 3)}" for n in names)
            dominating = ", ".join(str(r["trial"]) for r in front["dominating_optimum"]) or "none"
            lines += ["", f"The best design of `{optimum['study']}` (trial {optimum['trial']}: N_unit "
                          f"{optimum['design']['n_unit']}, D {optimum['design']['d_bar']:.3f}; {values}) is "
                          f"dominated by trials: {dominating}."]
        return "\n".join(lines) + "\n"
    return make


TABLES = {"nufeb-scaffold": nufeb_scaffold_table, "quick-mechanism": designs_table("quick-mechanism"),
          "paper-scale-runs": designs_table("paper-scale"),
          "quick-reproduction": study_tables("quick"), "paper-reproduction": study_tables("paper-scale"),
          "bo-suite-reporting": bo_suite_table("reporting"), "bo-suite-tuning": bo_suite_table("tuning"),
          "bo-suite-own": bo_suite_table("own"),
          "bo-suite-second-tuning": bo_head_to_head_table("second-tuning", "power-convex"),
          "bo-real-objective": bo_real_table,
          "bo-large": bo_large_line, "pareto-quick": pareto_table("pareto-quick", "membrane-n_bio-solid_fraction-seed0"),
          "pareto-quick-printable": pareto_table("pareto-quick", "membrane-printable")}


def render(text: str) -> str:
    for name, make in TABLES.items():
        pattern = re.compile(
            rf"(<!-- begin generated: {re.escape(name)} -->\n).*?(<!-- end generated: {re.escape(name)} -->)", re.S
        )
        if pattern.search(text):
            try:
                table = make()
            except FileNotFoundError as missing:
                print(f"table {name} left as it is: {missing.filename} is missing", file=sys.stderr)
                continue
            text = pattern.sub(lambda m: m.group(1) + table + m.group(2), text)
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a generated table is out of date")
    args = parser.parse_args()
    stale = False
    for doc in DOCS:
        current = doc.read_text()
        fresh = render(current)
        if args.check:
            if fresh != current:
                print(f"{doc} is out of date: run python docs/results/render.py", file=sys.stderr)
                stale = True
            continue
        doc.write_text(fresh)
    if stale:
        sys.exit(1)


if __name__ == "__main__":
    main()
