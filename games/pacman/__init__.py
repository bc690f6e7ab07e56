"""PacMan, the package behind :mod:`practice_bench.games.pacman_v0` (whose docstring is the manual).

One module per role: ``layout`` (the text legend, its validation and the move tables), ``state``
(the typed episode state), ``rules`` (moves, legal actions, collisions, scoring), ``ghosts`` (the
scripted ghost policies), ``observation`` (numpy pixels and features), ``viewer`` (pygame colour
frames), ``game`` (the rules core the AEC adapter drives) and ``env`` (the AEC env).
"""
