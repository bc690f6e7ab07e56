"""What the browser tests read of a rendered board: whether its tables fit the window."""

from __future__ import annotations

from practice_bench.leaderboard.browser import WIDTH, Chromium

# Whether each table shown, and the page, fit the window without scrolling sideways.
FITS = """
({
  page: document.documentElement.scrollWidth <= window.innerWidth,
  window: window.innerWidth,
  tables: [...document.querySelectorAll("table.board")].filter((t) => t.checkVisibility()).map(
    (t) => [t.id, t.parentElement.scrollWidth, t.parentElement.clientWidth]),
})
"""


def assert_fits(browser: Chromium) -> list[str]:
    """Assert that the page and every table shown fit a WIDTH px window; the tables' ids."""
    browser.call(
        "Emulation.setDeviceMetricsOverride",
        {"width": WIDTH, "height": 900, "deviceScaleFactor": 1, "mobile": False},
    )
    fits = browser.evaluate(FITS)
    assert fits["window"] == WIDTH and fits["page"], fits
    for name, scrolled, width in fits["tables"]:
        assert scrolled <= width, f"{name} scrolls sideways: {scrolled} px in {width} px"
    return sorted(name for name, _, _ in fits["tables"])
