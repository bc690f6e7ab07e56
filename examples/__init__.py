"""Short scripts that train on practice-bench's games with the libraries people already use.

Each runs as ``python examples/NAME.py`` and exposes a ``main`` that tests/examples calls with a few
thousand steps, so that a change in the games or the libraries that breaks one shows.
"""
