"""The report of a design search (``mrptmd design``): OUT/report/index.html and report.md, figures in
OUT/report/figures. This module assembles the document: its sections in their order, each its own module's.

  design_summary         the summary (``design_verdict``'s verdict first, ``design_convergence``'s searches)
  design_cells           the levels and buildings, a table per level and building
  design_figure_section  the figures and their captions (drawn by ``design_figures``, ``design_response_figures``)
  design_table_section   the tables, as ``design_tables`` builds them from the files

Reads only the files the search leaves in OUT (``design_files.FILES``) and imports none of the design code
(import-linter forbids it): the verdict, its intervals and the seed scatter are design_facts.json's "verdict"; each
level and building's values are cells.csv's; the convergence is convergence.csv's. What is computed in these modules
is only how the files' numbers are written (a ratio as its reduction 100 (1 - ratio) %), counts of rows, and the two
readings of verification.parquet that ``design_verification`` makes (floor profiles and fragility shares).

The summary comes first: the verdict against the best passive TMD of the chosen mass, the chosen design (its mass
ratio and what it asks of the hardware), the levels and buildings it was judged in, the search, whether it converged
and which controllers it kept asking, and whether the held-out motions order the front as the design motions did.
Then a table per level and building, the figures (front, convergence, the frequency responses, the objectives
against the mass ratio, the real records, detuning, the device, the verification) and the tables, every column
labelled in words (``design_labels``). The practitioner's sentences and tables are ``design_practice``'s.

A search with no feasible design (an empty pareto.csv, no chosen.toml, no "chosen" in the facts) gets a report
that says so and draws what there is: every candidate asked, the paper's device and the closed-form TMD.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from .design_cells import cells_section
from .design_figure_section import figures_section
from .design_figures import FIGURES
from .design_files import FILES, OPTIONAL_FILES, DesignFiles, read_design
from .design_summary import summary_section
from .design_table_section import tables_section
from .document import Document

__all__ = ["FIGURES", "FILES", "OPTIONAL_FILES", "DesignFiles", "build_design_report", "design_document", "read_design"]


def design_document(files: DesignFiles, figures: Path) -> Document:
    """The report as a document; its figures are drawn into ``figures`` when it is written."""
    doc = Document(f"mrptmd design: {files.out.name}")
    summary_section(doc, files)
    cells_section(doc, files)
    figures_section(doc, files, figures)
    tables_section(doc, files)
    return doc


def build_design_report(out: Path, log=None, *, report: Path | None = None, shown: Path | None = None) -> Path:
    """OUT/report/index.html (and report.md beside it) from a design search's files; returns the page.

    ``report``: another folder to draw it in (one to be moved to OUT/report once drawn); ``shown``: the folder the
    page names as the search's, when ``out`` is the staging folder its files are written in first."""
    files = read_design(out)
    if shown is not None:
        files = dataclasses.replace(files, out=Path(shown))
    report = Path(report) if report is not None else Path(out) / "report"
    figures = report / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    for old in figures.glob("*.png"):  # drawn again below: none of an earlier report's stays
        old.unlink()
    doc = design_document(files, figures)
    html_path, md_path = report / "index.html", report / "report.md"
    html_path.write_text(doc.to_html())
    md_path.write_text(doc.to_markdown(report))
    if log is not None:
        log(f"design report: {html_path} and {md_path}")
    return html_path
