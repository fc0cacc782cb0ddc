"""The table's capacity map from a sweep over a folder of records (scripts/sweep.py).

    .venv/bin/python scripts/capacity_map.py RESULTS.parquet --out PREFIX [--by m2] [--doc PAGE.md]

For every PGA × time compression (and, with --by, every value of another parameter such as the
specimen mass m2), in each variant of the sweep side by side (e.g. the EHST and the DLST): the share
of the records whose run stays within every actuator capacity — stroke, force A·(Ps − Pr), flow Kq and
spool opening of the lower actuator and, in the DLST, of the upper one — and the median E and NRMSE
of the specimen table over those records. A run that failed (unstable, infeasible, error) is not
within capacity.

Writes PREFIX.png (heatmaps: colour = share within capacity, text = share and median E), PREFIX.csv
(one row per variant × cell, with the capacity exceeded most often) and PREFIX.md (a PGA ×
compression table per variant) — or, with --doc, a documentation page with the figure and the
tables instead of PREFIX.md (docs/CAPACITY_MAP.md is made so).
"""

import argparse
import csv
import math
import os
import statistics
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402

# Demand, capacity (None = 1, the fully open spool) and label of every check, per actuator.
CHECKS = [
    ("stroke", "stroke_cap", "stroke"),
    ("force", "force_cap", "force"),
    ("flow", "flow_cap", "flow"),
    ("spool", None, "spool"),
]
LAYOUT = {1: "EHST", 2: "DLST"}


def exceeded(row: dict) -> list:
    """The capacities a finished run exceeds, e.g. ['lower stroke', 'upper flow']."""
    out = []
    for side in ("lower", "upper"):
        if row.get(f"{side}_stroke") is None:
            continue  # the EHST has no upper actuator
        for demand, cap, label in CHECKS:
            capacity = 1.0 if cap is None else row[f"{side}_{cap}"]
            if row[f"{side}_{demand}"] > capacity:
                out.append(f"{side} {label}")
    return out


def within(row: dict) -> bool:
    return row["status"] == "ok" and not exceeded(row)


def median(values: list) -> float:
    return statistics.median(values) if values else math.nan


def cells(rows: list, by: str = None) -> list:
    """One dict per variant × (by) × PGA × compression: records, share within capacity, medians."""
    groups = {}
    for r in rows:
        key = (r["sweep_variant"], r.get(by) if by else None, r["pga"], r["compression"])
        groups.setdefault(key, []).append(r)
    out = []
    for (variant, b, pga, c), rs in groups.items():
        ok = [r for r in rs if within(r)]
        limits = {}
        for r in rs:
            for x in (exceeded(r) if r["status"] == "ok" else [r["status"]]):
                limits[x] = limits.get(x, 0) + 1
        out.append({
            "variant": variant,
            "layout": LAYOUT.get(int(rs[0]["layout"]), str(rs[0]["layout"])),
            **({by: b} if by else {}),
            "pga": pga,
            "compression": c,
            "records": len(rs),
            "within": len(ok),
            "share": len(ok) / len(rs),
            "E_table": median([r["E_table"] for r in ok]),
            "NRMSE_table": median([r["NRMSE_table"] for r in ok]),
            "limit": max(sorted(limits), key=limits.get) if limits else "",
        })
    return out


def plot(table: list, path: Path, by: str = None) -> None:
    variants = list(dict.fromkeys(c["variant"] for c in table))
    facets = list(dict.fromkeys(c.get(by) for c in table)) if by else [None]
    pgas = sorted({c["pga"] for c in table})
    comps = sorted({c["compression"] for c in table})
    fig, axes = plt.subplots(len(facets), len(variants), squeeze=False, sharex=True, sharey=True,
                             figsize=(1.2 + 0.9 * len(comps) * len(variants), 0.9 + 0.62 * len(pgas) * len(facets)))
    image = None
    for i, f in enumerate(facets):
        for j, v in enumerate(variants):
            ax = axes[i][j]
            grid = [[math.nan] * len(comps) for _ in pgas]
            for c in table:
                if c["variant"] == v and (not by or c.get(by) == f):
                    y, x = pgas.index(c["pga"]), comps.index(c["compression"])
                    grid[y][x] = c["share"]
                    e = "" if math.isnan(c["E_table"]) else f"\nE {100 * c['E_table']:.1f} %"
                    ax.text(x, y, f"{100 * c['share']:.0f} %{e}", ha="center", va="center", fontsize=7)
            image = ax.imshow(grid, origin="lower", cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
            layout = next(c["layout"] for c in table if c["variant"] == v)
            ax.set_title(f"{v} ({layout})" + (f", {by} = {f:g}" if by else ""), fontsize=9)
            ax.set_xticks(range(len(comps)), [f"{c:g}" for c in comps])
            ax.set_yticks(range(len(pgas)), [f"{p:g}" for p in pgas])
            if i == len(facets) - 1:
                ax.set_xlabel("time compression c")
            if j == 0:
                ax.set_ylabel("PGA (m/s²)")
    n = max(c["records"] for c in table)
    fig.suptitle(f"Share of {n} records within every actuator capacity (text: share, median E of the specimen table)",
                 fontsize=9)
    fig.colorbar(image, ax=axes, shrink=0.8, label="share within capacity")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def markdown(table: list, by: str = None) -> str:
    """One PGA × compression table per variant (and value of `by`); a cell reads `within/records ·
    median E`, and names the capacity exceeded most often where some record exceeds one."""
    pgas = sorted({c["pga"] for c in table})
    comps = sorted({c["compression"] for c in table})
    out = []
    for key in dict.fromkeys((c["variant"], c["layout"], c.get(by) if by else None) for c in table):
        variant, layout, b = key
        title = f"**{variant}** ({layout})" + (f", {by} = {b:g}" if by else "")
        out += [title, "", "| PGA (m/s²) | " + " | ".join(f"c = {c:g}" for c in comps) + " |",
                "|---|" + "---|" * len(comps)]
        cell = {(c["pga"], c["compression"]): c for c in table
                if (c["variant"], c["layout"], c.get(by) if by else None) == key}
        for p in pgas:
            texts = []
            for c in comps:
                x = cell.get((p, c))
                if x is None:
                    texts.append("")
                    continue
                t = f"{x['within']}/{x['records']}"
                if x["within"]:
                    t += f" · {100 * x['E_table']:.1f} %"
                if x["within"] < x["records"]:
                    t += f" · {x['limit']}"
                texts.append(t)
            out.append(f"| {p:g} | " + " | ".join(texts) + " |")
        out.append("")
    return "\n".join(out)


def page(rows: list, table: list, figure: str, by: str, command: str) -> str:
    """The documentation page: what the map shows, the figure, the tables, how to make it again."""
    records = list(dict.fromkeys(r["record"] for r in rows))
    variants = ", ".join(f"{v} ({c['layout']})" for v, c in {c["variant"]: c for c in table}.items())
    status = {}
    for r in rows:
        status[r["status"]] = status.get(r["status"], 0) + 1
    # A sweep that does not set `hydraulics` runs the FMU's default, the linear model.
    linear = all(str(r.get("hydraulics", 1)).lower() in ("1", "linear") for r in rows)
    model = ("the map runs the linear model (`hydraulics = linear`, the default), so" if linear else
             "in the linear model (`hydraulics = linear`; the nonlinear one saturates at the capacities, so\n"
             "its demands stop there and its error grows instead)")
    return f"""# Capacity map: which records the table runs, at which PGA and compression

Generated by `scripts/capacity_map.py` from a sweep of DLST.fmu (`scripts/sweep.py`); do not edit
by hand, make it again with the commands at the end. {len(rows)} runs
({", ".join(f"{n} {s}" for s, n in sorted(status.items()))}): {len(records)} records
({", ".join(records)}), whole records, on {variants}{f", for each {by}" if by else ""}.

A cell is one PGA × time compression c: the share of the records whose run stays within every
actuator capacity — stroke, force A·(Ps − Pr), flow Kq and spool opening of the lower actuator and, in the
DLST, of the upper one — and the median E (the frequency-domain error of the specimen table) of
those records. Where a record exceeds a capacity, the table names the one exceeded most often.

How to read it: {model} a record's displacement demands scale as PGA/c², its flow (velocity) demands as PGA/c and its force demands as PGA times the moving mass, while E does not
depend on the PGA and grows with c (the record's content moves to higher frequencies, where the
loops track less well). Strokes and flows therefore limit slow (low c) runs, forces limit strong
runs of heavy specimens at any c.

![capacity map]({figure})

{markdown(table, by)}
Make it again:

```
{command}
```
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", type=Path, help="the Parquet output of scripts/sweep.py")
    ap.add_argument("--out", type=Path, required=True, help="prefix of the PNG, CSV and Markdown outputs")
    ap.add_argument("--by", help="a further parameter column to split the map by, e.g. m2 (specimen mass)")
    ap.add_argument("--doc", type=Path, help="write a documentation page with the figure and tables (not PREFIX.md)")
    ap.add_argument("--spec", default="SPEC.toml", help="the sweep's spec, for the page's commands")
    args = ap.parse_args(argv)
    rows = pq.read_table(args.results).to_pylist()
    need = {"sweep_variant", "status", "pga", "compression", "layout", "E_table", "NRMSE_table"}
    if args.by:
        need.add(args.by)
    missing = sorted(need - set(rows[0]) if rows else need)
    if missing:
        print(f"error: {args.results} has no columns {', '.join(missing)} (a sweep.py output has)", file=sys.stderr)
        return 2
    table = sorted(cells(rows, args.by), key=lambda c: (list(dict.fromkeys(r["sweep_variant"] for r in rows))
                                                        .index(c["variant"]), c.get(args.by) or 0, c["pga"],
                                                        c["compression"]))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot(table, args.out.with_suffix(".png"), args.by)
    with open(args.out.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(table)
    if args.doc:
        figure = os.path.relpath(args.out.with_suffix(".png"), args.doc.parent)
        by = f" --by {args.by}" if args.by else ""
        command = (f".venv/bin/python scripts/sweep.py {args.spec} --out {args.results}\n"
                   f".venv/bin/python scripts/capacity_map.py {args.results}{by} --out {args.out} --doc {args.doc} "
                   f"--spec {args.spec}")
        args.doc.write_text(page(rows, table, figure, args.by, command))
    else:
        args.out.with_suffix(".md").write_text(markdown(table, args.by))
    print(f"capacity map of {len(rows)} runs: wrote {args.out.with_suffix('.png')}, .csv and "
          f"{args.doc or args.out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
