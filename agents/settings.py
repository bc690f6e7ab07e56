"""Settings dataclasses (a learner's config, a method's Options) built from JSON-like mappings."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any


def settings_from_mapping(cls: type, values: Mapping[str, Any], label: str, owner: str) -> Any:
    """``cls(**values)`` with clear errors: unknown names list the known ones, a bad value says
    which; JSON lists given for tuple settings become tuples.

    ``label`` names the values ("learner options"), ``owner`` whose they are ("learner 'a2c'").
    """
    values = dict(values)
    fields = {field.name: field for field in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise ValueError(
            f"unknown {label} {unknown} for {owner}; its options: {sorted(fields) or 'none'}"
        )
    defaults = {
        field.name: field.default
        for field in fields.values()
        if field.default is not dataclasses.MISSING
    }
    for name, value in values.items():
        if isinstance(defaults.get(name), tuple) and isinstance(value, list):
            values[name] = tuple(value)
    try:
        return cls(**values)
    except TypeError as error:
        raise ValueError(f"{label} {values} for {owner}: {error}") from None
