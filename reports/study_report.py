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

from mrptmd.validation.published.layout import reduction_pct  # noqa: E402

from .document import Document  # noqa: E402
from .figures import _save  # noqa: E402

METRICS = {
    ("peak_disp_mm", "5"): "5th-floor peak displacement",
    ("rms_disp_mm", "5"): "5th-floor RMS displacement",
    ("peak_acc_g", "5"): "5th-floor peak acceleration",
    ("max_peak_drift_ratio", "all"): "peak inter-storey drift ratio",
    ("peak_base_shear_N", "all"): "peak base shear",
}
KEY = ["motion", "scale", "variant"]


def _metric_table(results: pd.DataFrame) -> pd.DataFrame:
    ok = results[results["status"] == "ok"]
    frames = []
    for (quantity, floor), label in METRICS.items():
        cells = ok[(ok["quantity"] == quantity) & (ok["floor"].astype(str) == floor)]
        frames.append(cells.assign(metric=label))
    return pd.concat(frames, ignore_index=True)


def _grouped(frame: pd.DataFrame) -> pd.DataFrame:
    """A 'group' column: the controller, with the variant beside it when the study has several."""
    several = frame["variant"].nunique() > 1
    return frame.assign(group=frame["controller"] + (" | " + frame["variant"] if several else ""))


def reductions(results: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """Per task and metric: the reduction against the baseline [%], and which baseline ('passive_off' or 'no_tmd')."""
    red, baseline = _reductions(results)
    return _grouped(red), baseline


def _reductions(results: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    table = _metric_table(results)
    controllers = set(table["controller"])
    if "passive_off" in controllers and len(controllers) > 1:
        base = table[table["controller"] == "passive_off"][[*KEY, "metric", "value"]]
        merged = table[table["controller"] != "passive_off"].merge(base, on=[*KEY, "metric"], suffixes=("", "_base"))
        merged["reduction_pct"] = reduction_pct(merged["value_base"], merged["value"])
        return merged, "passive_off"
    ok = results[results["status"] == "ok"]
    index = {"peak inter-storey drift ratio": "J_peak_drift_ratio", "peak base shear": "J_peak_base_shear"}
    rows = []
    for label, quantity in index.items():
        cells = ok[ok["quantity"] == quantity].assign(metric=label)
        cells = cells.assign(reduction_pct=reduction_pct(1.0, cells["value"]))  # J indices: already over no-TMD
        rows.append(cells)
    reduced = pd.concat(rows, ignore_index=True)
    return (reduced if not reduced.empty else table.assign(reduction_pct=pd.Series(dtype=float))), "no_tmd"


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
        ax.set_title(metric, fontsize=9)
        ax.tick_params(axis="x", labelrotation=30, labelsize=7)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel(f"reduction against {baseline.replace('_', '-')} [%]")
    return _save(fig, out)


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
        ylabel=f"reduction against {baseline.replace('_', '-')} [%]",
        title=metric,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    return _save(fig, out)


def fragility(results: pd.DataFrame, threshold: float, bins: int = 8) -> pd.DataFrame:
    """Share of motions whose peak drift ratio exceeds ``threshold``, per controller and scaled-PGA bin."""
    ok = results[(results["status"] == "ok") & (results["quantity"] == "max_peak_drift_ratio")]
    if ok.empty:
        return pd.DataFrame(columns=["group", "pga_g", "share_exceeding", "motions"])
    edges = np.geomspace(ok["pga_g"].min() * 0.999, ok["pga_g"].max() * 1.001, bins + 1)
    ok = _grouped(ok).assign(bin=np.digitize(ok["pga_g"], edges) - 1)
    rows = []
    for (label, b), group in ok.groupby(["group", "bin"], sort=True):
        rows.append(
            {
                "group": label,
                "pga_g": float(np.sqrt(edges[b] * edges[b + 1])),
                "share_exceeding": float((group["value"] > threshold).mean()),
                "motions": len(group),
            }
        )
    return pd.DataFrame(rows)


def _fragility_figure(curves: pd.DataFrame, threshold: float, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, (label, group) in enumerate(curves.groupby("group", sort=False)):
        ax.plot(group["pga_g"], group["share_exceeding"], f"C{k}o-", label=label)
    ax.set(
        xscale="log",
        ylim=(-0.02, 1.02),
        xlabel="scaled PGA [g]",
        ylabel="share of motions",
        title=f"Peak inter-storey drift ratio above {threshold:g}",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, out)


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
    doc.heading("Summary")
    doc.paragraph(
        f"{len(tasks)} tasks ({tasks['motion'].nunique()} motions x {tasks['scale'].nunique()} scales x "
        f"{tasks['controller'].nunique()} controllers x {tasks['variant'].nunique()} variants as run so far), "
        f"{len(failed)} failed. Sources: "
        + ", ".join(f"{s} {n}" for s, n in tasks.groupby("source")["motion"].nunique().items())
        + " motions."
    )
    red, baseline = reductions(results)
    summary = (
        red.groupby(["metric", "group"], sort=False)["reduction_pct"]
        .describe(percentiles=[0.1, 0.5, 0.9])[["count", "10%", "50%", "90%"]]
        .reset_index()
    )
    if red.empty:
        doc.paragraph("No reductions to draw: the study has no finished task with a metric to compare.")
    else:
        doc.paragraph(
            f"Reduction of each metric against the same motion's {baseline.replace('_', '-')} run, per controller "
            "(median and the 10-90 % range over motions, scales and variants):"
        )
        doc.figure(_box_figure(red, baseline, figures / "reductions.png"), f"Reductions against {baseline}.")
        doc.figure(_pga_figure(red, baseline, figures / "reduction_vs_pga.png"), "Reduction against the scaled PGA.")
    curves = fragility(results, threshold)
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
    provenance = out / "provenance.json"
    if provenance.exists():
        doc.heading("Provenance", 3)
        doc.paragraph(json.dumps(json.loads(provenance.read_text()), sort_keys=True)[:2000])
    html_path, md_path = report / "index.html", report / "report.md"
    html_path.write_text(doc.to_html())
    md_path.write_text(doc.to_markdown(report))
    log(f"study report: {html_path} and {md_path}")
    return html_path, md_path
