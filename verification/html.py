"""Markdown report -> one self-contained HTML file.

The Markdown is converted with the ``markdown`` package (tables and fenced code extensions);
every local image is embedded as a base64 ``data:`` URI and the stylesheet is inline, so the
file opens anywhere with no network and no sibling files. Links to the CSV/TeX tables stay
relative: they are downloads, not resources the page needs to render.
"""

from __future__ import annotations

import base64
import html
import mimetypes
import re
from pathlib import Path

STYLE = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 70em; padding: 0 1em; color: #1b1b1b; line-height: 1.45; }
h1, h2, h3 { line-height: 1.2; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: 0.92em; }
th, td { border: 1px solid #c8c8c8; padding: .25em .6em; text-align: left; }
th { background: #f0f0f0; } tr:nth-child(even) td { background: #fafafa; }
code { background: #f3f3f3; padding: 0 .2em; border-radius: 3px; font-size: 0.92em; }
pre { background: #f6f6f6; padding: .6em; overflow-x: auto; font-size: 0.85em; }
pre code { background: none; padding: 0; }
img { max-width: 100%; height: auto; border: 1px solid #e4e4e4; }
blockquote { margin: .5em 0; padding: .2em 1em; border-left: 4px solid #ddd; color: #333; }
strong { color: inherit; } .missing { color: #b00020; }
"""

_IMG = re.compile(r"<img\b[^>]*>", re.IGNORECASE)
_SRC = re.compile(r'\bsrc="([^"]*)"', re.IGNORECASE)


def _data_uri(path: Path) -> str:
    mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def embed_images(body: str, base_dir: Path) -> str:
    """Replace local ``<img src>`` by data URIs; a missing file becomes a visible marker.

    Remote sources are dropped the same way: a self-contained report must not fetch.
    """

    def repl(m: re.Match[str]) -> str:
        tag = m.group(0)
        found = _SRC.search(tag)
        if not found:
            return tag
        src = html.unescape(found.group(1))
        if src.startswith("data:"):
            return tag
        path = Path(base_dir) / src
        if "://" not in src and not src.startswith("//") and path.is_file():
            return tag[: found.start(1)] + _data_uri(path) + tag[found.end(1):]
        return f'<span class="missing">[figure not available: {html.escape(src)}]</span>'

    return _IMG.sub(repl, body)


def markdown_to_html(md_text: str, base_dir: Path, title: str) -> str:
    import markdown

    body = markdown.markdown(md_text, extensions=["tables", "fenced_code"],
                             output_format="html")
    body = embed_images(body, Path(base_dir))
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n"
        f"<body>\n{body}\n</body>\n</html>\n"
    )
