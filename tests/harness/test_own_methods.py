"""A researcher's own practice method, from the command line: loaded from a file, a package
folder or an installed entry point, run by every backend, its code recorded and checked."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from practice_bench.results import load_results

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration

NOVELTY = Path(__file__).parent / "methods" / "novelty.py"
CLI = [sys.executable, "-c", "from practice_bench.cli import main; main()"]


def practice_bench(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*CLI, *args], capture_output=True, text=True, timeout=600, env=env or dict(os.environ)
    )


def said(done: subprocess.CompletedProcess) -> str:
    return " ".join((done.stdout + done.stderr).split())


def corridor(out: Path, *args: str) -> list[str]:
    return ["run", "--suite", "smoke", "--games", "corridor", "--out", str(out), *args]


def metrics(out: Path) -> pd.DataFrame:
    return load_results(out).drop(columns="wall_time")


@pytest.fixture(scope="module")
def method_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """novelty.py copied where the tests may edit it."""
    path = tmp_path_factory.mktemp("mine") / "count_novelty.py"
    shutil.copy(NOVELTY, path)
    return path


def test_a_method_from_a_file_runs_alike_on_every_backend(
    method_file: Path, tmp_path: Path
) -> None:
    run = ["--methods-from", str(method_file), "--methods", "count_novelty,match_only"]
    one = practice_bench(*corridor(tmp_path / "one", *run, "--workers", "1"))
    two = practice_bench(*corridor(tmp_path / "two", *run, "--workers", "2"))
    ray = practice_bench(*corridor(tmp_path / "ray", *run, "--backend", "ray", "--workers", "2"))
    for done in (one, two, ray):
        assert done.returncode == 0, said(done)
    reference = metrics(tmp_path / "one")
    assert set(reference["method"]) == {"count_novelty", "match_only"}
    pd.testing.assert_frame_equal(reference, metrics(tmp_path / "two"))
    pd.testing.assert_frame_equal(reference, metrics(tmp_path / "ray"))
    config = json.loads((tmp_path / "one/corridor/count_novelty/seed_0/config.json").read_text())
    source = config["method_source"]
    assert source["origin"] == "file" and source["module"] == "count_novelty"
    assert source["path"] == str(method_file)
    assert set(source["files"]) == {"count_novelty.py"} and len(source["sha256"]) == 64


def test_changed_method_code_is_refused_or_run_again(tmp_path: Path) -> None:
    mine = tmp_path / "code" / "count_novelty.py"
    mine.parent.mkdir()
    shutil.copy(NOVELTY, mine)
    out = tmp_path / "out"
    run = corridor(out, "--methods-from", str(mine), "--methods", "count_novelty")
    assert practice_bench(*run).returncode == 0
    before = metrics(out)
    mine.write_text(mine.read_text().replace("1.0 / (1 + self.visits[s])", "2.0"))
    again = practice_bench(*run)
    assert again.returncode == 2
    assert "2 complete runs under" in said(again)
    assert "were made with other code or data than this sweep's" in said(again)
    assert "corridor/count_novelty/seed_0" in said(again)  # every changed run is named
    assert "corridor/count_novelty/seed_1" in said(again)
    # The fix comes first; the change is said once, its hashes cut short.
    assert said(again).index("--rerun-changed") < said(again).index("What changed: ")
    assert re.search(r"[0-9a-f]{12}…", said(again)) and not re.search(r"[0-9a-f]{20}", said(again))
    pd.testing.assert_frame_equal(metrics(out), before)  # refused: nothing was run over
    rerun = practice_bench(*run, "--rerun-changed")
    assert rerun.returncode == 0, said(rerun)
    assert "running again 2 complete runs whose method code or env data changed" in said(rerun)
    after = metrics(out)
    assert not after["practice_reward_mean"].equals(before["practice_reward_mean"])
    assert (after["practice_reward_mean"] == 2.0).all()


def test_an_entry_points_digest_covers_its_whole_package(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from practice_bench.agents.methods.loading import load_entry_point

    site = tmp_path / "site"
    package = site / "digest_methods"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "helpers.py").write_text("BONUS = 1.0\n")
    text = NOVELTY.read_text().replace('"count_novelty"', '"digest_novelty"')
    (package / "method.py").write_text("from . import helpers\n" + text)
    info = site / "digest_methods-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: digest-methods\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[practice_bench.methods]\ndigest_novelty = digest_methods.method:CountNovelty\n"
    )
    monkeypatch.syspath_prepend(str(site))
    load_entry_point("digest_novelty")
    from practice_bench.agents.methods.loading import method_source

    source = method_source("digest_novelty")
    # A helper module the method imports changes the method: it is part of its digest.
    assert set(source.files) == {"__init__.py", "helpers.py", "method.py"}
    assert source.path == str(package.resolve())


def test_a_package_folder_of_methods(tmp_path: Path) -> None:
    package = tmp_path / "my_methods"
    package.mkdir()
    (package / "__init__.py").write_text("from .novelty import CountNovelty\n")
    shutil.copy(NOVELTY, package / "novelty.py")
    out = tmp_path / "out"
    done = practice_bench(
        *corridor(out, "--methods-from", str(package), "--methods", "count_novelty", "--seeds", "0")
    )
    assert done.returncode == 0, said(done)
    config = json.loads((out / "corridor/count_novelty/seed_0/config.json").read_text())
    assert config["method_source"]["origin"] == "package"
    assert set(config["method_source"]["files"]) == {"__init__.py", "novelty.py"}


def test_an_installed_entry_point_is_known_everywhere(tmp_path: Path) -> None:
    site = tmp_path / "site"
    (site / "tiny_methods").mkdir(parents=True)
    text = NOVELTY.read_text().replace('"count_novelty"', '"tiny_novelty"')
    (site / "tiny_methods" / "__init__.py").write_text(text)
    info = site / "tiny_methods-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tiny-methods\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[practice_bench.methods]\ntiny_novelty = tiny_methods:CountNovelty\n"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    listed = practice_bench("list", env=env)
    assert listed.returncode == 0, said(listed)
    assert "tiny_novelty = tiny_methods:CountNovelty" in said(listed)
    out = tmp_path / "out"
    done = practice_bench(*corridor(out, "--methods", "tiny_novelty", "--workers", "2"), env=env)
    assert done.returncode == 0, said(done)
    on_ray = practice_bench(
        *corridor(tmp_path / "ray", "--methods", "tiny_novelty", "--backend", "ray"), env=env
    )
    assert on_ray.returncode == 0, said(on_ray)
    pd.testing.assert_frame_equal(metrics(out), metrics(tmp_path / "ray"))
    config = json.loads((out / "corridor/tiny_novelty/seed_1/config.json").read_text())
    assert config["method_source"]["origin"] == "entry_point"
    assert config["method_source"]["entry_point"] == "tiny_novelty = tiny_methods:CountNovelty"
    # An entry point that fails to import is named in one line.
    (site / "tiny_methods" / "__init__.py").write_text("raise ImportError('no torch here')\n")
    broken = practice_bench(*corridor(tmp_path / "b", "--methods", "tiny_novelty"), env=env)
    assert broken.returncode == 2
    assert "entry point tiny_novelty = 'tiny_methods:CountNovelty': importing it raised " in (
        said(broken)
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (None, "no such file or folder"),
        ("def broken(:\n", "syntax error in"),
        ("import torch\nX = 1\n", "defines no practice method"),
        (
            "from practice_bench.agents.methods import PracticeMethod\n"
            "class Mine(PracticeMethod):\n    name = 'meta_gradient'\n",
            "method name 'meta_gradient' is a built-in method's",
        ),
        ("raise RuntimeError('oops')\n", "importing it raised RuntimeError: oops"),
        ("raise SystemExit(0)\n", "importing it raised SystemExit: 0"),
        ("raise KeyboardInterrupt\n", "importing it raised KeyboardInterrupt"),
    ],
)
def test_bad_method_files_are_one_line_errors(tmp_path: Path, text: str | None, message: str):
    path = tmp_path / "bad_method.py"
    if text is not None:
        path.write_text(text)
    out = tmp_path / "out"
    done = practice_bench(*corridor(out, "--methods-from", str(path), "--methods", "match_only"))
    assert done.returncode == 2
    assert "Traceback" not in done.stdout + done.stderr
    assert f"--methods-from '{path}'" in said(done) and message in said(done)
    assert not out.exists(), "nothing is written"


def test_an_entry_point_that_exits_at_import_is_one_line(tmp_path: Path) -> None:
    site = tmp_path / "site"
    (site / "exiting_methods").mkdir(parents=True)
    (site / "exiting_methods" / "__init__.py").write_text("raise SystemExit(3)\n")
    info = site / "exiting_methods-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: exiting-methods\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[practice_bench.methods]\nexiting = exiting_methods:Exiting\n"
    )
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = practice_bench(*corridor(out, "--methods", "exiting"), env=env)
    assert done.returncode == 2, said(done)
    assert "Traceback" not in done.stdout + done.stderr
    assert "entry point exiting = 'exiting_methods:Exiting': importing it raised SystemExit: 3" in (
        said(done)
    )
    assert not out.exists(), "nothing is written"


def test_an_assert_in_a_methods_options_is_one_line_naming_its_file(tmp_path: Path) -> None:
    path = tmp_path / "asserting.py"
    path.write_text(
        "from dataclasses import dataclass\n"
        "from practice_bench.agents.methods import PracticeMethod\n"
        "class Asserting(PracticeMethod):\n"
        "    name = 'asserting'\n"
        "    @dataclass(frozen=True)\n"
        "    class Options:\n"
        "        size: int = 1\n"
        "        def __post_init__(self):\n"
        "            assert self.size < 3, 'size must be below 3'\n"
    )
    out = tmp_path / "out"
    done = practice_bench(
        *corridor(out, "--methods-from", str(path), "--methods", "asserting"),
        "--method-option",
        "asserting.size=5",
    )
    assert done.returncode == 2, said(done)
    assert "Traceback" not in done.stdout + done.stderr
    assert f"method 'asserting' (from --methods-from '{path}')" in said(done)
    assert "Options refused them (AssertionError: size must be below 3)" in said(done)
    assert not out.exists(), "nothing is written"


def test_unknown_methods_say_how_to_make_one_known(tmp_path: Path) -> None:
    done = practice_bench(*corridor(tmp_path / "out", "--methods", "count_novelty"))
    assert done.returncode == 2
    assert "unknown method 'count_novelty'" in said(done)
    assert "--methods-from FILE" in said(done) and "practice_bench.methods" in said(done)


def test_options_are_checked_against_their_types(tmp_path: Path) -> None:
    done = practice_bench(
        *corridor(tmp_path, "--methods", "reward_prediction"),
        "--method-option",
        "reward_prediction.learning_rate=abc",
    )
    assert done.returncode == 2
    assert "learning_rate='abc' is not allowed: input should be a valid number" in said(done)


def test_a_variant_shares_the_directory_and_the_report_compares_it(tmp_path: Path) -> None:
    plain = practice_bench(*corridor(tmp_path, "--methods", "meta_gradient,match_only"))
    assert plain.returncode == 0, said(plain)
    variant = practice_bench(
        *corridor(tmp_path, "--methods", "meta_gradient"),
        *("--method-option", "meta_gradient.learning_rate=0.05", "--label", "mg_fast"),
    )
    assert variant.returncode == 0, said(variant)
    derived = practice_bench(
        *corridor(tmp_path, "--methods", "meta_gradient"),
        *("--method-option", "meta_gradient.match_samples=previous"),
    )
    assert derived.returncode == 0, said(derived)
    results = load_results(tmp_path)
    labels = {"match_only", "meta_gradient", "mg_fast", "meta_gradient[match_samples=previous]"}
    assert set(results["method"]) == labels
    assert set(results[results["method"] == "mg_fast"]["base_method"]) == {"meta_gradient"}
    report = practice_bench("report", str(tmp_path), "--baseline", "meta_gradient")
    assert report.returncode == 0, said(report)
    assert "P(> meta_gradient)" in report.stdout and "| mg_fast |" in report.stdout
    unknown = practice_bench("report", str(tmp_path), "--baseline", "nope")
    assert unknown.returncode == 2 and "--baseline 'nope' is not in the results" in said(unknown)
