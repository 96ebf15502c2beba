"""Small helpers around one long-lived ``clingo.Control``, shared by the solving backends.

Each helper does one thing the backends would otherwise repeat: make a control whose messages go
to :mod:`logging`, load encoding files that live in the package, add facts without building
program text, ground and solve while timing it into a :class:`~dmapf.asp.session.SolveStats`, and
honour a ``time.monotonic()`` deadline by interrupting the solver.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Sequence
from importlib.resources import as_file, files

import clingo

from dmapf.asp.session import SolveStats
from dmapf.status import Status

log = logging.getLogger(__name__)

Part = tuple[str, Sequence[clingo.Symbol]]


def _route_message(code: clingo.MessageCode, message: str) -> None:
    # The core never prints: clingo's warnings go to the log (stderr, if the CLI configures it).
    log.debug("clingo %s: %s", code.name, message.strip())


def new_control(arguments: Sequence[str] = ()) -> clingo.Control:
    """A control that stops at the first model (the backends only ask "is there a plan?")."""
    return clingo.Control(["--models=1", *arguments], logger=_route_message, message_limit=100)


def load_encodings(control: clingo.Control, package: str, names: Iterable[str]) -> None:
    """Load the ``.lp`` files ``names`` of ``package`` (a dotted name, e.g. ``dmapf.asp.encodings``).

    The ``as_file`` context stays open while clingo reads each file, so that clingo's messages
    name a real file and line even when the package is installed as a zip.
    """
    root = files(package)
    for name in names:
        with as_file(root.joinpath(name)) as path:
            control.load(str(path))


def add_facts(
    control: clingo.Control, facts: Iterable[clingo.Symbol], stats: SolveStats | None = None
) -> None:
    """Add ``facts`` through the backend: later ``ground`` calls see them as facts, no text is parsed.

    With ``stats``, the time it takes counts as grounding (``stats.ground_s``): the facts are
    part of the ground program.
    """
    start = time.perf_counter()
    with control.backend() as backend:
        add_atom, add_rule = backend.add_atom, backend.add_rule
        for fact in facts:
            add_rule([add_atom(fact)])
    if stats is not None:
        stats.ground_s += time.perf_counter() - start


def ground(control: clingo.Control, parts: Sequence[Part], stats: SolveStats) -> None:
    """Ground ``parts`` in one call, adding its wall time to ``stats.ground_s``."""
    start = time.perf_counter()
    control.ground(list(parts))
    stats.ground_s += time.perf_counter() - start


def remaining(deadline: float | None) -> float | None:
    """Seconds left until ``deadline`` (never negative), or None without a deadline."""
    return None if deadline is None else max(0.0, deadline - time.monotonic())


def within(deadline: float | None, seconds: float) -> float:
    """The earlier of ``deadline`` (None: none) and ``seconds`` from now, as a
    ``time.monotonic()`` value: the deadline of a step that has a time of its own."""
    own = time.monotonic() + seconds
    return own if deadline is None else min(deadline, own)


def expired(deadline: float | None) -> bool:
    return deadline is not None and time.monotonic() >= deadline


def solve(
    control: clingo.Control,
    deadline: float | None,
    stats: SolveStats,
    assumptions: Sequence[tuple[clingo.Symbol, bool]] = (),
) -> tuple[Status, list[clingo.Symbol]]:
    """Solve once under ``assumptions``; return the status and the shown symbols of the model found.

    The solve runs asynchronously and is interrupted when ``deadline`` passes (``Status.TIMEOUT``,
    unless a model arrived first). The symbols are those of the last model reported, so when the
    control optimises (``solve.models = 0``) they are the best model found; after an interrupt that
    one is not proven optimal, which the caller can tell by ``expired(deadline)``. Its wall time,
    the solver's conflicts and choices, and the size of the ground program so far are recorded in
    ``stats``.
    """
    if expired(deadline):
        return Status.TIMEOUT, []
    symbols: list[clingo.Symbol] = []

    def on_model(model: clingo.Model) -> None:
        symbols[:] = model.symbols(shown=True)

    start = time.perf_counter()
    with control.solve(assumptions=list(assumptions), on_model=on_model, async_=True) as handle:
        wait = remaining(deadline)
        if wait is None:
            handle.wait()
        elif not handle.wait(wait):
            control.interrupt()
            handle.wait()
        result = handle.get()
    stats.solve_s += time.perf_counter() - start
    stats.solve_calls += 1
    record_statistics(control, stats)
    if result.satisfiable:
        return Status.OK, symbols
    if result.interrupted:
        return Status.TIMEOUT, []
    return Status.UNSAT, []


def record_statistics(control: clingo.Control, stats: SolveStats) -> None:
    """Add the last solve call's conflicts and choices; set the ground program's atoms and rules.

    clingo accumulates ``problem.lp`` over the steps of a multi-shot run (it is the size of the
    whole ground program), while ``solving.solvers`` describes the last solve call only.
    """
    statistics = control.statistics
    lp = statistics.get("problem", {}).get("lp", {})
    solvers = statistics.get("solving", {}).get("solvers", {})
    stats.atoms = int(lp.get("atoms", 0))
    stats.rules = int(lp.get("rules", 0))
    stats.conflicts += int(solvers.get("conflicts", 0))
    stats.choices += int(solvers.get("choices", 0))
