"""Sphinx configuration of practice-bench's documentation (MyST Markdown, the furo theme)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

# The generated parts (docs/_ext/bench_docs.py) and autodoc import the package, and so pygame.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "practice-bench"
author = "the practice-bench authors"
copyright = "2026, the practice-bench authors"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "bench_docs",
]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build", "_generated", "_ext"]

html_theme = "furo"
html_title = "practice-bench"
# The commands' help texts name options (--suite) in prose, which smart quotes would make dashes.
smartquotes = False

myst_enable_extensions = ["colon_fence", "dollarmath"]
# Headings up to ### get anchors, so that [text](page.md#a-heading) links resolve and are checked.
myst_heading_anchors = 3

# Every cross-reference must resolve (make docs runs sphinx-build -n -W): only names from other
# projects are let through, since without network access there is no intersphinx inventory.
nitpicky = True
nitpick_ignore_regex = [
    (
        r"py:.*",
        r"(numpy|np|torch|pandas|pd|gymnasium|pettingzoo|pymunk|pygame|scipy|pyarrow|typer|"
        r"matplotlib|pathlib|os|typing|collections|dataclasses|enum|types|abc|concurrent|"
        r"annotated_types|pydantic|io|random|importlib)(\..*)?",
    ),
    # annotated_types' bounds (Annotated[int, Ge(1)]) as a signature shows them
    (r"py:class", r"(ge|gt|le|lt|min_length|max_length)=.*"),
    # Gymnasium's type variables in LearnerEnv's base class
    (r"py:class", r"(ObsType|ActType)"),
    # the standard library's module type, which a signature names by its short name
    (r"py:class", r"ModuleType"),
]

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
# Overridden methods without a docstring of their own (Gymnasium's reset, step, render) would
# bring in their parent's, written for another project's cross-references.
autodoc_inherit_docstrings = False
