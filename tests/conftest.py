"""Shared fixtures: the tiny assets beside the tests and the benchmark files in ``../shared``.

A test that takes ``movingai_map`` or ``movingai_scen`` runs once for every ``.map`` or ``.scen``
file of ``shared/benchmarks/movingai`` (the ``shared/`` folder beside the repository), and is
skipped, saying why, when that folder is absent.
"""

from __future__ import annotations

from pathlib import Path

import pytest

ASSETS = Path(__file__).resolve().parent / "assets"
SHARED = Path(__file__).resolve().parents[2] / "shared"
MOVINGAI = SHARED / "benchmarks" / "movingai"
NO_SHARED = f"the shared benchmark folder {MOVINGAI} is absent"


@pytest.fixture
def assets() -> Path:
    """The folder of small hand-made fixtures (``tests/assets``)."""
    return ASSETS


@pytest.fixture
def shared_dir() -> Path:
    """The ``shared/`` folder beside the repository (SPEC, paper, benchmarks); skip when absent."""
    if not SHARED.is_dir():
        pytest.skip(f"the shared folder {SHARED} is absent")
    return SHARED


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    for name, folder, pattern in (("movingai_map", "maps", "*.map"), ("movingai_scen", "scen", "*.scen")):
        if name in metafunc.fixturenames:
            files = sorted((MOVINGAI / folder).glob(pattern))
            if files:
                metafunc.parametrize(name, files, ids=[f.name for f in files])
            else:
                metafunc.parametrize(name, [pytest.param(None, marks=pytest.mark.skip(reason=NO_SHARED))])
