"""dmapf: Dynamic Multi-Agent Path Finding with multi-shot ASP and tunnels.

Bogatarkan & Erdem, "A General Framework for Dynamic MAPF using Multi-Shot ASP and Tunnels",
TPLP 25(4), 2025.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dmapf")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0"
