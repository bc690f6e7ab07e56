"""Bad input is refused in one line, exit code 2, before anything is written; data files and
thread counts are part of a run's identity."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from practice_bench.games.pacman.layout import LayoutError, load_layout
from tests.cli.commands import corridor, smoke_file

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration

CLI = [sys.executable, "-c", "from practice_bench.cli import main; main()"]


def practice_bench(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*CLI, *args], capture_output=True, text=True, timeout=300, env=env or dict(os.environ)
    )


def _in_a_mount_namespace(options: str, folder: Path, *command: str) -> subprocess.CompletedProcess:
    """``command`` with a tmpfs mounted (``options``) on ``folder``, in a user and mount namespace
    of its own, so that nothing stays mounted and root's write permission is no way round it."""
    script = f'mount -t tmpfs -o {options} none "$0" && exec "$@"'
    return subprocess.run(
        ["unshare", "-rm", "sh", "-c", script, str(folder), *command],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.parametrize(
    ("options", "message"),
    [("ro", "(Read-only file system)"), ("size=8k", "(No space left on device)")],
)
def test_a_read_only_or_full_out_is_refused_before_anything_is_printed(
    tmp_path: Path, options: str, message: str
) -> None:
    mount = tmp_path / "mount"
    mount.mkdir()
    probe = _in_a_mount_namespace(options, mount, "true")
    if probe.returncode != 0:
        pytest.skip(f"no user and mount namespaces here for a tmpfs: {probe.stderr.strip()}")
    fill = (
        []
        if options == "ro"
        else ["sh", "-c", 'cat /dev/zero > "$0"/fill 2>/dev/null; exec "$@"', str(mount)]
    )
    done = _in_a_mount_namespace(options, mount, *fill, *CLI, *corridor(mount / "out"))
    said = " ".join((done.stdout + done.stderr).split())
    assert done.returncode == 2, said
    assert f"--out '{mount / 'out'}': cannot write {mount} {message}" in said
    assert len(done.stdout.strip().splitlines()) <= 2, "only the error: no sweep header"


def test_report_bounds_and_plots_under_a_file(tmp_path: Path) -> None:
    assert practice_bench(*corridor(tmp_path / "r")).returncode == 0
    many = practice_bench("report", str(tmp_path / "r"), "--replicates", "1000000000")
    assert many.returncode == 2 and "Invalid value for '--replicates'" in many.stdout
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    plots = practice_bench("report", str(tmp_path / "r"), "--plots", str(blocker / "figures"))
    assert plots.returncode == 2 and "(Not a directory)" in plots.stdout
    assert f"--plots '{blocker / 'figures'}': cannot write {blocker}" in plots.stdout
    assert "|" not in plots.stdout, "refused before the table is printed"
    proc = practice_bench("report", str(tmp_path / "r"), "--plots", "/proc/practice_bench_plots")
    assert proc.returncode == 2 and "--plots '/proc/practice_bench_plots'" in proc.stdout
    assert "|" not in proc.stdout


def test_a_huge_layout_is_refused_at_once_and_a_large_one_loads_fast(tmp_path: Path) -> None:
    # CPU time, not wall time: the bound is the loader's work, whatever else the machine runs.
    huge = tmp_path / "huge.txt"
    huge.write_text(("%" * 5000 + "\n") * 5000)
    start = time.process_time()
    with pytest.raises(LayoutError, match="bytes; a layout of at most 100 x 100 cells"):
        load_layout(huge)
    wide = tmp_path / "wide.txt"
    wide.write_text("%" * 101 + "\n")
    with pytest.raises(LayoutError, match="101 wide and 1 high; at most 100 x 100"):
        load_layout(wide)
    assert time.process_time() - start < 1.0
    rows = ["%" * 100] + ["%" + "." * 98 + "%"] * 98 + ["%" * 100]
    rows[1] = "%P" + "." * 97 + "%"
    largest = tmp_path / "largest.txt"
    largest.write_text("\n".join(rows) + "\n")
    start = time.process_time()
    layout = load_layout(largest)
    far = layout.distance[layout.pacman_start][98 * 100 + 98]
    assert time.process_time() - start < 1.0
    assert far == 97 + 97 - 0  # corner to corner of the open 98 x 98 room, less the start's offset


def test_a_layout_edited_after_a_run_makes_another_run(tmp_path: Path) -> None:
    from practice_bench.games.pacman.layout import registered_layouts

    layout = tmp_path / "maze.txt"
    layout.write_text(registered_layouts()["small"].read_text())
    path = smoke_file(
        tmp_path,
        lambda d: [
            d["games"]["pacman"]["schedule"][env]["kwargs"].update(layout=str(layout))
            for env in ("match_env", "practice_env")
        ],
    )
    out = tmp_path / "out"
    run = ["run", "--suite", str(path), "--games", "pacman", "--methods", "match_only"]
    run += ["--seeds", "0", "--out", str(out)]
    assert practice_bench(*run).returncode == 0
    config = json.loads((out / "pacman/match_only/seed_0/config.json").read_text())
    recorded = config["env_files"]["match_env"]["layout"]
    assert recorded["path"] == str(layout) and len(recorded["sha256"]) == 64
    assert config["torch_threads"] == 1
    layout.write_text(layout.read_text().replace("%G..", "%G .", 1))
    again = practice_bench(*run)
    assert again.returncode == 2
    assert "env_files.match_env.layout.sha256" in " ".join(again.stdout.split())
    assert practice_bench(*run, "--rerun-changed").returncode == 0


def test_another_torch_thread_count_is_another_run(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert practice_bench(*corridor(out)).returncode == 0
    two = practice_bench(*corridor(out), env={**os.environ, "PRACTICE_BENCH_TORCH_THREADS": "2"})
    assert two.returncode == 2
    assert "torch_threads: 1 -> 2" in " ".join(two.stdout.split())
