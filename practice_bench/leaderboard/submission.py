"""A leaderboard submission: a folder with method.py, submission.toml and README.md.

``leaderboards/submissions/<name>/`` holds

* ``method.py``: exactly one registered PracticeMethod (absent for the built-in methods' entries,
  whose ``method`` names the built-in); it may import the standard library, numpy, torch,
  practice_bench and the other packages of constraints.txt, nothing else;
* ``submission.toml``: checked against ``leaderboards/submission.schema.json`` (unknown keys
  refused): name, method, authors, contact, licence, description, link, division, options and
  tuning seeds;
* ``README.md``: the write-up.

Nothing else: each is a regular file (no symbolic link) of at most 1 MB of UTF-8 text, and no
``__pycache__`` (compiled code that would run instead of the method.py reviewers read).

Reading a submission runs none of its code: the file is parsed, never imported, here; the method
is imported only in a sandboxed process (leaderboard/inspect_method.py and the runs themselves).
"""

from __future__ import annotations

import ast
import hashlib
import importlib.metadata
import json
import re
import sys
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from practice_bench.agents.methods.loading import MethodSource

REPOSITORY = Path(__file__).resolve().parents[2]
LEADERBOARDS = REPOSITORY / "leaderboards"
SUBMISSIONS = LEADERBOARDS / "submissions"
SCHEMA = LEADERBOARDS / "submission.schema.json"
FILES = ("method.py", "submission.toml", "README.md")
MAX_FILE_BYTES = 1 << 20
BUILTINS = ("match_only", "extra_matches", "random_reward", "reward_prediction", "meta_gradient")


class SubmissionError(ValueError):
    """A submission folder that cannot be scored as it is; the message names the file and why."""


@dataclass(frozen=True)
class Submission:
    """A submission as read from its folder (its code not run)."""

    folder: Path
    name: str
    method: str
    division: str
    options: Mapping[str, Any]  # as written: shared values, and in the open division per game
    tuning_seeds: tuple[int, ...]
    metadata: Mapping[str, Any]  # authors, contact, license, description, link
    files: Mapping[str, str] = field(default_factory=dict)  # file name -> SHA-256

    @property
    def builtin(self) -> bool:
        return "method.py" not in self.files

    def options_for(self, game: str) -> dict[str, Any]:
        """The options a run on ``game`` uses: the shared ones, then the game's (open)."""
        shared = {k: v for k, v in self.options.items() if not isinstance(v, Mapping)}
        return {**shared, **dict(self.options.get(game, {}))}

    def source(self) -> MethodSource:
        """What the runs record of the method's code, computed from the files, not imported."""
        if self.builtin:
            from practice_bench.agents.methods.loading import method_source

            return method_source(self.method)
        path = self.folder / "method.py"
        module = f"submission_{self.name}"
        return MethodSource("file", module, str(path), {"method.py": self.files["method.py"]})

    def code(self) -> dict[str, str]:
        """The text of method.py, which travels with every run (none for a built-in)."""
        if self.builtin:
            return {}
        return {"method.py": (self.folder / "method.py").read_bytes().decode()}

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "method": self.method,
            "division": self.division,
            "options": json.loads(json.dumps(self.options)),
            "tuning_seeds": list(self.tuning_seeds),
            **dict(self.metadata),
            "files": dict(sorted(self.files.items())),
        }


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def allowed_imports() -> set[str]:
    """Top-level modules a method.py may import: the standard library, and the modules of the
    distributions constraints.txt pins (numpy, torch, ...), practice_bench among them."""
    pinned = set()
    constraints = REPOSITORY / "constraints.txt"
    for line in constraints.read_text().splitlines():
        name = line.split("==")[0].strip()
        if name and not name.startswith("#"):
            pinned.add(re.sub(r"[-_.]+", "-", name).lower())
    modules = set(sys.stdlib_module_names) | {"practice_bench"}
    for module, distributions in importlib.metadata.packages_distributions().items():
        if any(re.sub(r"[-_.]+", "-", d).lower() in pinned for d in distributions):
            modules.add(module)
    return modules


def check_imports(path: Path) -> None:
    """Parse method.py (never run it) and refuse a syntax error or an import not allowed."""
    try:
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except SyntaxError as error:
        raise SubmissionError(f"{path}: syntax error at line {error.lineno}: {error.msg}") from None
    allowed = allowed_imports()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif isinstance(node, ast.ImportFrom):
            raise SubmissionError(
                f"{path} line {node.lineno}: a relative import; method.py stands alone"
            )
        else:
            continue
        for name in names:
            if name.split(".")[0] not in allowed:
                raise SubmissionError(
                    f"{path} line {node.lineno}: import of {name!r} is not allowed; a method may "
                    "import the standard library, numpy, torch, practice_bench and the packages "
                    "of constraints.txt"
                )


def check_files(folder: Path) -> None:
    """Refuse a submission folder holding anything but its files as the module docstring says
    (a link, a folder, a large or binary file, compiled code)."""
    import stat

    for path in sorted(folder.iterdir()):
        if path.name == "__pycache__":
            raise SubmissionError(
                f"{path}: compiled code has no place in a submission (it would run instead of "
                "method.py); delete the folder"
            )
        if path.name not in FILES:
            raise SubmissionError(
                f"{folder} holds {path.name!r}; a submission has only {', '.join(FILES)}"
            )
        info = path.lstat()
        if not stat.S_ISREG(info.st_mode):
            raise SubmissionError(f"{path}: not a regular file (a link or a folder); copy it in")
        if info.st_size > MAX_FILE_BYTES:
            raise SubmissionError(f"{path}: {info.st_size:,} bytes, over the 1 MB a file may be")
        try:
            path.read_bytes().decode("utf-8")
        except UnicodeDecodeError:
            raise SubmissionError(f"{path}: not UTF-8 text") from None


def load_submission(folder: str | Path) -> Submission:
    """Read and check a submission folder (module docstring); SubmissionError names the file."""
    import jsonschema

    folder = Path(folder).resolve()
    if not folder.is_dir():
        raise SubmissionError(f"submission {str(folder)!r}: no such folder")
    toml_path = folder / "submission.toml"
    if not toml_path.is_file():
        raise SubmissionError(f"{folder} has no submission.toml (see {SCHEMA.name})")
    check_files(folder)
    if not (folder / "README.md").is_file():
        raise SubmissionError(f"{folder} has no README.md (the write-up)")
    try:
        data = tomllib.loads(toml_path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise SubmissionError(f"{toml_path}: not TOML ({error})") from None
    try:
        jsonschema.validate(data, json.loads(SCHEMA.read_text()))
    except jsonschema.ValidationError as error:
        where = "/".join(map(str, error.absolute_path)) or "the top level"
        raise SubmissionError(f"{toml_path}: {where}: {error.message}") from None
    if data["name"] != folder.name:
        raise SubmissionError(
            f"{toml_path}: name {data['name']!r} must be the folder's name {folder.name!r}"
        )
    has_code = (folder / "method.py").is_file()
    if not has_code and data["method"] not in BUILTINS:
        raise SubmissionError(
            f"{folder} has no method.py, and method {data['method']!r} is not a built-in one "
            f"({', '.join(BUILTINS)})"
        )
    if has_code:
        if data["method"] in BUILTINS:
            raise SubmissionError(
                f"{toml_path}: method {data['method']!r} is a built-in method's name; name yours "
                "another"
            )
        check_imports(folder / "method.py")
    options = data.get("options", {})
    per_game = sorted(k for k, v in options.items() if isinstance(v, dict))
    if data["division"] == "general" and per_game:
        raise SubmissionError(
            f"{toml_path}: options for single games ({per_game}) are for the open division; "
            "the general division runs the same options on every game"
        )
    files = {name: _sha256(folder / name) for name in FILES if (folder / name).is_file()}
    metadata = {k: data[k] for k in ("authors", "contact", "license", "description", "link")}
    return Submission(
        folder,
        data["name"],
        data["method"],
        data["division"],
        options,
        tuple(data["tuning_seeds"]),
        metadata,
        files,
    )


def submission_folders() -> list[Path]:
    return sorted(path for path in SUBMISSIONS.iterdir() if (path / "submission.toml").exists())
