"""What a leaderboard's folder holds, by file name, and the layout version of its JSON.

``<root>/<suite>-v<N>/`` holds ``leaderboard.json`` (the source of truth), ``leaderboard.csv``
and ``README.md`` (the table), ``index.html`` with ``figures/`` (the page) and
``screenshot.png``; its entries are under ``entries/`` (leaderboard/entry.py).
"""

from __future__ import annotations

# leaderboard.json's layout, bumped when a key changes meaning; what the scores mean is versioned
# apart, under "scoring", so a closed board of an older definition is still read.
FORMAT = 1
JSON_FILE, CSV_FILE, README_FILE = "leaderboard.json", "leaderboard.csv", "README.md"
PAGE_FILE, SCREENSHOT_FILE, FIGURES = "index.html", "screenshot.png", "figures"
