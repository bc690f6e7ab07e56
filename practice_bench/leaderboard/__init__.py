"""Leaderboards: submissions re-run on a suite in a sandbox, stored as verifiable entries.

Scoring: ``submission`` (reading a submission folder, running none of its code),
``inspect_method`` (its method imported in a process of its own), ``scoring`` (every game x seed
re-run, contained), ``entry`` (the stored entry and its manifest), ``verify`` (files, provenance,
re-runs bit for bit), ``machine`` (what bit-identity depends on), ``heldout`` (secret seeds,
committed first), ``baselines`` (the built-in methods' entries shipped for local trials on the
smoke suite), ``versions`` (one board per suite version, the older ones closed).

Publishing: ``build`` (the board made from verified entries) writes what ``board_data``
(leaderboard.json's content), ``ranking`` (the scores, normalised, aggregated and ranked),
``columns`` (the table's columns), ``tables`` (CSV and Markdown), ``standing`` (what a board
says of itself), ``page`` and ``figures`` (the static page) and ``browser`` (its screenshot)
make, under the file names of ``board_files``.
"""
