"""Checks of a finished report folder shared by the integration tests."""

import json
from html.parser import HTMLParser
from pathlib import Path


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.links = [], []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.imgs.append(attrs["src"])
        if tag == "a":
            self.links.append(attrs["href"])


def check_report(folder: Path) -> dict:
    """Every report file exists, the HTML parses, every image and link it names exists."""
    for name in ("report.html", "summary.json", "manifest.json", "study.yaml", "report.json"):
        assert (folder / name).is_file(), name
    meta = json.loads((folder / "report.json").read_text())
    assert meta["figures"] and meta["tables"]
    for files in [*meta["figures"].values(), *meta["tables"].values()]:
        for f in files:
            assert (folder / f).is_file(), f
    page = _Page()
    page.feed((folder / "report.html").read_text())
    assert len(page.imgs) == len(meta["figures"])
    assert all(src.startswith("data:image/png;base64,") for src in page.imgs)
    for href in page.links:
        assert (folder / href).is_file(), href
    return json.loads((folder / "summary.json").read_text())
