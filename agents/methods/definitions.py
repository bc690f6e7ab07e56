"""Whether two method classes are the same definition, by what their code says.

The registry asks this when a name is registered a second time: a notebook cell run again makes
a new class object of the same code (accepted, it replaces the first), where another class
under a taken name is refused. Digests of method files for results and entries are
:mod:`.loading`'s (``MethodSource``); this compares classes in one process only.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
from typing import Any


def _code(code: types.CodeType) -> tuple[Any, ...]:
    """A function's code without where it was written (a notebook cell run again has another
    file name and line)."""
    consts = tuple(_code(c) if isinstance(c, types.CodeType) else repr(c) for c in code.co_consts)
    return (code.co_code, consts, code.co_names, code.co_varnames)


def definition(cls: type) -> Any:
    """What a class says: its source text where Python can find it, else (a class defined in a
    notebook or in ``python -c``) its attributes and its functions' code."""
    try:
        return inspect.getsource(cls)
    except (OSError, TypeError):
        parts: list[tuple[str, Any]] = []
        for name, value in sorted(vars(cls).items()):
            function = getattr(value, "__func__", value)
            if isinstance(getattr(function, "__code__", None), types.CodeType):
                parts.append((name, _code(function.__code__)))
            elif isinstance(value, type) and dataclasses.is_dataclass(value):
                fields = [
                    (f.name, repr(f.type), repr(f.default)) for f in dataclasses.fields(value)
                ]
                parts.append((name, tuple(fields)))
            elif not name.startswith("__"):
                parts.append((name, repr(value)))
        return tuple(parts)


def same_definition(one: type, other: type) -> bool:
    """Whether two classes are the same definition: the same module, name and code."""
    if (one.__module__, one.__qualname__) != (other.__module__, other.__qualname__):
        return False
    return bool(definition(one) == definition(other))
