"""The packages the distribution installs, found rather than listed (the rest is pyproject.toml).

games/ and agents/ sit at the top of the repository but install inside practice_bench
(``package-dir`` in pyproject.toml). setuptools' own discovery cannot remap folders, so this finds
every folder under each mapped one, data-only ones (games/pacman/layouts) included: a new game's
folder installs without an edit here or in pyproject.toml.
"""

from setuptools import find_namespace_packages, setup

# Each installed package and the folder it is read from; pyproject.toml's package-dir says the same.
MAPPED_FOLDERS = {
    "practice_bench": "practice_bench",
    "practice_bench.games": "games",
    "practice_bench.agents": "agents",
}


def mapped_packages() -> list[str]:
    """Every package the distribution installs: the mapped ones and every folder below them."""
    packages = []
    for package, folder in MAPPED_FOLDERS.items():
        below = find_namespace_packages(folder, exclude=["__pycache__", "*.__pycache__"])
        packages += [package, *(f"{package}.{name}" for name in below)]
    return packages


setup(packages=mapped_packages())
