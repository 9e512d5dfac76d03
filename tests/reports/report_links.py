"""What a browser would find broken in a report page, read with the standard library (html.parser).

No headless browser can be installed from PyPI here (Playwright's wheel installs, but `playwright install chromium`
downloads a browser build, which this workplace cannot fetch), so the page is checked as a browser would load it:
every <img> must resolve to a decodable image, every in-page link to an element with that id, and every relative
link to a file beside the page.
"""

from __future__ import annotations

import base64
import binascii
import io
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

from PIL import Image, UnidentifiedImageError


class _Page(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.images: list[str | None] = []
        self.links: list[str] = []
        self.ids: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id") is not None:
            self.ids.append(attrs["id"])
        if tag == "a" and attrs.get("name"):  # the older anchor form resolves a fragment too
            self.ids.append(attrs["name"])
        if tag == "img":
            self.images.append(attrs.get("src"))
        if tag == "a" and attrs.get("href") is not None:
            self.links.append(attrs["href"])


def _image_problem(src: str | None, folder: Path) -> str | None:
    """Why this src would show a broken image, or None."""
    if not src:
        return "an <img> without src"
    if src.startswith("data:"):
        header, _, payload = src.partition(",")
        if not header.endswith(";base64"):
            return f"a data URI that is not base64: {header[:40]}"
        try:
            data = base64.b64decode(payload, validate=True)
        except (binascii.Error, ValueError) as err:
            return f"a data URI whose base64 does not decode ({err})"
    else:
        url = urlparse(src)
        if url.scheme or url.netloc:
            return f"an image from outside the page's folder: {src[:80]}"
        path = folder / unquote(url.path)
        if not path.is_file():
            return f"an image file that does not exist: {src}"
        data = path.read_bytes()
    try:
        with Image.open(io.BytesIO(data)) as image:
            image.load()  # decodes every pixel: a truncated PNG fails here, not at open
            if image.width == 0 or image.height == 0:
                return f"an empty image: {src[:60]}"
    except (UnidentifiedImageError, OSError, SyntaxError) as err:
        return f"an image that does not decode ({err}): {src[:60]}"
    return None


def page_problems(html_path: Path) -> tuple[list[str], dict]:
    """The problems a reader would meet on the page, and what was checked (counts of images, links and ids)."""
    page = _Page()
    page.feed(html_path.read_text(encoding="utf-8"))
    page.close()
    problems = []
    ids = set(page.ids)
    problems += [f"the id {i!r} appears more than once" for i in sorted(ids) if page.ids.count(i) > 1]
    for src in page.images:
        if problem := _image_problem(src, html_path.parent):
            problems.append(problem)
    for href in page.links:
        url = urlparse(href)
        if href.startswith("#"):
            if unquote(href[1:]) not in ids:
                problems.append(f"a link to #{href[1:]} with no element of that id")
        elif not (url.scheme or url.netloc) and not (html_path.parent / unquote(url.path)).exists():
            problems.append(f"a link to a file that does not exist: {href}")
    checked = {"images": len(page.images), "links": len(page.links), "ids": len(ids)}
    return problems, checked
