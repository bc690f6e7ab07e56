"""Learners, networks and practice methods of practice-bench."""

from .errors import NonFiniteLossError

__all__ = ["NonFiniteLossError"]
