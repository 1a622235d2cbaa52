"""Write the generated tables of docs/reproduction.md from the results under docs/results/.

Each table sits between ``<!-- begin generated: NAME -->`` and ``<!-- end generated: NAME -->``
and is rewritten from the CSV and JSON files it names; the text around it is left alone.
``--check`` rewrites nothing and exits 1 when a table is out of date.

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
DOC = HERE.parent / "reproduction.md"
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
                lines.append(f"| {step}, {label} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def quick_mechanism_table() -> str:
    rows = read_rows(HERE / "quick-mechanism" / "porofilm.csv")
    groups = grouped(rows, "design", "step")
    designs = list(dict.fromkeys(r["design"] for r in rows))
    steps = sorted({int(r["step"]) for r in rows})
    seeds = len({r["seed"] for r in rows})
    lines = [f"| design ({seeds} seeds) | " + " | ".join(f"step {s}: in objective region, highest (um)" for s in steps)
             + " |", "| --- |" + " --- |" * len(steps)]
    for design in designs:
        cells = [f"{spread(groups[(design, str(s))]['n_objective'])}, {spread(groups[(design, str(s))]['zmax_um'], 1)}"
                 for s in steps]
        lines.append(f"| {design} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


TABLES = {"nufeb-scaffold": nufeb_scaffold_table, "quick-mechanism": quick_mechanism_table}


def render(text: str) -> str:
    for name, make in TABLES.items():
        pattern = re.compile(
            rf"(<!-- begin generated: {re.escape(name)} -->\n).*?(<!-- end generated: {re.escape(name)} -->)", re.S
        )
        if pattern.search(text):
            table = make()
            text = pattern.sub(lambda m: m.group(1) + table + m.group(2), text)
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a generated table is out of date")
    args = parser.parse_args()
    current = DOC.read_text()
    fresh = render(current)
    if args.check:
        if fresh != current:
            print(f"{DOC} is out of date: run python docs/results/render.py", file=sys.stderr)
            sys.exit(1)
        return
    DOC.write_text(fresh)


if __name__ == "__main__":
    main()
