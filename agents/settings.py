"""Validated settings: every field of a settings dataclass checked against its type annotation.

A learner's config (``A2CConfig``), a method's ``Options``, a budget, a schedule or a suite
declares its fields with annotations that say what is allowed, constraints included::

    @dataclass(frozen=True)
    class Options:
        learning_rate: Annotated[float, Gt(0)] = 1e-3
        mode: Literal["next", "replay"] = "next"

        def __post_init__(self) -> None:
            check_fields(self)

:func:`check_fields` validates each field's value with pydantic against its annotation, strictly
(no strings for numbers, no booleans for integers, no NaN or infinity), and stores the value as
the annotation has it (a JSON list given for a tuple becomes a tuple, an int for a float a
float). :func:`settings_from_mapping` builds such a dataclass from a JSON-like mapping, naming
unknown keys with the nearest valid name. Errors are one ``ValueError`` sentence naming the
setting, its value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import typing
from collections.abc import Iterable, Mapping
from typing import Any

from pydantic import ConfigDict, PydanticSchemaGenerationError, TypeAdapter, ValidationError

_STRICT = ConfigDict(strict=True, allow_inf_nan=False)


@functools.cache
def _adapter(annotation: Any) -> TypeAdapter[Any] | None:
    """The validator of ``annotation``; None for a type pydantic cannot check (a user's own
    class in a method's options), which is then taken as it is."""
    try:
        return TypeAdapter(annotation, config=_STRICT)
    except PydanticSchemaGenerationError:
        return None


@functools.cache
def _field_types(cls: type) -> dict[str, Any]:
    hints = typing.get_type_hints(cls, include_extras=True)
    return {field.name: hints[field.name] for field in dataclasses.fields(cls)}


def _tuples(value: Any) -> Any:
    """JSON arrays as tuples, so that strict tuple annotations accept what JSON gives back."""
    if isinstance(value, list):
        return tuple(_tuples(item) for item in value)
    return value


def _reason(error: ValidationError) -> str:
    first = error.errors()[0]
    where = "".join(f"[{part}]" for part in first["loc"])
    message = first["msg"][0].lower() + first["msg"][1:]
    return f"{message} (at {where})" if where else message


SHOWN_ITEMS = 5  # items of a long list an error echoes before it gives their count
SHOWN_CHARACTERS = 80  # characters of a long text (a repr too) an error echoes


def shown(value: Any) -> str:
    """``repr(value)`` short enough for a one-line error: a long list or tuple as its first
    items and its length, a long text as its start and its length."""
    if isinstance(value, list | tuple) and len(value) > SHOWN_ITEMS:
        first = ", ".join(shown(item) for item in value[:SHOWN_ITEMS])
        opening, closing = "[]" if isinstance(value, list) else "()"
        return f"{opening}{first}, ... ({len(value):,} items){closing}"
    text = repr(value)
    if len(text) > SHOWN_CHARACTERS:
        return f"{text[:SHOWN_CHARACTERS]}... ({len(text):,} characters)"
    return text


def check_value(name: str, value: Any, annotation: Any) -> Any:
    """``value`` validated against ``annotation`` (converted as above); a ValueError naming
    ``name`` otherwise."""
    if isinstance(annotation, type) and dataclasses.is_dataclass(annotation):
        if not isinstance(value, annotation):  # a nested settings object validates itself
            raise ValueError(
                f"{name}={shown(value)} is not allowed: it must be of type {annotation.__name__}"
            )
        return value
    adapter = _adapter(annotation)
    if adapter is None:
        return value
    try:
        return adapter.validate_python(_tuples(value))
    except ValidationError as error:
        raise ValueError(f"{name}={shown(value)} is not allowed: {_reason(error)}") from None


def check_fields(instance: Any) -> None:
    """Validate every field of the dataclass ``instance`` against its annotation, in place."""
    cls: type = type(instance)  # mypy does not count type[Any] as the Hashable the cache asks for
    for name, annotation in _field_types(cls).items():
        value = getattr(instance, name)
        checked = check_value(name, value, annotation)
        if checked is not value:
            object.__setattr__(instance, name, checked)


def nearest(name: str, choices: Iterable[str]) -> str:
    """ " (did you mean 'x'?)" for the closest of ``choices``, or "" when none is close."""
    choices = list(choices)
    found = difflib.get_close_matches(name, choices, n=1, cutoff=0.6)
    # A shortened name ("entropy" for "entropy_coefficient") or initials ("lr" for
    # "learning_rate") are close too, though not by ratio.
    found = found or sorted((c for c in choices if name and name in c), key=len)[:1]
    found = found or [
        c for c in choices if "_" in c and name == "".join(w[0] for w in c.split("_"))
    ]
    return f" (did you mean {found[0]!r}?)" if found else ""


def check_keys(given: Iterable[str], allowed: Iterable[str], label: str, owner: str) -> None:
    """Refuse names of ``given`` that are not ``allowed``, each with its nearest valid name."""
    allowed = sorted(allowed)
    unknown = sorted(set(given) - set(allowed))
    if unknown:
        named = ", ".join(f"{name!r}{nearest(name, allowed)}" for name in unknown)
        raise ValueError(
            f"unknown {label} {named} for {owner}; its {label}: {', '.join(allowed) or 'none'}"
        )


def settings_from_mapping(cls: type, values: Mapping[str, Any], label: str, owner: str) -> Any:
    """``cls(**values)`` with clear errors: unknown names (with the nearest known one), values
    of the wrong type or out of range; ``label`` names the values ("learner options"), ``owner``
    whose they are ("learner 'a2c'")."""
    if not isinstance(values, Mapping):
        raise ValueError(
            f"{label} for {owner} must be a mapping of names to values, not {values!r}"
        )
    check_keys(values, [field.name for field in dataclasses.fields(cls)], label, owner)
    try:
        return cls(**{name: _tuples(value) for name, value in values.items()})
    except ValueError as error:
        raise ValueError(f"{label} for {owner}: {error}") from None
    except TypeError as error:
        raise ValueError(f"{label} {dict(values)} for {owner}: {error}") from None
    except Exception as error:  # a failed assert (or any other check) in its __post_init__
        reason = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        raise ValueError(
            f"{label} {dict(values)} for {owner}: {cls.__qualname__} refused them ({reason})"
        ) from None
