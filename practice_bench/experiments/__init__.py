"""Experiments beyond the benchmark's sweeps, each a module with a command of its own:
``practice-bench experiment corridor-reward-maps`` (the paper's learned practice rewards over the
corridor's states) and ``practice-bench experiment corridor-finals`` (the corridor notes' table,
docs/study/log/2026-12-13-corridor.md).
"""
