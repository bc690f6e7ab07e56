"""index.html: the leaderboard as one static page, from leaderboard.json's numbers.

No server and nothing from the network: the style and the script are inline (and allowed by
their SHA-256 in the page's Content-Security-Policy, which lets nothing else load but the
figures beside the page), the figures are SVG files in ``figures/``. The tables are plain HTML,
readable without JavaScript; a few lines of it sort a table by the column whose heading is
clicked (numbers by the ``data-value`` each cell carries, text alphabetically, cells without a
value last). Each entry's provenance and write-up follow the figures; a write-up is Markdown
rendered without raw HTML or images, so a submission cannot put a script or a remote fetch on
the page.

At the top: the board's date (its newest entry's scoring), the suite's boards of every version,
linked, and a banner on a closed board or on one still being scored (standing.standing). Below
the notes, the version of the score definitions the figures follow (standing.scoring_said; the
paragraph's ``data-version`` holds it). Each division's table holds the scores, the failed runs
and what differs between entries, narrow enough for a 1,280 px window; the per-game scores, env
steps and digests are in a table a click away (a ``details`` element), and a column that tells
no entry from another is said in a sentence instead (columns.shown_columns). The failed runs have
a section of their own, and each game's curves say whose runs failed.
"""

from __future__ import annotations

import base64
import hashlib
import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from practice_bench.results import atomic_write

from .board_files import PAGE_FILE
from .columns import SINGLE_POINT, Column, Shown, cell_text, columns, shown_columns
from .ranking import format_estimate
from .standing import as_of, banner, curve_failures, scoring_of, scoring_said, versions_said

STYLE = """
body { font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 92rem; padding: 0 1rem;
  color: #1b1b1b; line-height: 1.45; }
h1 { margin-bottom: 0.2rem; }
.note { color: #444; max-width: 60rem; }
.as-of { color: #444; margin-top: 0; }
nav.versions { font-size: 0.95rem; margin: 0.4rem 0; }
.banner { background: #fff4d6; border: 1px solid #e0b84c; border-radius: 4px; max-width: 60rem;
  padding: 0.6rem 0.9rem; margin: 0.8rem 0; }
.scroll { overflow-x: auto; }
table.board { border-collapse: collapse; font-size: 0.86rem; margin: 0.5rem 0 1rem; }
table.board th, table.board td { border-bottom: 1px solid #ddd; padding: 0.3rem 0.4rem;
  text-align: right; white-space: nowrap; vertical-align: top; }
table.board th { background: #f3f3f3; cursor: pointer; user-select: none; font-size: 0.94em;
  vertical-align: bottom; white-space: normal; min-width: 3rem; max-width: 9rem; }
table.board th[aria-sort="ascending"]::after { content: " \\25B2"; }
table.board th[aria-sort="descending"]::after { content: " \\25BC"; }
table.board td.text, table.board th.text { text-align: left; }
table.board td.text:not([data-key="entry"]) { white-space: normal; min-width: 7rem; }
table.board tbody tr:hover { background: #f7f7ff; }
table.board tbody tr:nth-child(even) { background: #fbfbfb; }
table.board .ci { color: #777; font-size: 0.88em; display: block; }
table.board td[data-key="entry"] { font-weight: 600; }
details.games { margin: 0 0 1.5rem; }
details.games summary { cursor: pointer; color: #224; }
ul.left-out { color: #444; font-size: 0.9rem; max-width: 60rem; }
table.failures { border-collapse: collapse; font-size: 0.86rem; }
table.failures th, table.failures td { border-bottom: 1px solid #ddd; padding: 0.25rem 0.5rem;
  text-align: left; vertical-align: top; }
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


def _table(
    data: Mapping[str, Any], division: str, shown: Shown, identifier: str, table_class: str
) -> list[str]:
    """A division's rows in the columns ``shown`` keeps."""
    rows = [row for row in data["entries"] if row["division"] == division]
    opening = f'<table class="{table_class}" id="{identifier}" data-division="{division}">'
    lines = [f'<div class="scroll">{opening}', "<thead><tr>"]
    for column in shown.columns:
        kind = "text" if column.kind == "text" else "number"
        align = ' class="text"' if kind == "text" else ""
        mark = '<span class="mark"> *</span>' if column.key in shown.single_point else ""
        lines.append(
            f'<th scope="col" data-key="{column.key}" data-type="{kind}"{align} '
            f'aria-sort="none">{_e(column.title)}{mark}</th>'
        )
    lines += ["</tr></thead>", "<tbody>"]
    for row in rows:
        cells = []
        for column in shown.columns:
            text = _e(cell_text(column, row))
            if column.kind == "estimate" and " [" in text:
                # The interval in a lighter grey, so the column reads by its point estimates.
                point, interval = text.split(" [", 1)
                text = f'{point} <span class="ci">[{interval}</span>'
            if column.key == "entry":
                text = f'<a href="#entry-{_e(row["entry"])}">{text}</a>'
            if column.key == "failed_runs" and row["runs"]["failed"]:
                text = f'<a href="#failed-runs">{text}</a>'
            align = ' class="text"' if column.kind == "text" else ""
            cells.append(
                f'<td data-key="{column.key}" data-value="{_e(sort_value(column, row))}"'
                f"{align}>{text}</td>"
            )
        lines.append(f'<tr data-entry="{_e(row["entry"])}">' + "".join(cells) + "</tr>")
    lines += ["</tbody></table></div>"]
    return lines


def _said(pieces: Sequence[tuple[str, str]], where: Mapping[str, Any]) -> str:
    """Banner pieces as HTML: each board's name a link to its page, where it has one."""
    built = {version["board"]: version["built"] for version in where["versions"]}
    found = []
    for kind, text in pieces:
        if kind != "board":
            found.append(_e(text))
        elif text == where["this"]:
            found.append(f"<strong>{_e(text)}</strong>")
        elif built.get(text):
            found.append(f'<a href="../{_e(text)}/{PAGE_FILE}">{_e(text)}</a>')
        else:
            found.append(_e(text))
    return "".join(found)


def _failures(data: Mapping[str, Any]) -> list[str]:
    failures = [(row["entry"], f) for row in data["entries"] for f in row["runs"]["failures"]]
    lines = ['<h2 id="failed-runs">Failed runs</h2>']
    if not failures:
        return [*lines, '<p class="note">None: every run of every entry completed.</p>']
    lines += [
        '<p class="note">A failed run scores as the random player; none is dropped or retried.</p>',
        '<table class="failures"><thead><tr><th>entry</th><th>game</th><th>seed</th>'
        "<th>outcome</th><th>error</th></tr></thead><tbody>",
    ]
    for name, failure in failures:
        lines.append(
            f'<tr data-entry="{_e(name)}"><td>{_e(name)}</td><td>{_e(failure["game"])}</td>'
            f"<td>{_e(failure['seed'])}</td><td>{_e(failure['outcome'])}</td>"
            f"<td>{_e(failure['error'])}</td></tr>"
        )
    return [*lines, "</tbody></table>"]


def _link(url: Any) -> str:
    """A submission's link: a hyperlink only for http(s), text otherwise."""
    text = _e(url)
    if isinstance(url, str) and url.startswith(("https://", "http://")):
        return f'<a href="{text}" rel="noopener noreferrer nofollow">{text}</a>'
    return text


def _entry(row: Mapping[str, Any], writeup: str | None) -> list[str]:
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
    lines.append("</dl>")
    if writeup is None:
        lines.append(
            '<p class="note">The submission\'s write-up has changed since this entry was '
            "scored, so it is not shown here.</p>"
        )
    else:
        lines += [
            "<details open><summary>Write-up (the submission's README.md)</summary>",
            f'<div class="writeup">{render_markdown(writeup)}</div>',
            "</details>",
        ]
    lines.append("</section>")
    return lines


def render_page(
    data: Mapping[str, Any], writeups: Mapping[str, str | None], where: Mapping[str, Any]
) -> str:
    """The page's HTML (module docstring); ``where``: standing.standing's answer for the board,
    ``writeups``: each entry's write-up (None where it is not the one scored)."""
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
        f'<p class="as-of" id="as-of">{_e(as_of(data))}</p>',
        f'<nav class="versions" id="versions">Boards of suite <code>{_e(suite["name"])}</code>: '
        f"{_said(versions_said(where), where)}.</nav>",
    ]
    pieces = banner(data, where)
    if pieces is not None:
        state = "closed" if where["closed"] else "scoring"
        lines.append(
            f'<p class="banner" id="banner" role="status" data-state="{state}">'
            f"{_said(pieces, where)}</p>"
        )
    lines += [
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
        f'<p class="note" id="scoring" data-version="{scoring_of(data)["version"]}">'
        f"{_e(scoring_said(data))}</p>",
    ]
    if data["held_out"] is not None:
        state = "published" if data["held_out"]["published"] else "secret until the version closes"
        lines.append(
            f'<p class="note"><em>Held-out IQM</em>: the normalised IQM on '
            f"{data['held_out']['seeds']} held-out seeds ({state}; committed SHA-256 "
            f"<code>{_e(data['held_out']['sha256'])}</code>).</p>"
        )
    main, per_game = shown_columns(data, "main"), shown_columns(data, "games")
    entry_column = next(column for column in columns(data) if column.key == "entry")
    per_game = Shown([entry_column, *per_game.columns], per_game.left_out, per_game.single_point)
    for division, names in data["divisions"].items():
        if names:
            lines.append(f"<h2>{_e(division.capitalize())} division</h2>")
            lines += _table(data, division, main, f"board-{division}", "board")
            lines.append(
                f'<details class="games" id="games-{_e(division)}"><summary>Per-game final '
                "scores, env steps and digests</summary>"
            )
            lines += _table(data, division, per_game, f"games-{division}-table", "board per-game")
            lines.append("</details>")
    if main.single_point or per_game.single_point:
        lines.append(f'<p class="note" id="single-point">* {_e(SINGLE_POINT.capitalize())}.</p>')
    left_out = main.left_out + per_game.left_out
    if left_out:
        lines.append(
            '<p class="note">Left out of the tables, as they tell no entry from another:</p>'
        )
        lines.append('<ul class="left-out" id="left-out">')
        lines += [f"<li>{_e(sentence)}</li>" for sentence in left_out]
        lines.append("</ul>")
    lines += _failures(data)
    lines.append("<h2>Figures</h2>")
    for figure in data["figures"]:
        identifier = Path(figure["file"]).stem
        note = curve_failures(data, figure["game"]) if figure.get("game") else ""
        caption = _e(figure["title"]) + (
            f'. <span class="failed-note">{_e(note)}</span>' if note else ""
        )
        lines += [
            f'<figure id="figure-{_e(identifier)}">',
            f'<img src="{_e(figure["file"])}" alt="{_e(figure["alt"])}">',
            f"<figcaption>{caption}</figcaption>",
            "</figure>",
        ]
    lines.append("<h2>Entries</h2>")
    for row in data["entries"]:
        lines += _entry(row, writeups.get(row["entry"]))
    lines += [f"<script>{SCRIPT}</script>", "</body>", "</html>"]
    return "\n".join(lines) + "\n"


def write_page(
    path: Path,
    data: Mapping[str, Any],
    writeups: Mapping[str, str | None],
    where: Mapping[str, Any],
) -> Path:
    text = render_page(data, writeups, where)
    atomic_write(Path(path), lambda temporary: temporary.write_text(text))
    return Path(path)
