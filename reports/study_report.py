"""The summary of a study (``mrptmd study --report``): distributions, reduction against PGA, fragility curves.

Reads the study's Parquet dataset only. Reductions are against the same motion, scale and variant's
passive-off run when the study has one and another controller to compare with it, else against its no-TMD
building (the task's own J indices). A study with nothing to compare (every task failed) gets its summary and
failures without the figures.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from mrptmd.validation.ensemble import statistics  # noqa: E402
from mrptmd.validation.result_files import read_results_facts

from .document import Document  # noqa: E402
from .figures import save_figure  # noqa: E402

UNITS = {  # the unit of each metric's own value; its reduction is always in %
    "5th-floor peak displacement": "mm",
    "5th-floor RMS displacement": "mm",
    "5th-floor peak acceleration": "g",
    "peak inter-storey drift ratio": "- (drift / storey height)",
    "peak base shear": "N",
}
SIGN = "positive: the controller lowers the response, negative: it raises it"


def _box_figure(red: pd.DataFrame, baseline: str, out: Path) -> Path:
    metrics = list(dict.fromkeys(red["metric"]))
    controllers = list(dict.fromkeys(red["controller"]))
    fig, axes = plt.subplots(1, len(metrics), figsize=(3.2 * len(metrics), 3.8), sharey=False, squeeze=False)
    for ax, metric in zip(axes[0], metrics, strict=True):
        data = [
            red[(red["metric"] == metric) & (red["controller"] == c)]["reduction_pct"].to_numpy() for c in controllers
        ]
        ax.boxplot(data, tick_labels=controllers, showfliers=True)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_title(metric, fontsize=10)
        # rotated and right-aligned: controller names side by side overlap at this width
        ax.tick_params(axis="x", labelrotation=30, labelsize=9)
        for label in ax.get_xticklabels():
            label.set_horizontalalignment("right")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel(f"reduction against {baseline.replace('_', '-')} [%]\n(> 0: the controller lowers it)")
    return save_figure(fig, out)


def _pga_figure(red: pd.DataFrame, baseline: str, out: Path) -> Path:
    metric = (
        "5th-floor RMS displacement" if "5th-floor RMS displacement" in set(red["metric"]) else red["metric"].iloc[0]
    )
    cells = red[red["metric"] == metric]
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, (controller, group) in enumerate(cells.groupby("controller", sort=False)):
        for marker, (source, part) in zip("o^sv", group.groupby("source"), strict=False):
            ax.plot(
                part["pga_g"], part["reduction_pct"], f"C{k}{marker}", ms=4, alpha=0.7, label=f"{controller}, {source}"
            )
    ax.axhline(0, color="k", lw=0.6)
    ax.set(
        xscale="log",
        xlabel="scaled PGA [g]",
        ylabel=f"reduction against {baseline.replace('_', '-')} [%]\n(> 0: the controller lowers it)",
        title=metric,
    )
    ax.grid(alpha=0.3)
    # outside the axes: at small sizes a legend inside covers the points
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    return save_figure(fig, out)


def _fragility_figure(curves: pd.DataFrame, threshold: float, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, (label, group) in enumerate(curves.groupby("system", sort=False)):
        ax.plot(group["pga_g"], group["share_exceeding"], f"C{k}o-", label=label)
    ax.set(
        xscale="log",
        ylim=(-0.02, 1.02),
        xlabel="scaled PGA [g]\n(median over the motions at each scale)",
        ylabel="share of motions",
        title=f"Peak inter-storey drift ratio above {threshold:g}",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    return save_figure(fig, out)


def count_line(tasks: pd.DataFrame, planned: int | None) -> str:
    """How many tasks have results, beside the grid they come from: the factors multiply out to the grid's size,
    and the tasks not (yet) run are the difference (a study run in parts, or with --max-tasks)."""
    factors = {
        "motions": tasks["motion"].nunique(),
        "scales": tasks["scale"].nunique(),
        "controllers": tasks["controller"].nunique(),
        "variants": tasks["variant"].nunique(),
    }
    grid = int(np.prod(list(factors.values())))
    product = " x ".join(f"{n} {name if n != 1 else name[:-1]}" for name, n in factors.items())
    total = planned if planned is not None else grid
    text = f"{len(tasks)} of the study's {total} tasks have results"
    text += f" ({product} = {grid}" + (")" if grid == total else f"; the study plans {total})")
    missing = total - len(tasks)
    return text + (f"; {missing} not run yet." if missing > 0 else ".")


def provenance_table(provenance: dict) -> pd.DataFrame:
    """provenance.json as rows of (item, value): nested settings flattened to dotted names; the parameter vector,
    long and already summarised by its sha256, as its length."""
    rows = []

    def walk(prefix: str, value) -> None:
        if isinstance(value, dict) and value:
            for key in sorted(value):
                walk(f"{prefix}.{key}" if prefix else key, value[key])
        elif prefix == "parameters":
            rows.append((prefix, f"{len(value)} values (see parameter_sha256)"))
        else:
            rows.append((prefix, json.dumps(value) if isinstance(value, list | dict) else str(value)))

    walk("", provenance)
    return pd.DataFrame(rows, columns=["item", "value"])


def build_study_report(out: Path, threshold: float, log=print) -> tuple[Path, Path]:
    from mrptmd.validation.ensemble.dataset import read_results

    out = Path(out)
    results = read_results(out)
    report = out / "report"
    figures = report / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    doc = Document(f"mrptmd study: {out.name}")
    tasks = results.drop_duplicates("task_id")
    failed = tasks[tasks["status"] == "failed"]
    provenance_path = out / "provenance.json"
    provenance = read_results_facts(provenance_path) if provenance_path.exists() else None
    planned = provenance.get("settings", {}).get("tasks") if provenance else None
    doc.heading("Summary")
    doc.paragraph(
        count_line(tasks, planned)
        + f" {len(failed)} failed. Sources: "
        + ", ".join(f"{s} {n}" for s, n in tasks.groupby("source")["motion"].nunique().items())
        + " motions."
    )
    red, baseline = statistics.reductions(results)
    summary = statistics.reduction_summary(red)
    summary.insert(1, "metric unit", summary["metric"].map(UNITS).fillna("-"))
    summary = summary.rename(
        columns={
            "count": "runs",
            "10%": "reduction, 10th percentile [%]",
            "50%": "reduction, median [%]",
            "90%": "reduction, 90th percentile [%]",
        }
    )
    if red.empty:
        doc.paragraph("No reductions to draw: the study has no finished task with a metric to compare.")
    else:
        doc.paragraph(
            f"Reduction of each metric against the same motion's {baseline.replace('_', '-')} run, per controller, "
            f"100 (baseline - controller) / baseline in % ({SIGN}); median and the 10-90 % range over motions, "
            "scales and variants:"
        )
        doc.figure(_box_figure(red, baseline, figures / "reductions.png"), f"Reductions against {baseline}.")
        doc.figure(_pga_figure(red, baseline, figures / "reduction_vs_pga.png"), "Reduction against the scaled PGA.")
    curves = statistics.study_fragility(results, threshold)
    if not curves.empty:
        doc.figure(
            _fragility_figure(curves, threshold, figures / "fragility.png"),
            "Fragility-style curves: the share of motions whose peak drift exceeds the threshold.",
        )
    doc.table(summary, digits=3)
    doc.heading("Fragility table", 3)
    doc.table(curves, digits=3)
    if not failed.empty:
        doc.heading("Failed tasks", 3)
        doc.table(failed[["motion", "scale", "controller", "variant", "reason"]], digits=3)
    if provenance is not None:
        doc.heading("Provenance", 3)
        doc.table(provenance_table(provenance), digits=6, summary="Provenance: what produced these results")
    html_path, md_path = report / "index.html", report / "report.md"
    html_path.write_text(doc.to_html())
    md_path.write_text(doc.to_markdown(report))
    log(f"study report: {html_path} and {md_path}")
    return html_path, md_path
