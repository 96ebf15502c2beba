"""The command group ``dmapf`` and what every command shares: one-line errors, exit codes, logging.

Exit codes (docs/semantics.md, section 12): 0 success, 1 a negative answer (invalid plan,
unsolvable, timeout), 2 bad input, with one line naming the file, the place and the problem, never
a traceback.
"""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Callable, Sequence
from functools import wraps
from pathlib import Path
from typing import Any, NoReturn, TextIO, TypeVar

import click

from dmapf import __version__
from dmapf.errors import BadInput, DmapfError

F = TypeVar("F", bound=Callable[..., Any])

EXIT_OK, EXIT_NEGATIVE, EXIT_BAD_INPUT = 0, 1, 2

FILE = click.Path(dir_okay=False, path_type=Path)  # an input or output file argument
DIR = click.Path(file_okay=False, path_type=Path)  # a folder argument

#: The optional packages, by top-level module, and the extra of pyproject.toml that installs each:
#: `dmapf solve` needs none of them.
EXTRAS: dict[str, str] = {
    "PIL": "render",
    "imageio_ffmpeg": "render",
    "matplotlib": "experiments",
    "tqdm": "experiments",
    "distributed": "cluster",
    "dask": "cluster",
    "fastapi": "service",
    "uvicorn": "service",
}


def fail(message: str, code: int = EXIT_BAD_INPUT) -> NoReturn:
    """Print ``dmapf: message`` on stderr and exit with ``code``."""
    click.echo(f"dmapf: {message}", err=True)
    sys.exit(code)


def friendly(func: F) -> F:
    """Turn dmapf's errors (and unexpected OS errors on user files) into one line and exit 2;
    a missing optional package too, naming the extra that installs it."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except BadInput as e:
            fail(f"error: {e}")
        except ModuleNotFoundError as e:
            extra = EXTRAS.get((e.name or "").partition(".")[0])
            if extra is None:
                raise  # not an optional package: a broken installation, worth its traceback
            install = f"pip install 'dmapf[{extra}]'"
            fail(f"error: this command needs {e.name}, from dmapf's {extra} extra: {install}")
        except BrokenPipeError:  # the reader went away (`dmapf ... | head`): nothing to report
            sys.stderr.close()
            sys.exit(EXIT_OK)
        except OSError as e:
            name = e.filename if e.filename is not None else ""
            fail(f"error: {name}: {e.strerror or e}")
        except DmapfError as e:
            fail(f"error: {e}", EXIT_NEGATIVE)

    return wrapper  # type: ignore[return-value]


def refuse_overwrite(path: Path | None, force: bool) -> None:
    """Nothing the user gave is overwritten without asking: ``--force`` is the asking."""
    if path is not None and path.exists() and not force:
        raise BadInput("exists; pass --force to overwrite it", source=str(path))


class _NeverRaised(click.UsageError):
    """Stands for NoArgsIsHelpError under click 8.1, which has none."""


# click 8.2 on: a group called without a command raises this usage error, whose message is the help
_NO_ARGS_IS_HELP: type[click.UsageError] = getattr(click.exceptions, "NoArgsIsHelpError", _NeverRaised)


class Group(click.Group):
    """Click's usage errors (an unknown option, a bad or missing value) exit 2 already; their
    message is kept to one line here, as dmapf's own errors are (click prints the usage, a hint
    and the error on four)."""

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, **extra)
        try:
            code = super().main(args, prog_name, complete_var, False, **extra)
        except _NO_ARGS_IS_HELP as e:  # `dmapf` alone: the help, as click shows it
            e.show()
            sys.exit(e.exit_code)
        except click.UsageError as e:
            where = f" (see '{e.ctx.command_path} --help')" if e.ctx is not None else ""
            fail(f"error: {e.format_message()}{where}", e.exit_code)
        except click.ClickException as e:
            e.show()
            sys.exit(e.exit_code)
        except click.Abort:
            fail("aborted", 1)
        sys.exit(code if isinstance(code, int) else EXIT_OK)


class _Stderr(logging.StreamHandler[TextIO]):
    """A handler writing to whatever ``sys.stderr`` is when a record comes (click's test runner
    swaps the stream for each call; a stream captured once would be closed by the next)."""

    @property
    def stream(self) -> TextIO:
        return sys.stderr

    @stream.setter
    def stream(self, _: TextIO) -> None:
        pass


def configure_logging(verbosity: int) -> None:
    """Send log records to stderr: warnings and errors always; with ``verbosity`` 1 every record
    of dmapf (clingo's messages among them: the solver logs them at debug level); with 2 or more
    every record of the libraries too (Dask, matplotlib, ...)."""
    root = logging.getLogger()
    for handler in [h for h in root.handlers if isinstance(h, _Stderr)]:
        root.removeHandler(handler)  # one handler however often main runs in one process (tests)
    handler = _Stderr()
    handler.setFormatter(logging.Formatter("dmapf: %(levelname)s: %(name)s: %(message)s"))
    root.addHandler(handler)
    root.setLevel(logging.DEBUG if verbosity >= 2 else logging.WARNING)
    logging.getLogger("dmapf").setLevel(logging.DEBUG if verbosity >= 1 else logging.NOTSET)


@click.group(cls=Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="dmapf")
@click.option(
    "-v",
    "--verbose",
    count=True,
    help="Log more on stderr: -v dmapf's debug records (clingo's messages), -vv the libraries' too.",
)
def main(verbose: int) -> None:
    """dmapf: Dynamic MAPF with multi-shot ASP (clingo) and tunnels."""
    configure_logging(verbose)


# Whether the command line runs as its own process (the `dmapf` script, `python -m dmapf`), not
# called in another program's (a test's CliRunner): only then may a command end the process at
# once when its answer is out (:func:`end_process`).
_OWN_PROCESS = False


def run() -> None:
    """The ``dmapf`` script and ``python -m dmapf``: the group, as its own process."""
    global _OWN_PROCESS
    _OWN_PROCESS = True
    main(prog_name="dmapf")


def exit_now(code: int) -> NoReturn:
    """End the process with ``code`` at once, its output flushed: no interpreter teardown, no
    wait for the threads (one may be inside clingo) or for clingo to free what it built."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def end_process(code: int) -> None:
    """End the process with ``code`` now that the command's answer is printed and its files are
    written (:func:`exit_now`), when it runs as its own process (else return). Freeing a large
    ground program takes clingo seconds (2.0 s after a 2 GB grounding on room-32-32-4 with 200
    agents), which would pass a ``--timeout`` the answer kept."""
    if _OWN_PROCESS:
        exit_now(code)
