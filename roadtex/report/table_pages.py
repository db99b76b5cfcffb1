"""A result table as a self-contained HTML page for the Snakemake report.

Snakemake's report shows HTML in a frame but offers a CSV only for download,
so each table the study writes (``results/tables/<name>.csv`` with its
Markdown page ``<name>.md`` and, for the thesis's tables, a provenance
sidecar ``<name>.json``) is also written as ``results/report/tables/<name>.html``:
the Markdown page's title, the CSV's values (four significant digits, as
in the Markdown), the page's notes and, where there is a sidecar, what made
the numbers (config digest, seed, commit). The CSV stays the record; the page
is only its view.
"""

from __future__ import annotations

import html
import json
import numbers
from pathlib import Path

import pandas as pd

from roadtex.errors import InputError

__all__ = ["parse_markdown_page", "table_page"]

_STYLE = """
body { font-family: sans-serif; font-size: 13px; margin: 1em; color: #222; }
h1 { font-size: 17px; }
table { border-collapse: collapse; margin: 0.8em 0; }
th, td { border: 1px solid #bbb; padding: 2px 6px; text-align: right; white-space: nowrap; }
th { background: #eee; }
td.text { text-align: left; white-space: normal; max-width: 40em; }
p.note { max-width: 60em; }
p.provenance { color: #555; font-size: 12px; }
"""


def parse_markdown_page(text: str, path: str | Path) -> tuple[str, list[str]]:
    """Title and note paragraphs of a page written by :func:`roadtex.tables.markdown.write_table`.

    Raises
    ------
    InputError
        When the page has no ``# title`` line or no table.
    """
    lines = text.splitlines()
    titles = [ln[2:].strip() for ln in lines if ln.startswith("# ")]
    if not titles:
        raise InputError(path, "title", "no '# title' line; expected a table page written by roadtex")
    if not any(ln.startswith("|") for ln in lines):
        raise InputError(path, "table", "no Markdown table ('|' rows) found")
    notes, para = [], []
    seen_table = False
    for ln in lines:
        if ln.startswith("|"):
            seen_table = True
            continue
        if not seen_table or ln.startswith("# "):
            continue
        if ln.strip():
            para.append(ln.strip())
        elif para:
            notes.append(" ".join(para))
            para = []
    if para:
        notes.append(" ".join(para))
    return titles[0], notes


def _cell(value) -> tuple[str, str]:
    """Text and class of a cell: numbers right-aligned (floats to four digits), text left."""
    if value is None or (isinstance(value, float) and pd.isna(value)):
        return "", ""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, numbers.Integral)):
        return f"{value:.4g}", ""
    if isinstance(value, (bool, numbers.Integral)):
        return str(value), ""
    return str(value), "text"


def _provenance_line(sidecar: dict, path) -> str:
    try:
        git = sidecar.get("git") or {}
        commit = git.get("commit")
        made = (f"commit {commit[:12]}" + (" with local changes" if git.get("dirty") else "")) if commit else \
            f"no git commit ({git.get('reason', 'unknown')})"
        return (f"Made with config {sidecar['config_sha256'][:12]} (SHA-256 of the validated config), "
                f"seed {sidecar['seed']}, Python {sidecar['python']}, roadtex "
                f"{sidecar['packages'].get('roadtex')}, {made}.")
    except (KeyError, TypeError, AttributeError) as exc:
        raise InputError(path, str(exc).strip("'"), "missing or malformed; expected the provenance "
                         "sidecar of roadtex.provenance") from None


def table_page(csv_path: str | Path, md_path: str | Path, sidecar_path: str | Path | None = None) -> str:
    """The HTML page of one table (see the module notes).

    Raises
    ------
    InputError
        When a file is missing, the CSV is empty or unreadable, the Markdown
        page has no title or table, or the sidecar is not the provenance JSON.
    """
    for p in (csv_path, md_path) + ((sidecar_path,) if sidecar_path else ()):
        if not Path(p).is_file():
            raise InputError(p, "file", "missing; expected a table file of results/tables")
    try:
        df = pd.read_csv(csv_path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(csv_path, "file", f"not a readable CSV table ({exc})") from None
    if df.columns.empty:
        raise InputError(csv_path, "columns", "none; expected a result table")
    title, notes = parse_markdown_page(Path(md_path).read_text(), md_path)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    rows = []
    for row in df.itertuples(index=False):
        cells = []
        for v in row:
            text, cls = _cell(v)
            cells.append(f'<td class="{cls}">{html.escape(text)}</td>' if cls else f"<td>{html.escape(text)}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    body = [f"<h1>{html.escape(title)}</h1>",
            f'<table><thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table>']
    body += [f'<p class="note">{html.escape(n)}</p>' for n in notes]
    if sidecar_path:
        try:
            sidecar = json.loads(Path(sidecar_path).read_text())
        except json.JSONDecodeError as exc:
            raise InputError(sidecar_path, "file", f"not JSON ({exc})") from None
        body.append(f'<p class="provenance">{html.escape(_provenance_line(sidecar, sidecar_path))}</p>')
    body.append(f'<p class="provenance">Source: {html.escape(Path(csv_path).name)} ({len(df)} rows).</p>')
    return ("<!doctype html>\n<html><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
