"""A tiny document model rendered to both HTML (figures embedded) and Markdown."""

from __future__ import annotations

import base64
import html
import io
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import matplotlib
import pandas as pd

matplotlib.use("Agg")
from matplotlib.mathtext import math_to_image  # noqa: E402


@dataclass
class Document:
    title: str
    blocks: list[tuple] = field(default_factory=list)

    def heading(self, text: str, level: int = 2):
        self.blocks.append(("heading", text, level))

    def paragraph(self, text: str):
        self.blocks.append(("paragraph", text))

    def table(self, frame: pd.DataFrame, digits: int = 4, latex_columns: tuple[str, ...] = (), summary: str = ""):
        """A table; one longer than FOLD_ROWS is folded behind a one-line summary (``summary`` or its size)."""
        fold = summary or (
            f"{len(frame)} rows: {', '.join(map(str, frame.columns[:4]))}, ..." if len(frame) > FOLD_ROWS else ""
        )
        self.blocks.append(("table", frame, digits, latex_columns, fold))

    def anchors(self) -> dict[int, str]:
        """A unique anchor for each heading block, by block index (repeated titles get -2, -3, ...)."""
        seen, out = {}, {}
        for k, block in enumerate(self.blocks):
            if block[0] == "heading":
                base = _anchor(block[1]) or "section"
                seen[base] = seen.get(base, 0) + 1
                out[k] = base if seen[base] == 1 else f"{base}-{seen[base]}"
        return out

    def contents(self) -> list[tuple[int, str, str]]:
        """(level, text, anchor) of every heading of levels 2-3, in order."""
        anchors = self.anchors()
        return [(self.blocks[k][2], self.blocks[k][1], a) for k, a in anchors.items() if self.blocks[k][2] <= 3]

    def figure(self, path: Path | Callable[[], Path], caption: str):
        """A figure: its file, or a function that draws it and returns the file, called when the document is
        written (so a document read only for its text draws nothing)."""
        self.blocks.append(("figure", path, caption))

    def prose(self) -> list[tuple[str, str]]:
        """(kind, text) of every heading, paragraph and figure caption, in order: the report's sentences."""
        return [(b[0], b[2] if b[0] == "figure" else b[1]) for b in self.blocks if b[0] != "table"]

    def _figure_file(self, k: int) -> Path:
        _, path, caption = self.blocks[k]
        if callable(path):
            path = path()
            self.blocks[k] = ("figure", path, caption)
        return path

    def to_html(self) -> str:
        body = ["<nav><h2>Contents</h2><ul>"]
        for level, text, anchor in self.contents():
            indent = ' style="margin-left:1.5em"' if level == 3 else ""
            body.append(f'<li{indent}><a href="#{anchor}">{html.escape(text)}</a></li>')
        body.append("</ul></nav>")
        anchors = self.anchors()
        for k, block in enumerate(self.blocks):
            kind = block[0]
            if kind == "heading":
                body.append(f'<h{block[2]} id="{anchors[k]}">{html.escape(block[1])}</h{block[2]}>')
            elif kind == "paragraph":
                body.append(f"<p>{html.escape(block[1])}</p>")
            elif kind == "table":
                table = _html_table(*block[1:4])
                fold = block[4]
                body.append(f"<details><summary>{html.escape(fold)}</summary>{table}</details>" if fold else table)
            elif kind == "figure":
                data = base64.b64encode(self._figure_file(k).read_bytes()).decode()
                body.append(
                    f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(block[2])}">'
                    f"<figcaption>{html.escape(block[2])}</figcaption></figure>"
                )
        return _HTML.format(title=html.escape(self.title), body="\n".join(body))

    def to_markdown(self, figure_root: Path) -> str:
        out = [f"# {self.title}", "", "## Contents", ""]
        for level, text, anchor in self.contents():
            out.append(f"{'  ' * (level - 2)}- [{text}](#{anchor})")
        out.append("")
        anchors = self.anchors()
        for k, block in enumerate(self.blocks):
            kind = block[0]
            if kind == "heading":
                out += [f'<a id="{anchors[k]}"></a>', "", "#" * block[2] + " " + block[1], ""]
            elif kind == "paragraph":
                out += [block[1], ""]
            elif kind == "table":
                table, fold = _markdown_table(*block[1:4]), block[4]
                if fold:
                    out += [f"<details><summary>{html.escape(fold)}</summary>", "", table, "", "</details>", ""]
                else:
                    out += [table, ""]
            elif kind == "figure":
                path = self._figure_file(k).relative_to(figure_root).as_posix()
                out += [f"![{block[2]}]({path})", "", f"*{block[2]}*", ""]
        return "\n".join(out)


FOLD_ROWS = 12  # a longer table is folded behind its one-line summary


def _anchor(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def _cell(value, digits):
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _html_table(frame, digits, latex_columns):
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = []
    for _, row in frame.iterrows():
        cells = []
        for col in frame.columns:
            text = html.escape(_cell(row[col], digits))
            if col in latex_columns:
                text = _latex_html(str(row[col]))
            css = ' class="fail"' if text == "fail" else (' class="pass"' if text == "pass" else "")
            cells.append(f"<td{css}>{text}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"


@lru_cache(maxsize=512)
def _latex_html(latex: str) -> str:
    """An equation as an embedded image (matplotlib mathtext, no network); its LaTeX source as alt text."""
    buffer = io.BytesIO()
    try:
        math_to_image(f"${latex}$", buffer, dpi=110, format="png")
    except ValueError:  # a construct mathtext does not know: show the source
        return f"<code>{html.escape(latex)}</code>"
    data = base64.b64encode(buffer.getvalue()).decode()
    alt = html.escape(latex, quote=True)
    return f'<img class="eq" src="data:image/png;base64,{data}" alt="{alt}" title="{alt}">'


def _markdown_table(frame, digits, latex_columns):
    def esc(text):
        return text.replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(esc(str(c)) for c in frame.columns) + " |", "|" + "---|" * len(frame.columns)]
    for _, row in frame.iterrows():
        cells = []
        for col in frame.columns:
            text = esc(_cell(row[col], digits))
            cells.append(f"${text}$" if col in latex_columns else text)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


_HTML = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: sans-serif; max-width: 1150px; margin: 2em auto; line-height: 1.45; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; font-size: 0.85em; display: block; overflow-x: auto; }}
th, td {{ border: 1px solid #bbb; padding: 3px 6px; vertical-align: top; }}
th {{ background: #eee; }}
td.pass {{ background: #dfd; }} td.fail {{ background: #fdd; }}
figure {{ margin: 1em 0; }} img {{ max-width: 100%; }} figcaption {{ font-size: 0.85em; color: #555; }}
img.eq {{ max-width: none; vertical-align: middle; }}
</style></head><body>
<h1>{title}</h1>
<p><small>Equations are typeset offline (matplotlib mathtext); hover one for its LaTeX source.</small></p>
{body}
</body></html>
"""
