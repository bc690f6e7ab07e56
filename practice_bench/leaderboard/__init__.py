"""Leaderboards: submissions re-run on a suite in a sandbox, stored as verifiable entries.

``submission`` (reading a submission folder, running none of its code), ``inspect_method`` (its
method imported in a process of its own), ``scoring`` (every game x seed re-run, contained),
``entry`` (the stored entry and its manifest), ``verify`` (files, provenance, re-runs bit for
bit), ``machine`` (what bit-identity depends on), ``baselines`` (the built-in methods' entries
shipped for local trials on the smoke suite).
"""
