"""One worker process per run: the run's :class:`~dmapf.online.OnlineRun` (its clingo control)
lives there, so that solving never runs on the server's event loop (clingo holds the interpreter
while it grounds) and a slow run never stalls another.

The server talks to its worker over a pipe, one request at a time: start (stage 0), observe an
event, or replay a stored run's events (a restart). A worker that overruns its deadline by more
than :data:`GRACE_S` is killed; the run is then rebuilt by replay.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import multiprocessing.forkserver
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

from dmapf.errors import BadInput
from dmapf.io.plan import plan_to_dict
from dmapf.methods.spec import MethodSpec
from dmapf.model import Event, Instance
from dmapf.online import OnlineRun, StageRecord
from dmapf.status import Status

GRACE_S = 5.0  # beyond a stage's deadline: the solver promises to be back within a second


@dataclass(frozen=True)
class StageAnswer:
    """What a stage gave: ``plan`` (the file form, with costs) when ``status`` is ok."""

    status: Status
    stats: dict[str, Any]
    plan: dict[str, Any] | None
    message: str = ""


@dataclass(frozen=True)
class Refused:
    """The event cannot be honoured by the plan being executed; the run is unchanged."""

    reason: str


class WorkerLost(Exception):
    """The worker died (``status`` 500) or overran its deadline (504); its run must be rebuilt."""

    def __init__(self, message: str, status: int = 500) -> None:
        self.status = status
        super().__init__(message)


# ---- the child's side --------------------------------------------------------------------------


def _answer(run: OnlineRun, rec: StageRecord) -> StageAnswer:
    status = Status(rec.status)
    if status is not Status.OK or run.plan is None:
        return StageAnswer(status, rec.as_dict(), None, run.message)
    return StageAnswer(status, rec.as_dict(), plan_to_dict(run.plan, run.result().costs))


def _stage(run: OnlineRun, event: Event | None, index: int, timeout: float) -> StageAnswer | Refused:
    run.deadline = time.monotonic() + timeout  # OnlineRun's deadline, renewed for every request
    try:
        rec = run.start() if event is None else run.observe(event, index)
    except BadInput as e:
        return Refused(str(e))
    return _answer(run, rec)


def _serve(conn: Connection, instance: Instance, method: MethodSpec) -> None:
    """The worker's loop: answer each request on ``conn`` until the server closes it."""
    run = OnlineRun(instance, method=method)
    while True:
        try:
            kind, payload, timeout = conn.recv()
        except (EOFError, KeyboardInterrupt):
            return
        if kind == "stage":
            event, index = payload
            conn.send(_stage(run, event, index, timeout))
            continue
        answers: list[StageAnswer | Refused] = []  # replay: stage 0, then each accepted event
        for n, event in enumerate([None, *payload]):
            got = _stage(run, event, n - 1, timeout)
            answers.append(got)
            if not isinstance(got, StageAnswer) or got.status is not Status.OK:
                break  # the rest would be refused: no plan is being executed
        conn.send(answers)


# ---- the server's side -------------------------------------------------------------------------

_context: Any = None


def _mp_context() -> Any:
    """Forkserver: each worker forks from a clean process that has dmapf and clingo imported
    already (fast to start), never from the server with its threads and event loop."""
    global _context
    if _context is None:
        _context = multiprocessing.get_context("forkserver")
        _context.set_forkserver_preload(["dmapf.service.worker"])
    return _context


def warm_up() -> None:
    """Start the forkserver now (it imports clingo: about a second), not on the first run's request."""
    _mp_context()
    multiprocessing.forkserver.ensure_running()


class RunWorker:
    """The server's handle on one run's worker process."""

    def __init__(self, instance: Instance, method: MethodSpec) -> None:
        ctx = _mp_context()
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, instance, method), daemon=True)
        self._proc.start()
        child.close()

    async def stage(self, event: Event | None, index: int, timeout: float) -> StageAnswer | Refused:
        """Stage 0 (``event`` None) or the stage of ``event``, the run's ``index``-th event."""
        got = await self._call(("stage", (event, index), timeout), timeout + GRACE_S)
        assert isinstance(got, StageAnswer | Refused)
        return got

    async def replay(self, events: Sequence[Event], timeout: float) -> list[StageAnswer | Refused]:
        """Stage 0 and each of ``events`` in order (a restored run); stops at the first failure."""
        got = await self._call(("replay", list(events), timeout), (timeout + GRACE_S) * (len(events) + 1))
        assert isinstance(got, list)
        return got

    async def _call(self, request: tuple[Any, ...], wait_s: float) -> object:
        loop = asyncio.get_running_loop()
        try:
            self._conn.send(request)
        except OSError as e:
            raise WorkerLost(f"the worker is gone ({e})") from None
        readable: asyncio.Future[None] = loop.create_future()
        fd = self._conn.fileno()

        def ready() -> None:
            if not readable.done():
                readable.set_result(None)

        loop.add_reader(fd, ready)
        try:
            await asyncio.wait_for(readable, wait_s)
        except TimeoutError:
            self.kill()
            raise WorkerLost(f"the solver overran its deadline by more than {GRACE_S:g} s", 504) from None
        except asyncio.CancelledError:
            # The request was dropped: its answer would be read by the next request; stop the
            # worker instead (the run is rebuilt by replay: what was not stored did not happen).
            self.kill()
            raise
        finally:
            loop.remove_reader(fd)
        # Some event loops (uvloop) make a watched descriptor non-blocking; recv must wait for the
        # rest of an answer larger than the pipe's buffer (a big plan), not fail half-way.
        os.set_blocking(fd, True)
        try:
            return self._conn.recv()
        except (EOFError, OSError):
            self.kill()
            raise WorkerLost(f"the worker died (exit code {self._proc.exitcode})") from None

    @property
    def lost(self) -> bool:
        """Whether the worker was stopped or died: its run must be rebuilt."""
        return self._conn.closed or not self._proc.is_alive()

    def kill(self) -> None:
        """Stop the worker now (its clingo may be mid-grounding: no polite way)."""
        if self._proc.is_alive():
            self._proc.kill()
        self._proc.join(timeout=5)
        self._conn.close()

    def close(self) -> None:
        """Stop the worker: closing the pipe ends its loop; kill it if it does not go."""
        self._conn.close()
        self._proc.join(timeout=2)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join(timeout=5)
