"""The thin command line: parse arguments, call the library, print, choose the exit code.

Exit codes (SPEC section 3): 0 success, 1 a negative answer (invalid plan, unsolvable, timeout),
2 bad input, with one line naming the file, the place and the problem, never a traceback.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Any, TypeVar

import click

from dmapf import __version__
from dmapf.errors import BadInput, DmapfError

F = TypeVar("F", bound=Callable[..., Any])

EXIT_OK, EXIT_NEGATIVE, EXIT_BAD_INPUT = 0, 1, 2


def fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    click.echo(f"dmapf: {message}", err=True)
    sys.exit(code)


def friendly(func: F) -> F:
    """Turn dmapf's errors (and unexpected OS errors on user files) into one line and exit 2."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except BadInput as e:
            fail(f"error: {e}")
        except OSError as e:
            name = e.filename if e.filename is not None else ""
            fail(f"error: {name}: {e.strerror or e}")
        except DmapfError as e:
            fail(f"error: {e}", EXIT_NEGATIVE)
        return None

    return wrapper  # type: ignore[return-value]


def refuse_overwrite(path: Path | None, force: bool) -> None:
    """Nothing the user gave is overwritten without asking: ``--force`` is the asking."""
    if path is not None and path.exists() and not force:
        raise BadInput("exists; pass --force to overwrite it", source=str(path))


class Group(click.Group):
    """Click's usage errors exit 2 already; keep their message to one line."""


@click.group(cls=Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="dmapf")
def main() -> None:
    """dmapf: Dynamic MAPF with multi-shot ASP (clingo) and tunnels."""


# --- files: instances, maps, plans (dmapf.io) ---------------------------------------------------

# --- validation (dmapf.validate) -----------------------------------------------------------------

# --- solving (dmapf.online, dmapf.asp) -----------------------------------------------------------

# --- experiments (dmapf.experiments) -------------------------------------------------------------

# --- pictures (dmapf.render) ---------------------------------------------------------------------


if __name__ == "__main__":  # pragma: no cover
    main()
