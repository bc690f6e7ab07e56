"""Every code block of the README and the documentation runs, and their links and sizes hold.

The blocks are the fenced ones of README.md, leaderboards/README.md and docs/**/*.md (not the
generated parts under docs/_generated/). What a block is, its fence's language says:

* ``python``: executed, in page order, in one namespace per page, in a temporary working
  directory;
* ``bash``: each command run as :func:`run_command` says. ``practice-bench`` goes through the
  typer app in this process: a sweep is planned, validated and costed but not played (a Ray one
  as a local one); ``list`` and ``report`` run whole, a report of a folder that only the page's
  own sweep would have made on the committed runs of the current quick suite; scoring,
  experiments and measurements, minutes to hours or a sandbox each, are parsed against their
  commands' options. ``make`` runs as ``make -n``. Anything else must be marked;
* ``text``: a listing (a folder's layout, a usage line), not code.

A comment on the line before a fence marks it: ``<!-- not run: WHY -->`` leaves the block out
and must say why; ``<!-- file: NAME -->`` makes a python block a file the page asks the reader
to write: it is compiled and written to NAME in the page's working directory, where later
blocks and commands load it.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
PAGES = sorted(
    path for path in DOCS.rglob("*.md") if not path.relative_to(DOCS).parts[0].startswith("_")
)
SOURCES = [README, ROOT / "leaderboards" / "README.md", *PAGES]
README_LIMIT = 10_000  # characters
PAGE_LIMIT = 25_000  # bytes of a page's Markdown source
# Placeholders a reader fills in with their own submission: the template's names fill them here.
PLACEHOLDERS = {"<name>": "visit_counts", "<method>": "visit_counts", "<your_name>": "visit_counts"}
FENCE = re.compile(
    r"(?:<!-- (?P<mark>not run|file): (?P<why>[^\n]*?) -->\n)?"
    r"^(?P<indent>[ ]*)```(?P<lang>[\w{}:-]*)[^\n]*\n"
    r"(?P<body>.*?)^(?P=indent)```[ ]*$",
    flags=re.DOTALL | re.MULTILINE,
)

sys.path.insert(0, str(DOCS / "_ext"))
import bench_docs  # noqa: E402  (the docs' generators, imported from their folder)


@dataclass(frozen=True)
class Block:
    source: Path
    line: int
    language: str
    body: str
    mark: str | None
    why: str


def blocks(path: Path) -> list[Block]:
    """The fenced code blocks of a Markdown file, in order (directives such as {toctree} too)."""
    text = path.read_text()
    found = []
    for match in FENCE.finditer(text):
        indent = len(match["indent"])
        body = "\n".join(line[indent:] for line in match["body"].split("\n"))
        line = text.count("\n", 0, match.start("lang")) + 1
        found.append(
            Block(path, line, match["lang"], body, match["mark"], (match["why"] or "").strip())
        )
    return found


def code_blocks(path: Path) -> list[Block]:
    return [block for block in blocks(path) if not block.language.startswith("{")]


def commands(script: str) -> Iterator[list[str]]:
    """A bash block's commands, each a list of words: continuations joined, comments dropped,
    ``&&`` and ``;`` splitting one line into several."""
    for line in script.replace("\\\n", " ").split("\n"):
        words = shlex.split(line, comments=True)
        current: list[str] = []
        for word in [*words, "&&"]:
            if word in {"&&", ";"}:
                if current:
                    yield current
                current = []
            else:
                current.append(word)


runner = CliRunner()


def app() -> Any:
    from practice_bench.cli import app as typer_app

    return typer_app


def parse_only(arguments: list[str]) -> None:
    """Resolve ``practice-bench ARGUMENTS`` through the app's commands and parse its options (a
    missing or misspelt option, a value of the wrong type, fails) without running it."""
    import typer.main

    command = typer.main.get_command(app())
    try:
        context = command.make_context("practice-bench", list(arguments))
        while hasattr(command, "resolve_command"):
            # A group keeps the subcommand's name and its arguments apart from its own.
            rest = [*getattr(context, "_protected_args", []), *context.args]
            name, command, rest = command.resolve_command(context, rest)
            context = command.make_context(name, rest, parent=context)
    except Exception as error:  # click's usage errors, whichever click typer vendors
        raise AssertionError(f"practice-bench {shlex.join(arguments)}: {error}") from error


def out_path(value: str, where: Path) -> str:
    return str(where / value.lstrip("~/").replace("..", "up"))


def stand_in_results() -> str:
    """A committed results directory of the current quick suite: what a page's own `results`
    folder would hold after the sweep it describes."""
    from practice_bench.suites import get_suite

    return str(ROOT / "notebooks" / "study" / f"quick_v{get_suite('quick').version}")


def run_practice_bench(words: list[str], where: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import practice_bench.backends
    import practice_bench.runner

    placeholder = re.compile("|".join(map(re.escape, PLACEHOLDERS)))
    arguments = [placeholder.sub(lambda found: PLACEHOLDERS[found[0]], w) for w in words[1:]]
    # The pages name the repository's files from its root; the page runs in a folder of its own.
    arguments = [
        str(ROOT / word)
        if "/" in word and not Path(word).exists() and (ROOT / word).exists()
        else word
        for word in arguments
    ]
    command = arguments[0] if arguments else ""
    if command == "run":
        planned = []

        def play_nothing(plan: Any, *args: Any, **kwargs: Any) -> Any:
            planned.append(plan)
            return practice_bench.runner.SweepSummary(total=plan.total, skipped=len(plan.complete))

        monkeypatch.setattr(practice_bench.runner, "run_sweep", play_nothing)
        # A Ray sweep is planned as a local one: no cluster is at hand to join.
        make_backend = practice_bench.backends.make_backend
        monkeypatch.setattr(
            practice_bench.backends,
            "make_backend",
            lambda name, workers, address, limits=None: make_backend(
                "local", workers, None, limits
            ),
        )
        for index, word in enumerate(arguments[:-1]):
            if word == "--out":
                arguments[index + 1] = out_path(arguments[index + 1], where)
        result = runner.invoke(app(), arguments)
        assert result.exit_code == 0, result.output
        assert planned and planned[0].total > 0, result.output
    elif command == "report":
        if not Path(arguments[1]).is_dir():
            arguments[1] = stand_in_results()
        for index, word in enumerate(arguments[:-1]):
            if word == "--plots":
                arguments[index + 1] = out_path(arguments[index + 1], where)
        result = runner.invoke(app(), arguments)
        assert result.exit_code == 0, result.output
        assert result.stdout.strip(), "the report printed nothing"
    elif command == "list":
        result = runner.invoke(app(), arguments)
        assert result.exit_code == 0, result.output
    else:  # scoring, experiments, measurements: minutes to hours, or a sandbox
        parse_only(arguments)


def run_command(words: list[str], where: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """One command of a bash block, as the module docstring says."""
    environment = {}
    while words and re.fullmatch(r"[A-Z_]+=\S*", words[0]):
        name, _, value = words.pop(0).partition("=")
        environment[name] = value
    program = words[0]
    if program == "practice-bench":
        for name, value in environment.items():
            monkeypatch.setenv(name, value)
        run_practice_bench(words, where, monkeypatch)
    elif program == "make":
        variables = [f"{name}={value}" for name, value in environment.items()]
        done = subprocess.run(
            ["make", "-n", *words[1:], *variables], cwd=ROOT, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
    else:
        raise AssertionError(
            f"no way to run {program!r}: mark the block <!-- not run: WHY --> or run it here"
        )


def page_id(path: Path) -> str:
    return str(path.relative_to(ROOT))


@pytest.fixture
def registries(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """The built-in methods only while a page runs (another test may have registered a method
    of the name a page's example takes), and afterwards the registry as it was before, without
    the modules the page's method files were imported as (another page's file may take the same
    name)."""
    from practice_bench.agents.methods import loading
    from practice_bench.agents.methods.registry import METHODS

    methods, loaded, modules = dict(METHODS), dict(loading._LOADED), set(sys.modules)
    for name, method in methods.items():
        if not method.__module__.startswith("practice_bench."):
            del METHODS[name]
    yield
    METHODS.clear()
    METHODS.update(methods)
    loading._LOADED.clear()
    loading._LOADED.update(loaded)
    written = str(tmp_path_factory.getbasetemp())
    for name in set(sys.modules) - modules:
        if str(getattr(sys.modules[name], "__file__", None) or "").startswith(written):
            del sys.modules[name]


@pytest.mark.parametrize("source", SOURCES, ids=page_id)
def test_every_code_block_runs(
    source: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, registries: None
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    namespace: dict[str, Any] = {"__name__": "__docs__"}
    for block in code_blocks(source):
        where = f"{page_id(source)}:{block.line}"
        if block.mark == "not run":
            assert block.why, f"{where}: say why the block is not run"
            continue
        if block.language == "python":
            code = compile(block.body, where, "exec")
            if block.mark == "file":  # the reader writes it; a later block or command loads it
                (tmp_path / block.why).write_text(block.body)
            else:
                exec(code, namespace)
        elif block.language == "bash":
            for words in commands(block.body):
                try:
                    run_command(words, tmp_path, monkeypatch)
                except BaseException as error:
                    raise AssertionError(f"{where}: {shlex.join(words)}: {error}") from error
        else:
            assert block.language == "text", f"{where}: a ```{block.language} block is not run"


@pytest.mark.parametrize("game", ["pong_v1", "pacman_v1", "corridor_v1"])
def test_the_game_manuals_examples_run(game: str) -> None:
    # A game's page is its module's docstring, whose literal blocks of Python are its examples.
    import importlib

    manual = importlib.import_module(f"practice_bench.games.{game}").__doc__ or ""
    examples = re.findall(r"::\n\n((?:    [^\n]*\n|\n)+)", manual)
    code = [textwrap.dedent(block) for block in examples if "import" in block]
    for block in code:
        exec(compile(block, f"{game}'s manual", "exec"), {})
    assert code or game == "corridor_v1", f"{game}'s manual shows no example"


@pytest.mark.parametrize(
    "wrong",
    [
        "practice-bench run --games corridor --metods match_only --out results",
        "practice-bench run --games corridor --methods no_such_method --out results",
        "practice-bench report notebooks/study/repro --baseline no_such_method",
        "practice-bench leaderboard score leaderboards/submissions/visit_counts --sute smoke",
        "practice-bench experiment no-such-experiment",
        "make no-such-target",
        "ray start --head",
    ],
)
def test_a_wrong_command_fails(wrong: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The runner would pass every block if it ran nothing: a wrong command must fail it.
    monkeypatch.chdir(tmp_path)
    (words,) = commands(wrong)
    with pytest.raises(AssertionError):
        run_command(words, tmp_path, monkeypatch)


def test_blocks_are_found_with_their_marks() -> None:
    page = (
        "text\n\n<!-- not run: it takes hours -->\n```bash\nmake bench\n```\n\n"
        "1. a step\n\n   ```bash\n   practice-bench list\n   ```\n\n```{toctree}\nx\n```\n"
    )
    path = Path(os.devnull)
    found = [
        Block(path, 0, m["lang"], m["body"], m["mark"], m["why"] or "")
        for m in FENCE.finditer(page)
    ]
    assert [(b.language, b.mark, b.why) for b in found] == [
        ("bash", "not run", "it takes hours"),
        ("bash", None, ""),
        ("{toctree}", None, ""),
    ]
    assert list(commands("a b \\\n  c # note\nd && e")) == [["a", "b", "c"], ["d"], ["e"]]


def test_the_readme_is_short() -> None:
    assert len(README.read_text()) <= README_LIMIT


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_every_page_is_at_most_25_kb(page: Path) -> None:
    assert page.stat().st_size <= PAGE_LIMIT


def test_the_readme_headline_is_made_from_the_committed_results() -> None:
    text = README.read_text()
    assert bench_docs.readme_with_headline(text) == text, (
        "README.md's headline differs from the committed results: run "
        "python docs/_ext/bench_docs.py --readme"
    )


def test_a_study_table_s_cells_are_the_runs_figures() -> None:
    import pandas as pd

    runs = pd.DataFrame(
        {
            "seed": [0, 0, 0, 1, 1, 1],
            "match": [0, 1, 2, 0, 1, 2],
            "x": [-1.0, 1.0, float("nan"), -2.0, -3.0, 4.0],
        }
    )
    cell = bench_docs._cell
    assert cell(runs, bench_docs.Column("t", "x", kind="below", percent=True)) == "60 %"
    assert cell(runs, bench_docs.Column("t", "x", first=1, kind="below", percent=True)) == "33 %"
    assert cell(runs, bench_docs.Column("t", "x", kind="per_seed")) == "0 -0.333"
    assert cell(runs, bench_docs.Column("t", "x", last=0)) == "-1.5"


def test_the_cost_sentences_are_the_committed_figures() -> None:
    import json

    from practice_bench import costs
    from practice_bench.suites import get_suite

    # Submitting's step 2: each method's 15 runs, from costs.json.
    quick = get_suite("quick")
    known = costs.stored()["quick"]
    match_only = sum(runs["match_only"] for runs in known["runs"].values()) * len(quick.seeds)
    assert f"match_only {costs.duration(match_only)}" in bench_docs.tuning_cost()
    # Rules' table and step 3: each entry's seconds, its runs' and its replay's, as scored.
    board = ROOT / "leaderboards" / f"quick-v{quick.version}" / "entries"
    entry = json.loads((board / "match_only" / "entry.json").read_text())
    runs = sum(run["seconds"] for run in entry["runs"])
    replay = sum(run["replay_seconds"] for run in entry["runs"])
    row = f"| match_only | {entry['seconds']:,.0f} s | {runs:,.0f} s | {replay:,.1f} s |"
    assert row in bench_docs.scoring_cost()
    assert entry["scored"][:10] in bench_docs.scoring_time()


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


@pytest.mark.parametrize("source", [README, ROOT / "leaderboards" / "README.md"], ids=page_id)
def test_the_readmes_links_resolve(source: Path) -> None:
    # The docs' own links are checked by their build (sphinx-build -n -W); these are read on
    # their own, where a broken relative link is a file that is not there.
    for target in LINK.findall(source.read_text()):
        if re.match(r"[a-z]+:", target):
            continue
        path = (source.parent / target.split("#")[0]).resolve()
        assert path.exists(), f"{page_id(source)} links to {target}, which does not exist"


def test_the_worked_example_method_registers_and_runs_on_both_learners(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    registries: None,
) -> None:
    from practice_bench.agents.methods.registry import METHODS

    page = DOCS / "methods" / "writing.md"
    python = [block.body for block in code_blocks(page) if block.language == "python"]
    method = next(body for body in python if "class VisitCounts" in body)
    run_block = next(body for body in python if "RunConfig(" in body)
    monkeypatch.delitem(METHODS, "visit_counts", raising=False)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my_method.py").write_text(method)
    namespace: dict = {}
    # The page's run block, with fewer matches so that the test takes seconds.
    short = run_block.replace("matches=20", "matches=3").replace("matches=32", "matches=16")
    assert short.count("matches=") == run_block.count("matches=") and short != run_block
    exec(compile(short, str(page), "exec"), namespace)
    assert METHODS["visit_counts"].__name__ == "VisitCounts"
    records = namespace["records"]
    assert len(records) == 3 and all(r.practice_env_steps > 0 for r in records)
    # Novelty rewards lie in (0, 1], and practice was rewarded with them.
    assert all(0 < r.practice_reward_min <= r.practice_reward_max <= 1 for r in records)
    printed = capsys.readouterr().out.strip()
    assert re.fullmatch(r"\[(-?\d+, ){4}-?\d+\]", printed), printed
    assert namespace["config"].learner == "a2c"


@pytest.mark.parametrize("method", ["meta_gradient"])
def test_a_methods_options_table_names_every_option(method: str) -> None:
    """The built-in page's table of a method's options lists each field of its Options, and
    none that it does not have (the table is written by hand; this keeps it whole)."""
    import dataclasses

    from practice_bench.agents.methods.registry import METHODS

    page = (DOCS / "methods" / "built-in.md").read_text()
    table = page.split(f"### Options of {method}", 1)[1].split("\n\n| option |", 1)[1]
    rows = table.split("\n\n", 1)[0].splitlines()[2:]
    listed = [row.split("|")[1].strip().strip("`") for row in rows]
    fields = [field.name for field in dataclasses.fields(METHODS[method].Options)]
    assert sorted(listed) == sorted(fields)
