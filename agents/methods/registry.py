"""The method registry: every practice method by name, and their options from mappings.

Built-in methods register when :mod:`practice_bench.agents.methods` is imported; a method of
one's own registers when its file is loaded (:mod:`.loading`) or with :func:`register_method`.
The harness, the CLI and the leaderboard look methods up here; a method author only needs
``register_method``, which the facade (:mod:`practice_bench.agents.methods`) exports.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from ..settings import check_fields, settings_from_mapping
from .base import PracticeMethod
from .definitions import same_definition

METHODS: dict[str, type[PracticeMethod]] = {}


def register_method(method: type[PracticeMethod]) -> type[PracticeMethod]:
    """Register a method class under its ``name`` (usable as a class decorator).

    Registering the same definition again (a notebook cell run twice) replaces it; a different
    class under a name already taken is refused.
    """
    if not (isinstance(method, type) and issubclass(method, PracticeMethod)):
        raise TypeError(f"{method!r} is not a PracticeMethod subclass")
    if not method.name or not method.name.isidentifier():
        raise ValueError(f"method name {method.name!r} must be a non-empty identifier")
    known = METHODS.get(method.name)
    if known is not None and known is not method and not same_definition(known, method):
        raise ValueError(
            f"a different method is already registered as {method.name!r} "
            f"({known.__module__}.{known.__qualname__}); give yours another name"
        )
    if not dataclasses.is_dataclass(method.Options):
        raise TypeError(f"{method.__name__}.Options must be a dataclass")
    METHODS[method.name] = method
    return method


def known_methods() -> str:
    return ", ".join(METHODS)


HOW_TO_ADD = (
    "a method of your own becomes known when its file is loaded (practice-bench run "
    "--methods-from FILE, or agents.methods.loading.load_methods_from(FILE)) or when its package "
    "is installed with an entry point in the group 'practice_bench.methods'"
)


def get_method(name: str) -> type[PracticeMethod]:
    """The method registered as ``name`` (an installed package's is loaded on first use); a
    ValueError listing the known ones and saying how to add one otherwise."""
    if not isinstance(name, str):
        raise ValueError(f"a method is named by a string, not {name!r}")
    if name not in METHODS:
        from .loading import entry_points, load_entry_point

        if name in entry_points():
            return load_entry_point(name)
        raise ValueError(f"unknown method {name!r}; known methods: {known_methods()}; {HOW_TO_ADD}")
    return METHODS[name]


def make_options(
    method: type[PracticeMethod],
    values: Mapping[str, Any],
    learner: str | None = None,
    game: str | None = None,
) -> Any:
    """``method.Options`` from a mapping, with clear errors for unknown names and bad values;
    resolved for ``learner`` and ``game`` (an env id) when both are given."""
    from .loading import origin_note

    owner = f"method {method.name!r}{origin_note(method.name)}"
    options = settings_from_mapping(method.Options, values, "options", owner)
    try:  # a method's own Options may check less than their annotations say
        check_fields(options)
    except ValueError as error:
        raise ValueError(f"options for {owner}: {error}") from None
    if learner is not None and game is not None:
        options = method.resolve_options(options, learner, game)
    return options


def options_to_dict(options: Any) -> dict[str, Any]:
    return dataclasses.asdict(options)
