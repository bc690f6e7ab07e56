"""Practice methods from outside the package, and the source code every method is known by.

A method is known by name once the module defining it is imported. The built-in methods come with
this package; others come from

* a file or a package folder: :func:`load_methods_from` (``practice-bench run --methods-from
  PATH``) imports it and registers every :class:`~.base.PracticeMethod` subclass it defines;
* an installed package: an entry point in the group ``practice_bench.methods`` (``name =
  "package.module:ClassName"`` in its metadata), imported the first time the name is needed.

Every method has a :class:`MethodSource`: where it comes from and the SHA-256 of its code (for a
file, the file; for a package folder, every ``.py`` file in it; for an installed method, every
``.py`` file of its top-level package; for a built-in, its module's file). Results record it, so
that results of changed code are never served as those of the code run now; a worker process
imports the same code (a file's text travels with the run: :func:`source_code` and
:func:`import_shipped`) and checks the hash.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import inspect
import sys
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

from .base import PracticeMethod
from .registry import METHODS, register_method

ENTRY_POINT_GROUP = "practice_bench.methods"
BUILTIN_PACKAGE = __name__.rsplit(".", 1)[0]  # practice_bench.agents.methods
Origin = Literal["builtin", "file", "package", "entry_point"]


class MethodLoadError(ValueError):
    """A method that cannot be loaded: a missing file, a syntax error, no method, a clash."""


@dataclass(frozen=True)
class MethodSource:
    """Where a method's code comes from, and its digest."""

    origin: Origin
    module: str  # the module (or package) the method's class is defined in
    path: str  # the file or package folder it was loaded from (for others, its module's file)
    files: Mapping[str, str] = field(default_factory=dict)  # relative path -> SHA-256 of each
    entry_point: str | None = None  # "name = package.module:Class" for an installed method

    @property
    def sha256(self) -> str:
        """One digest of every file, names included."""
        digest = hashlib.sha256()
        for name in sorted(self.files):
            digest.update(f"{name}\n{self.files[name]}\n".encode())
        return digest.hexdigest()

    def to_dict(self) -> dict[str, Any]:
        return {
            "origin": self.origin,
            "module": self.module,
            "path": self.path,
            "files": dict(sorted(self.files.items())),
            "entry_point": self.entry_point,
            "sha256": self.sha256,
        }


# Where each registered method's code came from, for those loaded here (files, entry points).
_LOADED: dict[str, MethodSource] = {}


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _python_files(root: Path) -> dict[str, Path]:
    """Every .py file of a package folder, by its path relative to the folder."""
    return {
        path.relative_to(root).as_posix(): path
        for path in sorted(root.rglob("*.py"))
        if "__pycache__" not in path.parts
    }


def _defined_methods(module: ModuleType, package: str) -> list[type[PracticeMethod]]:
    """The PracticeMethod subclasses defined in ``module`` (or its package), with a name."""
    found = []
    for value in vars(module).values():
        if (
            isinstance(value, type)
            and issubclass(value, PracticeMethod)
            and value.name
            and (value.__module__ == package or value.__module__.startswith(package + "."))
        ):
            found.append(value)
    return found


def _described(error: BaseException) -> str:
    """An exception as "Type: message" (only the type when it has no message, as SystemExit())."""
    return f"{type(error).__name__}: {error}" if str(error) else type(error).__name__


def _module_files(module_name: str) -> tuple[Path, dict[str, str]]:
    """The code a module's method depends on: every .py file of its top-level package (a helper
    module beside it changes the method too), or the module's own file when it is no package."""
    top = sys.modules[module_name.partition(".")[0]]
    init = getattr(top, "__file__", None)
    if getattr(top, "__path__", None) is not None and init is not None:
        root = Path(init).resolve().parent
        files = {name: _sha256(file.read_bytes()) for name, file in _python_files(root).items()}
        return root, files
    file = Path(inspect.getfile(sys.modules[module_name])).resolve()
    return file, {file.name: _sha256(file.read_bytes())}


def _import(name: str, init: Path, search: list[str] | None) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, init, submodule_search_locations=search)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    previous = sys.modules.get(name)
    sys.modules[name] = module
    # No __pycache__ beside a method file: a leaderboard submission may not hold one.
    writes_bytecode, sys.dont_write_bytecode = sys.dont_write_bytecode, True
    try:
        spec.loader.exec_module(module)
    except BaseException:
        if previous is None:
            sys.modules.pop(name, None)
        else:
            sys.modules[name] = previous
        raise
    finally:
        sys.dont_write_bytecode = writes_bytecode
    return module


def _module_name(path: Path) -> str:
    name = path.name if path.is_dir() else path.stem
    if not name.isidentifier():
        raise MethodLoadError(
            f"--methods-from {str(path)!r}: {name!r} is not a Python module name (letters, "
            "digits and underscores, not starting with a digit)"
        )
    other = sys.modules.get(name)
    origin = getattr(other, "__file__", None)
    mine = path / "__init__.py" if path.is_dir() else path
    if other is not None and (origin is None or Path(origin).resolve() != mine.resolve()):
        raise MethodLoadError(
            f"--methods-from {str(path)!r}: its module name {name!r} is taken by "
            f"{origin or 'a built-in module'}; rename the file or folder"
        )
    return name


def load_methods_from(path: str | Path) -> list[type[PracticeMethod]]:
    """Import a method file (``my_method.py``) or package folder and register the methods it
    defines; the methods, in the order they are defined. Errors name the path."""
    path = Path(path).expanduser().resolve()
    shown = f"--methods-from {str(path)!r}"
    if not path.exists():
        raise MethodLoadError(f"{shown}: no such file or folder")
    if path.is_dir():
        init = path / "__init__.py"
        if not init.is_file():
            raise MethodLoadError(f"{shown}: a method package folder needs an __init__.py")
        files = {name: _sha256(file.read_bytes()) for name, file in _python_files(path).items()}
        origin: Origin = "package"
        search: list[str] | None = [str(path)]
    elif path.suffix == ".py":
        init, origin, search = path, "file", None
        files = {path.name: _sha256(path.read_bytes())}
    else:
        raise MethodLoadError(f"{shown}: give a .py file or a package folder")
    name = _module_name(path)
    try:
        module = _import(name, init, search)
    except SyntaxError as error:
        raise MethodLoadError(
            f"{shown}: syntax error in {error.filename} line {error.lineno}: {error.msg}"
        ) from None
    except (ValueError, TypeError) as error:  # register_method refused one of its methods
        raise MethodLoadError(f"{shown}: {error}") from None
    except BaseException as error:  # SystemExit or KeyboardInterrupt at import too: one line
        raise MethodLoadError(f"{shown}: importing it raised {_described(error)}") from None
    methods = _defined_methods(module, name)
    if not methods:
        raise MethodLoadError(
            f"{shown} defines no practice method: subclass "
            "practice_bench.agents.methods.PracticeMethod and give it a name"
        )
    source = MethodSource(origin, name, str(path), files)
    for method in methods:
        _register(method, source, shown)
    return methods


def _register(method: type[PracticeMethod], source: MethodSource, shown: str) -> None:
    known = METHODS.get(method.name)
    builtin = known is not None and known.__module__.startswith(BUILTIN_PACKAGE + ".")
    if builtin and known is not method:
        raise MethodLoadError(
            f"{shown}: method name {method.name!r} is a built-in method's; choose another"
        )
    try:
        register_method(method)
    except (ValueError, TypeError) as error:
        raise MethodLoadError(f"{shown}: {error}") from None
    _LOADED[method.name] = source


def entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    """The installed packages' methods, by name."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def load_entry_point(name: str) -> type[PracticeMethod]:
    """Import the installed method ``name`` (an entry point) and register it."""
    found = entry_points().get(name)
    if found is None:
        raise MethodLoadError(
            f"no installed method {name!r} (entry point group {ENTRY_POINT_GROUP})"
        )
    shown = f"entry point {found.name} = {found.value!r}"
    try:
        method = found.load()
    except BaseException as error:  # SystemExit or KeyboardInterrupt at import too: one line
        raise MethodLoadError(f"{shown}: importing it raised {_described(error)}") from None
    if not (isinstance(method, type) and issubclass(method, PracticeMethod)):
        raise MethodLoadError(f"{shown} is not a PracticeMethod subclass")
    if method.name != name:
        raise MethodLoadError(
            f"{shown}: the entry point's name must be the method's name ({method.name!r})"
        )
    path, files = _module_files(method.__module__)
    source = MethodSource(
        "entry_point", method.__module__, str(path), files, f"{found.name} = {found.value}"
    )
    _register(method, source, shown)
    return method


def method_source(name: str) -> MethodSource:
    """The source of the registered method ``name``: its file(s) and their digests."""
    if name in _LOADED:
        return _LOADED[name]
    method = METHODS[name]
    module = sys.modules[method.__module__]
    file = getattr(module, "__file__", None)
    if file is None or method.__module__ == "__main__" or not Path(file).is_file():
        raise MethodLoadError(
            f"method {name!r} is defined in {method.__module__!r} (a notebook, a script or "
            "python -c), which a worker process cannot import: put it in a file and load it with "
            "--methods-from FILE (or agents.methods.loading.load_methods_from), or run it in this "
            "process with practice_bench.training.run"
        )
    path = Path(file).resolve()
    origin: Origin = "builtin" if method.__module__.startswith(BUILTIN_PACKAGE + ".") else "file"
    return MethodSource(
        origin, method.__module__, str(path), {path.name: _sha256(path.read_bytes())}
    )


def origin_note(name: str) -> str:
    """ " (from --methods-from PATH)" or " (from entry point ...)" for a method loaded from outside
    the package, so that an error about it says where to look; "" for a built-in."""
    source = _LOADED.get(name)
    if source is None:
        return ""
    if source.entry_point is not None:
        return f" (from entry point {source.entry_point})"
    return f" (from --methods-from {source.path!r})"


def source_code(source: MethodSource) -> dict[str, str]:
    """The text of a file or package method's files, to ship with its runs (others: none, a
    worker imports them by module name)."""
    if source.origin not in ("file", "package"):
        return {}
    root = Path(source.path)
    # Bytes decoded as they are (no newline translation), so that the worker's digest matches.
    if source.origin == "file":
        return {root.name: root.read_bytes().decode()}
    return {name: file.read_bytes().decode() for name, file in _python_files(root).items()}


def import_shipped(source: Mapping[str, Any], code: Mapping[str, str]) -> None:
    """In a worker: import the method code the driver planned with, checking its digest.

    A file or package method is imported from the text that travelled with the run (written to a
    private temporary folder); a built-in or installed one from its module, whose files must hash
    as the driver's did.
    """
    origin, module = source["origin"], source["module"]
    if origin in ("file", "package"):
        files = {name: _sha256(text.encode()) for name, text in code.items()}
        shipped = MethodSource(origin, module, source["path"], files)
        if shipped.sha256 != source["sha256"]:
            raise MethodLoadError(f"the code shipped for {module!r} is not the code planned with")
        if module in sys.modules:
            return
        folder = Path(tempfile.mkdtemp(prefix="practice_bench_method_"))
        root = folder / module if origin == "package" else folder
        for name, text in code.items():
            target = root / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(text.encode())
        init = root / "__init__.py" if origin == "package" else root / next(iter(code))
        imported = _import(module, init, [str(root)] if origin == "package" else None)
        for method in _defined_methods(imported, module):
            register_method(method)
            _LOADED[method.name] = MethodSource(origin, module, source["path"], files)
        return
    imported = importlib.import_module(module)
    if origin == "entry_point":
        path, here = _module_files(module)
    else:
        path = Path(inspect.getfile(imported)).resolve()
        here = {path.name: _sha256(path.read_bytes())}
    if MethodSource(origin, module, str(path), here).sha256 != source["sha256"]:
        raise MethodLoadError(
            f"the code of {module!r} on this worker ({path}) differs from the driver's: "
            "install the same practice-bench and method packages on every node"
        )
