"""What a practice method's code may not change, checked after its import and around every hook.

The leaderboard runs a stranger's method in the learner's own process. Beside the policy's
checksum (base.PolicyGuard), :class:`Integrity` takes, before the method's code is imported, a
fingerprint of what the learner relies on, and compares it after the import, after the method
is built and after every hook call:

* the library functions and classes the run calls: the dictionaries of every loaded
  practice_bench module and of the classes defined there, of torch, torch.nn.functional,
  torch.autograd, torch.optim, torch.Tensor, torch.nn.Module, numpy, numpy.random, math and
  builtins (by identity: a patched function or an added attribute differs), and the import
  machinery (sys.meta_path, with the import guard in it);
* the process: no more threads after a hook than before it, no child processes, no trace or
  profile function, torch's thread counts as set.

Any difference fails the run as tampered (base.TamperError). These are checks of the process by
itself, which code running in it can defeat with enough effort (ctypes, the garbage collector);
what it cannot defeat is the replay of every match outside it (practice_bench/match_replay.py).
"""

from __future__ import annotations

import operator
import os
import sys
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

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


def _watched_dicts() -> Iterator[tuple[str, Any, bool]]:
    """(name, namespace, whether a new attribute counts): a module may gain attributes as it
    imports lazily; a class may not."""
    import torch

    for name, module in sorted(sys.modules.items()):
        if isinstance(module, ModuleType) and (
            name == "practice_bench" or name.startswith("practice_bench.")
        ):
            yield name, vars(module), False
            for value in list(vars(module).values()):
                if isinstance(value, type) and value.__module__ == name:
                    yield f"{name}.{value.__qualname__}", value.__dict__, True
    for name in WATCHED_MODULES:
        module = sys.modules.get(name)
        if module is not None:
            yield name, vars(module), False
    yield "torch.Tensor", torch.Tensor.__dict__, True
    yield "torch.nn.Module", torch.nn.Module.__dict__, True


class _Namespace:
    """The identity of every attribute a namespace had when watched."""

    def __init__(self, name: str, namespace: Any, closed: bool) -> None:
        self.name, self.namespace, self.closed = name, namespace, closed
        keys = list(namespace)
        self.size = len(keys)
        self.get = operator.itemgetter(*keys) if len(keys) > 1 else None
        self.keys = keys
        self.ids = self._ids()

    def _ids(self) -> tuple[int, ...]:
        if self.get is None:
            return tuple(id(self.namespace[key]) for key in self.keys)
        return tuple(map(id, self.get(self.namespace)))

    def changed(self) -> bool:
        if self.closed and len(self.namespace) != self.size:
            return True
        try:
            return self._ids() != self.ids
        except KeyError:  # an attribute deleted
            return True


def thread_count() -> int:
    """This process's threads, as the kernel counts them (native ones too)."""
    return len(os.listdir("/proc/self/task"))


def _has_children() -> bool:
    for task in os.listdir("/proc/self/task"):
        try:
            if Path(f"/proc/self/task/{task}/children").read_text().strip():
                return True
        except OSError:
            continue
    return False


class Integrity:
    """A fingerprint of what a method may not change (module docstring), taken at
    :meth:`capture`, compared by :meth:`check`."""

    def __init__(self) -> None:
        import torch

        self._namespaces = [_Namespace(*watched) for watched in _watched_dicts()]
        self._meta_path = sys.meta_path
        self._finders = tuple(map(id, sys.meta_path))
        self._torch_threads = (torch.get_num_threads(), torch.get_num_interop_threads())
        self._children = os.path.exists("/proc/self/task")

    @classmethod
    def capture(cls) -> Integrity:
        return cls()

    def problem(self, threads_before: int | None = None) -> str | None:
        """What differs from the capture, in a few words; None where nothing does."""
        import torch

        for namespace in self._namespaces:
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
