"""What a practice method's code may not change, checked after its import and around every hook.

The leaderboard runs a stranger's method in the learner's own process. Beside the policy's
checksum (base.PolicyGuard), :class:`Integrity` takes, before the method's code is imported, a
fingerprint of what the learner relies on, and compares it after the import, after the method
is built and after every hook call:

* the library functions and classes the run calls: every attribute of every loaded
  practice_bench module and of the classes defined there (a class may gain none), and of torch,
  torch.nn.functional, torch.autograd, torch.optim, torch.Tensor, torch.nn.Module, numpy,
  numpy.random, math, builtins and sys the attributes practice_bench's code reads (by identity:
  a patched function differs), and the import machinery (sys.meta_path, with the import guard
  in it);
* the process: no more threads after a hook than before it, no child processes, no trace or
  profile function, torch's thread counts as set.

A hook's check reads the process's state and one thirty-second of the attributes, in turn, so that
all of them are read every 32 hooks; the end of every block reads all of them. Any difference
fails the run as tampered (base.TamperError). These are checks of the process by
itself, which code running in it can defeat with enough effort (ctypes, the garbage collector);
what it cannot defeat is the replay of every match outside it (practice_bench/match_replay.py).
"""

from __future__ import annotations

import operator
import os
import sys
import threading
import types
from collections.abc import Iterable, Iterator
from types import ModuleType
from typing import Any

GROUPS = 32
WATCHED_MODULES = (
    "torch",
    "torch.nn.functional",
    "torch.autograd",
    "torch.autograd.forward_ad",
    "torch.optim",
    "numpy",
    "numpy.random",
    "math",
    "builtins",
    "sys",
)


def _practice_bench_namespaces() -> Iterator[tuple[str, Any, bool]]:
    for name, module in sorted(sys.modules.items()):
        if isinstance(module, ModuleType) and (
            name == "practice_bench" or name.startswith("practice_bench.")
        ):
            yield name, vars(module), False
            for value in list(vars(module).values()):
                if isinstance(value, type) and value.__module__ == name:
                    yield f"{name}.{value.__qualname__}", value.__dict__, True


def _names_used(namespaces: list[tuple[str, Any, bool]]) -> set[str]:
    """Every global and attribute name practice_bench's functions read: of a library's
    attributes, those are the ones the learner uses."""
    found: set[str] = set()
    codes = []
    for _, namespace, _ in namespaces:
        for value in list(namespace.values()):
            function = getattr(value, "__func__", value)
            function = getattr(function, "fget", function)  # a property's getter
            code = getattr(function, "__code__", None)
            if isinstance(code, types.CodeType):
                codes.append(code)
    while codes:
        code = codes.pop()
        found.update(code.co_names)
        codes.extend(c for c in code.co_consts if isinstance(c, types.CodeType))
    return found


def _watched_dicts() -> Iterator[tuple[str, Any, bool, set[str] | None]]:
    """(name, namespace, whether a new attribute counts, which attributes: None for all):
    practice_bench's modules (which may gain attributes as they import lazily) and classes
    (which may not), and of the libraries the attributes practice_bench reads."""
    import torch

    own = list(_practice_bench_namespaces())
    for name, namespace, closed in own:
        yield name, namespace, closed, None
    used = _names_used(own)
    for name in WATCHED_MODULES:
        module = sys.modules.get(name)
        if module is not None:
            yield name, vars(module), False, used
    yield "torch.Tensor", torch.Tensor.__dict__, False, used
    yield "torch.nn.Module", torch.nn.Module.__dict__, False, used


class _Namespace:
    """The identity of every watched attribute a namespace had when watched."""

    def __init__(self, name: str, namespace: Any, closed: bool, only: set[str] | None) -> None:
        self.name, self.namespace, self.closed = name, namespace, closed
        keys = [key for key in namespace if only is None or key in only]
        self.size = len(namespace)
        self.keys = keys
        self.get = operator.itemgetter(*keys) if len(keys) > 1 else None
        self.values = self._values()

    def _values(self) -> tuple[Any, ...]:
        if self.get is None:
            return tuple(self.namespace[key] for key in self.keys)
        return self.get(self.namespace)  # type: ignore[no-any-return]

    def changed(self) -> bool:
        if self.closed and len(self.namespace) != self.size:
            return True
        try:
            return not all(map(operator.is_, self._values(), self.values))
        except KeyError:  # an attribute deleted
            return True


def thread_count() -> int:
    """This process's threads, as the kernel counts them (native ones too): procfs gives its
    task folder a link for each thread beside its own two, so one stat() says it."""
    return os.stat("/proc/self/task").st_nlink - 2


def _has_children() -> bool:
    """Whether this process has a child, running or ended (one that ended is reaped here): a
    run's process has none of its own, and orphans of its processes become its children."""
    try:
        os.waitpid(-1, os.WNOHANG)
    except ChildProcessError:
        return False
    return True


class Integrity:
    """A fingerprint of what a method may not change (module docstring), taken at
    :meth:`capture`, compared by :meth:`check`."""

    def __init__(self) -> None:
        import torch

        self._namespaces = [_Namespace(*watched) for watched in _watched_dicts()]
        # A hook's check reads one of GROUPS groups of the namespaces in turn (each about as
        # many attributes), a block's end all of them: hooks come every few env steps.
        self._groups: list[list[_Namespace]] = [[] for _ in range(GROUPS)]
        sizes = [0] * GROUPS
        for namespace in sorted(self._namespaces, key=lambda n: -len(n.keys)):
            lightest = sizes.index(min(sizes))
            self._groups[lightest].append(namespace)
            sizes[lightest] += len(namespace.keys) + 4  # a namespace's own cost, beside its keys
        self._turn = 0
        self._meta_path = sys.meta_path
        self._finders = tuple(map(id, sys.meta_path))
        self._torch_threads = (torch.get_num_threads(), torch.get_num_interop_threads())
        self._children = os.path.exists("/proc/self/task")

    @classmethod
    def capture(cls) -> Integrity:
        return cls()

    def problem(self, threads_before: int | None = None, every: bool = True) -> str | None:
        """What differs from the capture, in a few words; None where nothing does. ``every``
        False reads the next group of namespaces only (a hook's check)."""
        import torch

        if every:
            namespaces = self._namespaces
        else:
            namespaces = self._groups[self._turn % GROUPS]
            self._turn += 1
        for namespace in namespaces:
            if namespace.changed():
                return f"changed {namespace.name}"
        if sys.meta_path is not self._meta_path or tuple(map(id, sys.meta_path)) != self._finders:
            return "changed the import machinery (sys.meta_path)"
        if sys.gettrace() is not None or sys.getprofile() is not None:
            return "set a trace or profile function"
        if threading.gettrace() is not None or threading.getprofile() is not None:
            return "set a trace or profile function for threads"
        if (torch.get_num_threads(), torch.get_num_interop_threads()) != self._torch_threads:
            return "changed torch's thread count"
        if not self._children:
            return None
        if threads_before is not None and thread_count() > threads_before:
            return "started a thread"
        if _has_children():
            return "started a process"
        return None

    def before(self) -> int | None:
        """What :meth:`problem` compares a hook's threads with."""
        return thread_count() if self._children else None


class ImportGuard:
    """A finder first on sys.meta_path that refuses every module whose top-level package is not
    ``allowed`` (the standard library, practice_bench and the packages of constraints.txt): the
    leaderboard's rule on what a method may import, kept as it runs, importlib included."""

    def __init__(self, allowed: Iterable[str]) -> None:
        self.allowed = frozenset(allowed)

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> None:
        top = name.partition(".")[0]
        if top not in self.allowed:
            # Not found, as far as the run goes: code that tries an optional import catches it.
            raise ModuleNotFoundError(
                f"import of {name!r} is not allowed in a leaderboard run: a method may import "
                "the standard library, numpy, torch, practice_bench and the packages of "
                "constraints.txt",
                name=name,
            )

    def install(self) -> None:
        sys.meta_path.insert(0, self)  # type: ignore[arg-type]
