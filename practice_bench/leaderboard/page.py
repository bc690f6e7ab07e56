"""index.html: the leaderboard as one static page, from leaderboard.json's numbers.

No server and nothing from the network: the style and the script are inline (and allowed by
their SHA-256 in the page's Content-Security-Policy, which lets nothing else load but the
figures beside the page), the figures are SVG files in ``figures/``. The tables are plain HTML,
readable without JavaScript; a few lines of it sort a table by the column whose heading is
clicked (numbers by the ``data-value`` each cell carries, text alphabetically, cells without a
value last). Each entry's provenance and write-up follow the figures; a write-up is Markdown
rendered without raw HTML or images, so a submission cannot put a script or a remote fetch on
the page.
"""

from __future__ import annotations

import base64
import hashlib
import html
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from practice_bench.results import atomic_write

from .build import Column, cell_text, columns
from .scores import format_estimate

STYLE = """
body { font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 92rem; padding: 0 1rem;
  color: #1b1b1b; line-height: 1.45; }
h1 { margin-bottom: 0.2rem; }
.note { color: #444; max-width: 60rem; }
.scroll { overflow-x: auto; }
table.board { border-collapse: collapse; font-size: 0.86rem; margin: 0.5rem 0 1.5rem; }
table.board th, table.board td { border-bottom: 1px solid #ddd; padding: 0.3rem 0.5rem;
  text-align: right; white-space: nowrap; }
table.board th { background: #f3f3f3; cursor: pointer; user-select: none;
  vertical-align: bottom; white-space: normal; min-width: 4rem; }
table.board th[aria-sort="ascending"]::after { content: " \\25B2"; }
table.board th[aria-sort="descending"]::after { content: " \\25BC"; }
table.board td.text, table.board th.text { text-align: left; }
table.board tbody tr:hover { background: #f7f7ff; }
table.board tbody tr:nth-child(even) { background: #fbfbfb; }
table.board .ci { color: #777; font-size: 0.92em; }
table.board td[data-key="entry"] { font-weight: 600; }
figure { margin: 1rem 0 2rem; }
figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #444; font-size: 0.9rem; }
section.entry { border-top: 1px solid #ccc; padding-top: 0.5rem; margin-top: 1.5rem; }
dl.provenance { display: grid; grid-template-columns: max-content 1fr; gap: 0.15rem 1rem;
  font-size: 0.88rem; }
dl.provenance dt { color: #555; }
dl.provenance dd { margin: 0; word-break: break-all; }
.writeup { background: #fafafa; border-left: 3px solid #ccd; padding: 0.2rem 1rem; }
code { font-size: 0.9em; }
"""

SCRIPT = """
// Sort a table by the column whose heading is clicked: numbers by data-value, text
// alphabetically, cells without a value last; a second click reverses the order.
for (const table of document.querySelectorAll("table.board")) {
  const headings = [...table.tHead.rows[0].cells];
  headings.forEach((heading, column) => {
    heading.tabIndex = 0;
    const sort = () => {
      const descending = heading.getAttribute("aria-sort") === "ascending";
      headings.forEach((other) => other.setAttribute("aria-sort", "none"));
      heading.setAttribute("aria-sort", descending ? "descending" : "ascending");
      const numeric = heading.dataset.type !== "text";
      const rows = [...table.tBodies[0].rows];
      rows.sort((a, b) => {
        const x = a.cells[column].dataset.value, y = b.cells[column].dataset.value;
        if (x === "" || y === "") return (x === "") - (y === "");
        const order = numeric ? Number(x) - Number(y) : x.localeCompare(y);
        return descending ? -order : order;
      });
      table.tBodies[0].append(...rows);
    };
    heading.addEventListener("click", sort);
    heading.addEventListener("keydown", (event) => {
      if (event.key === "Enter" || event.key === " ") { event.preventDefault(); sort(); }
    });
  });
}
"""


def _digest(text: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode()).digest()).decode() + "'"


POLICY = (
    "default-src 'none'; img-src 'self' file:; "
    f"style-src {_digest(STYLE)}; script-src {_digest(SCRIPT)}; "
    "base-uri 'none'; form-action 'none'"
)


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def render_markdown(text: str) -> str:
    """A write-up as HTML: CommonMark without raw HTML and without images (nothing fetched)."""
    from markdown_it import MarkdownIt

    parser = MarkdownIt("commonmark", {"html": False}).disable("image")
    return parser.render(text)


def sort_value(column: Column, row: Mapping[str, Any]) -> str:
    """What a cell sorts by: an estimate's point, a number as Python writes it (exactly the
    JSON's value), text as it is; empty where there is none."""
    value = column.value(row)
    if column.kind == "estimate":
        value = None if value is None else value["value"]
    return "" if value is None else (value if isinstance(value, str) else repr(value))


def _table(data: Mapping[str, Any], division: str) -> list[str]:
    table_columns = columns(data)
    rows = [row for row in data["entries"] if row["division"] == division]
    lines = [
        f'<div class="scroll"><table class="board" id="board-{division}" '
        f'data-division="{division}">',
        "<thead><tr>",
    ]
    for column in table_columns:
        kind = "text" if column.kind == "text" else "number"
        klass = ' class="text"' if kind == "text" else ""
        lines.append(
            f'<th scope="col" data-key="{column.key}" data-type="{kind}"{klass} '
            f'aria-sort="none">{_e(column.title)}</th>'
        )
    lines += ["</tr></thead>", "<tbody>"]
    for row in rows:
        cells = []
        for column in table_columns:
            text = _e(cell_text(column, row))
            if column.kind == "estimate" and " [" in text:
                # The interval in a lighter grey, so the column reads by its point estimates.
                point, interval = text.split(" [", 1)
                text = f'{point} <span class="ci">[{interval}</span>'
            if column.key == "entry":
                text = f'<a href="#entry-{_e(row["entry"])}">{text}</a>'
            klass = ' class="text"' if column.kind == "text" else ""
            cells.append(
                f'<td data-key="{column.key}" data-value="{_e(sort_value(column, row))}"'
                f"{klass}>{text}</td>"
            )
        lines.append(f'<tr data-entry="{_e(row["entry"])}">' + "".join(cells) + "</tr>")
    lines += ["</tbody></table></div>"]
    return lines


def _link(url: Any) -> str:
    """A submission's link: a hyperlink only for http(s), text otherwise."""
    text = _e(url)
    if isinstance(url, str) and url.startswith(("https://", "http://")):
        return f'<a href="{text}" rel="noopener noreferrer nofollow">{text}</a>'
    return text


def _entry(row: Mapping[str, Any], writeup: str) -> list[str]:
    provenance, submission = row["provenance"], row["submission"]
    machine = provenance["machine"]
    commit = f"{provenance['commit']}" + (" (uncommitted changes)" if provenance["dirty"] else "")
    options = "; ".join(
        f"{game}: {', '.join(f'{k} = {v}' for k, v in sorted(values.items())) or 'defaults'}"
        for game, values in (submission["options"] or {}).items()
    )
    facts = [
        ("division", row["division"]),
        ("method", row["method"]),
        ("rank band", f"{row['rank_band']} (position {row['position']} in its division)"),
        ("normalised IQM", format_estimate(row["aggregate"]["final"])),
        ("authors", ", ".join(submission["authors"] or [])),
        ("contact", submission["contact"]),
        ("licence", submission["license"]),
        ("options", options),
        ("tuning seeds", ", ".join(map(str, submission["tuning_seeds"] or [])) or "none"),
        ("submission digest", provenance["submission_sha256"]),
        ("method code SHA-256", provenance["method_sha256"]),
        ("entry digest (MANIFEST.json)", provenance["entry_sha256"]),
        ("practice-bench commit", commit),
        ("source digest", provenance["source_digest"]),
        (
            "machine",
            f"{machine['cpu_model']}, {machine['cores']} cores ({machine['architecture']}), "
            f"torch {machine['torch']} ({machine['torch_capability']}), "
            f"{machine['torch_threads']} torch thread(s)",
        ),
        ("sandbox", provenance["sandbox"]),
        ("scored", f"{provenance['scored']} in {provenance['seconds']} s"),
        ("verification", row["verification"]),
    ]
    failures = row["runs"]["failures"]
    if failures:
        facts.append(
            (
                "failed runs",
                "; ".join(f"{f['game']} seed {f['seed']}: {f['error']}" for f in failures),
            )
        )
    name = _e(row["entry"])
    lines = [
        f'<section class="entry" id="entry-{name}">',
        f"<h3>{name}</h3>",
        f'<p class="note">{_e(submission["description"])} {_link(submission["link"])}</p>',
        '<dl class="provenance">',
    ]
    lines += [f"<dt>{_e(key)}</dt><dd>{_e(value)}</dd>" for key, value in facts]
    lines += [
        "</dl>",
        "<details open><summary>Write-up (the submission's README.md)</summary>",
        f'<div class="writeup">{render_markdown(writeup)}</div>',
        "</details>",
        "</section>",
    ]
    return lines


def render_page(data: Mapping[str, Any], writeups: Mapping[str, str]) -> str:
    """The page's HTML (module docstring)."""
    suite = data["suite"]
    title = f"Leaderboard {data['leaderboard']}"
    games = ", ".join(
        f"{_e(game)} (random {spec['random_score']:g}, reference {spec['reference_score']:g})"
        for game, spec in data["games"].items()
    )
    lines = [
        "<!doctype html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{_e(POLICY)}">',
        '<meta name="referrer" content="no-referrer">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(title)}</title>",
        f"<style>{STYLE}</style>",
        "</head>",
        "<body>",
        f"<h1>{_e(title)}</h1>",
        f'<p class="note">Suite <code>{_e(suite["name"])}</code> version {suite["version"]} '
        f"(digest <code>{_e(suite['digest'])}</code>), scoring seeds "
        f"{_e(', '.join(map(str, data['seeds'])))}; games and anchors: {games}. Generated by "
        "<code>practice-bench leaderboard build</code> from verified entries "
        "(<code>leaderboard.json</code> is the source of truth).</p>",
        '<p class="note">Each score is the interquartile mean over seeds with its 95 % '
        "stratified-bootstrap interval. <em>Normalised IQM</em>: the IQM of the normalised final "
        "scores, (score − random) / (reference − random), over all games × seeds; a failed run "
        "scores as the random player. <em>P(&gt; match_only)</em>: the probability that a run of "
        "the entry beats a run of match_only on a random game; <em>P(&gt; extra_matches)</em>: "
        "the same against extra_matches on the AUC by env steps, at equal env steps. Entries "
        "whose intervals overlap share a rank band; the two divisions are ranked apart. Click a "
        "column's heading to sort by it.</p>",
    ]
    if data["held_out"] is not None:
        state = "published" if data["held_out"]["published"] else "secret until the version closes"
        lines.append(
            f'<p class="note"><em>Held-out IQM</em>: the normalised IQM on '
            f"{data['held_out']['seeds']} held-out seeds ({state}; committed SHA-256 "
            f"<code>{_e(data['held_out']['sha256'])}</code>).</p>"
        )
    for division, names in data["divisions"].items():
        if names:
            lines.append(f"<h2>{_e(division.capitalize())} division</h2>")
            lines += _table(data, division)
    lines.append("<h2>Figures</h2>")
    for figure in data["figures"]:
        identifier = Path(figure["file"]).stem
        lines += [
            f'<figure id="figure-{_e(identifier)}">',
            f'<img src="{_e(figure["file"])}" alt="{_e(figure["alt"])}">',
            f"<figcaption>{_e(figure['title'])}</figcaption>",
            "</figure>",
        ]
    lines.append("<h2>Entries</h2>")
    for row in data["entries"]:
        lines += _entry(row, writeups.get(row["entry"], ""))
    lines += [f"<script>{SCRIPT}</script>", "</body>", "</html>"]
    return "\n".join(lines) + "\n"


def write_page(path: Path, data: Mapping[str, Any], writeups: Mapping[str, str]) -> Path:
    text = render_page(data, writeups)
    atomic_write(Path(path), lambda temporary: temporary.write_text(text))
    return Path(path)
