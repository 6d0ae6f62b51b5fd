"""One self-contained HTML report of everything written into an output directory.

The reproductions (and studies or simulations) each write a folder with ``summary.md`` (the
source document's printed values next to the computed ones, its statements with their
verdicts) and PNG figures. :func:`write_report` turns every such folder into one section of a
single HTML file: the Markdown rendered, the figures embedded as data URIs, the style inline,
so the file opens anywhere without the folder beside it.
"""

from __future__ import annotations

import base64
import html
import re
from datetime import UTC, datetime
from pathlib import Path

import markdown

from compliant.errors import ReportInputError

__all__ = ["SECTION_ORDER", "write_report"]

#: Folders reported first, in this order; any other folder with a ``summary.md`` follows.
SECTION_ORDER = ("kazerooni", "amplification", "study", "schedule", "simulation")

#: A Markdown list item naming a figure of the folder, replaced by the embedded figure.
_FIGURE_ITEM = re.compile(r"^- `([^`/]+\.png)`\s*$", re.MULTILINE)
#: Verdict cells of the summaries' tables.
_VERDICT = re.compile(r"<td>(yes|NO|no)</td>")

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 78rem; margin: 2rem auto; padding: 0 1rem;
       color: #1b1b1b; line-height: 1.45; }
h1 { border-bottom: 2px solid #3b5b8c; padding-bottom: .3rem; }
h2 { margin-top: 2.2rem; border-bottom: 1px solid #ccd; }
table { border-collapse: collapse; margin: 1rem 0; font-size: .88rem; }
th, td { border: 1px solid #ccd; padding: .25rem .5rem; vertical-align: top; text-align: left; }
th { background: #eef1f7; }
td.pass { background: #e3f4e1; } td.fail { background: #fbe0e0; font-weight: bold; }
code { background: #f3f3f6; padding: 0 .2rem; }
figure { display: inline-block; margin: .8rem; max-width: 46rem; vertical-align: top; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .85rem; color: #444; }
nav ul { columns: 2; }
"""


def _figure(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    name = html.escape(path.name)
    return (
        f'<figure><img alt="{name}" src="data:image/png;base64,{data}">'
        f"<figcaption>{name}</figcaption></figure>"
    )


def _section(folder: Path, anchor: str) -> tuple[str, str]:
    """Title and HTML of one output folder."""
    text = (folder / "summary.md").read_text(encoding="utf-8")
    listed = _FIGURE_ITEM.findall(text)
    missing = [name for name in listed if not (folder / name).is_file()]
    if missing:
        raise ReportInputError(
            f"{folder / 'summary.md'} lists figures that are not in the folder: {missing}"
        )
    # The figure list becomes the embedded figures; PNGs not listed are appended after it.
    text = _FIGURE_ITEM.sub(lambda m: f"\n@@figure:{m.group(1)}@@\n", text)
    unlisted = sorted(p.name for p in folder.glob("*.png") if p.name not in listed)
    if unlisted:
        text += "\n\n## Further figures\n\n" + "\n".join(f"@@figure:{n}@@\n" for n in unlisted)
    body = markdown.markdown(text, extensions=["tables", "fenced_code"])
    body = re.sub(
        r"<p>@@figure:([^@]+)@@</p>", lambda m: _figure(folder / html.unescape(m.group(1))), body
    )
    body = _VERDICT.sub(
        lambda m: f'<td class="{"pass" if m.group(1) == "yes" else "fail"}">{m.group(1)}</td>',
        body,
    )
    first = re.search(r"<h1>(.*?)</h1>", body)
    title = re.sub(r"<[^>]+>", "", first.group(1)) if first else folder.name
    body = re.sub(r"<h1>(.*?)</h1>", rf'<h1 id="{anchor}">\1</h1>', body, count=1)
    return title, body


def write_report(out_dir: str | Path, filename: str = "report.html") -> Path:
    """Write ``out_dir/filename``: one HTML page holding every result folder of ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Directory that holds, or whose sub-folders (or their sub-folders) hold, a
        ``summary.md`` and PNG figures (as written by ``compliant reproduce``, ``compliant
        study run`` and ``compliant analyze --out``).
    filename : str
        Name of the report inside ``out_dir``.

    Returns
    -------
    Path
        The report written.

    Raises
    ------
    ReportInputError
        If ``out_dir`` does not exist, holds no folder with a ``summary.md``, or a summary
        lists a figure that is missing.
    """
    root = Path(out_dir)
    if not root.is_dir():
        raise ReportInputError(f"output directory {str(root)!r} does not exist")
    # A result folder, or one folder below it (a study store keeps its summary in summary/).
    folders = [
        p.parent
        for pattern in ("summary.md", "*/summary.md", "*/*/summary.md")
        for p in root.glob(pattern)
    ]
    if not folders:
        raise ReportInputError(
            f"{str(root)!r} holds no results (no sub-folder with a summary.md); run "
            "`compliant reproduce kazerooni --out DIR` or `compliant reproduce amplification` first"
        )
    rank = {name: i for i, name in enumerate(SECTION_ORDER)}
    keys = {f: f.relative_to(root).as_posix() if f != root else root.name for f in folders}
    folders.sort(key=lambda f: (rank.get(keys[f].split("/")[0], len(rank)), keys[f]))
    anchors = [keys[f].replace("/", "-") for f in folders]
    sections = [_section(f, a) for f, a in zip(folders, anchors, strict=True)]
    from compliant import __version__

    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    toc = "".join(
        f'<li><a href="#{a}">{html.escape(title)}</a></li>'
        for a, (title, _) in zip(anchors, sections, strict=True)
    )
    page = (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>compliant report</title><style>{_STYLE}</style></head><body>"
        f"<header><p>compliant {html.escape(__version__)} · written {stamp} · "
        f"{len(sections)} result sets</p><nav><ul>{toc}</ul></nav></header>"
        + "".join(f"<section>{body}</section>" for _, body in sections)
        + "</body></html>"
    )
    path = root / filename
    path.write_text(page, encoding="utf-8")
    return path
