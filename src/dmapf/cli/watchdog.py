"""The last line of defence of `dmapf solve`'s limits: the command's thread watches the run's.

The session keeps its limits by estimates (:mod:`dmapf.asp.limits`): a grounding is not started
when it might not finish in the time or the memory left. An estimate can still be wrong (clasp's
preprocessing before a solve can be interrupted, a machine loaded more than a minute ago), and a
grounding cannot be interrupted once started. So the run works in a thread of its own, and the
command's thread watches it (clingo releases Python's lock while it grounds and solves):

- when the command's time limit (``--timeout``) has passed by :data:`GRACE` seconds, or the
  process comes within :data:`MEMORY_MARGIN` of its memory limit, the watchdog answers for the
  run with what it knows (:meth:`dmapf.online.OnlineRun.answer_now`: the best valid plan of the
  stage in progress, marked not optimal) and ends the process with the answer's exit code;
- when a stage has run :data:`GRACE` seconds past its own limit (``--stage-timeout``), the stage
  is answered for (:meth:`dmapf.online.OnlineRun.rescue`: its best plan, marked not optimal, is
  executed) and the run goes on in a new thread, on a new solver session, with the next event;
  the old thread ends when its clingo call returns. A stage that knows no plan yet (or a session
  that cannot take up a run, the paper encoding's) ends the run as at the command's limit.
"""

from __future__ import annotations

import queue
import sys
import threading
import time
from collections.abc import Callable
from typing import Protocol

from dmapf.cli.app import exit_now
from dmapf.limits import MIB, resident_memory

# Seconds after a limit at which the watchdog answers if the run has not: the run's own
# deadline is OUTPUT_RESERVE (0.3 s) before the command's limit, so the run has half a second
# past its deadline to answer by itself; the watchdog's own answer (the records printed, the
# files written) takes a tenth of a second on large plans, well within the second the
# promise allows (SPEC section 3). A stage has as long past its own limit.
GRACE = 0.2
# The watchdog answers when the process's resident memory comes within this much of its limit
# (what answering needs: the plan's JSON, the records).
MEMORY_MARGIN = 32 * MIB
# How often it looks at the clock and the memory, in seconds.
POLL = 0.02


class Rescuable(Protocol):
    """What the watchdog asks of a run about its stages (:class:`dmapf.online.OnlineRun`)."""

    def overdue(self, grace: float) -> bool: ...

    def rescue(self, why: str) -> bool | None: ...

    def replay(self) -> None: ...


class Watchdog:
    """Runs the command's work and watches it. ``answer(why)`` prints the answer at a limit and
    returns the exit code; ``limit``: the ``time.monotonic()`` value of the command's time limit
    (None: none); ``memory_limit`` in bytes; ``stages()``: the run whose stages to rescue, once
    it exists (None before)."""

    def __init__(
        self,
        answer: Callable[[str], int],
        limit: float | None,
        memory_limit: int | None,
        stages: Callable[[], Rescuable | None] = lambda: None,
    ) -> None:
        self._answer = answer
        self._limit = limit
        self._memory_limit = memory_limit
        self._stages = stages
        self._ended: queue.Queue[BaseException | None] = queue.Queue()
        self.abandoned = 0  # threads left inside clingo after a rescue

    def run(self, work: Callable[[], None]) -> None:
        """``work`` in a thread, watched until it ends; its exception raised here. At a limit
        the watchdog answers and ends the process (it never returns then)."""
        self._spawn(work)
        while True:
            try:
                failure = self._ended.get(timeout=POLL)
            except queue.Empty:
                self._watch()
                continue
            if failure is not None:
                raise failure
            return

    def _spawn(self, work: Callable[[], None]) -> None:
        def body() -> None:
            from dmapf.online import Abandoned

            try:
                work()
            except Abandoned:
                return  # its stage was answered for: a newer thread goes on with the run
            except BaseException as exc:
                self._ended.put(exc)
                return
            self._ended.put(None)

        threading.Thread(target=body, name="dmapf-run", daemon=True).start()

    def _watch(self) -> None:
        why = self._reason()
        run = self._stages()
        if why is None and run is not None and run.overdue(GRACE):
            why = "the stage's time limit was reached while the solver could not be interrupted"
            rescued = run.rescue(f"{why}; the run goes on with a new solver session")
            if rescued is None:  # the stage answered meanwhile
                return
            if rescued:
                self.abandoned += 1
                self._spawn(run.replay)
                return
        if why is None:
            return
        try:
            code = self._answer(why)
        except BaseException as exc:  # never a traceback: one line, exit 1
            print(f"dmapf: error: the answer at the limit failed: {exc}", file=sys.stderr)
            code = 1
        self.exit(code)

    def exit(self, code: int) -> None:
        """End the process now, whatever the run's threads are doing (inside clingo, they would
        hold up an orderly exit until their call returns)."""
        exit_now(code)

    def _reason(self) -> str | None:
        """Why the watchdog must answer for the whole run now, or None."""
        if self._limit is not None and time.monotonic() >= self._limit + GRACE:
            return "the command's time limit was reached while the solver could not be interrupted"
        limit = self._memory_limit
        if limit is not None and resident_memory() >= limit - MEMORY_MARGIN:
            return (
                f"the process came within {MEMORY_MARGIN // MIB} MiB of its memory limit ({limit // MIB} MiB)"
            )
        return None
