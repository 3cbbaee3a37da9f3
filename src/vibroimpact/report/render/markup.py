"""The document's blocks as Markdown and as self-contained HTML."""

from __future__ import annotations

import base64
import html
import re

from .text import Block

__all__ = ["to_markdown", "to_html"]


def _inline_html(text: str) -> str:
    t = html.escape(text, quote=False)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    t = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", t)
    t = re.sub(r"(?<![\w*])\*([^*\s][^*]*)\*(?![\w*])", r"<em>\1</em>", t)
    return t


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def to_markdown(blocks: list[Block]) -> str:
    r"""Return the blocks as Markdown; figures reference the PNG files next to it.

    Examples
    --------
    >>> print(to_markdown([("h2", "A"), ("table", ["x", "y"], [["1", "a|b"]])]), end="")
    ## A
    <BLANKLINE>
    | x | y |
    | --- | --- |
    | 1 | a\|b |
    """
    out: list[str] = []
    for b in blocks:
        kind = b[0]
        if kind in ("h1", "h2", "h3"):
            out.append("#" * int(kind[1]) + " " + b[1])
        elif kind == "p":
            out.append(b[1])
        elif kind == "list":
            out.append("\n".join(f"- {item}" for item in b[1]))
        elif kind == "table":
            header, rows = b[1], b[2]
            lines = [
                "| " + " | ".join(_md_cell(h) for h in header) + " |",
                "|" + "|".join(" --- " for _ in header) + "|",
            ]
            lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
            out.append("\n".join(lines))
        elif kind == "figure":
            out.append(f"![{b[2]}]({b[1]})\n\n*{b[2]}*")
        elif kind == "code":
            out.append("```\n" + b[1] + "\n```")
        else:  # pragma: no cover
            raise ValueError(kind)
    return "\n\n".join(out) + "\n"


_CSS = """
body { font-family: system-ui, -apple-system, Segoe UI, Helvetica, Arial, sans-serif;
       max-width: 1150px; margin: 2em auto; padding: 0 1em; line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; vertical-align: top; text-align: left; }
th { background: #eee; }
code { background: #f3f3f3; padding: 0 0.2em; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-style: italic; font-size: 0.92em; }
"""


def _html_block(b: Block, images: dict[str, bytes]) -> str:
    kind = b[0]
    if kind in ("h1", "h2", "h3"):
        return f"<{kind}>{_inline_html(b[1])}</{kind}>"
    if kind == "p":
        return f"<p>{_inline_html(b[1])}</p>"
    if kind == "list":
        return "<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in b[1]) + "</ul>"
    if kind == "table":
        head = "".join(f"<th>{_inline_html(str(h))}</th>" for h in b[1])
        body = "".join(
            "<tr>" + "".join(f"<td>{_inline_html(str(c))}</td>" for c in r) + "</tr>" for r in b[2]
        )
        return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
    if kind == "figure":
        data = base64.b64encode(images[b[1]]).decode("ascii")
        return (
            f'<figure><img alt="{html.escape(b[1])}" src="data:image/png;base64,{data}">'
            f"<figcaption>{_inline_html(b[2])}</figcaption></figure>"
        )
    if kind == "code":
        return f"<pre>{html.escape(b[1])}</pre>"
    raise ValueError(kind)  # pragma: no cover


def to_html(blocks: list[Block], images: dict[str, bytes]) -> str:
    """Return the blocks as self-contained HTML (the PNGs embedded as data URIs).

    Parameters
    ----------
    blocks : list of Block
        The document (:func:`~vibroimpact.report.build_document`).
    images : dict of str to bytes
        The PNG files' contents by file name.

    Returns
    -------
    str
        The HTML page.
    """
    title = next((b[1] for b in blocks if b[0] == "h1"), "vibroimpact report")
    out = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f"<title>{html.escape(title)}</title>",
        f"<style>{_CSS}</style>",
        "</head>",
        "<body>",
    ]
    out += [_html_block(b, images) for b in blocks]
    out += ["</body>", "</html>"]
    return "\n".join(out) + "\n"
