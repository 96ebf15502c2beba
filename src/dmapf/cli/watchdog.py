"""The last line of defence of `dmapf solve --timeout` and `--memory-limit`: a thread that answers.

The session keeps its limits by estimates (:mod:`dmapf.asp.limits`): a grounding is not started
when it might not finish in the time or the memory left. An estimate can still be wrong (clasp's
preprocessing before a solve can be interrupted, a machine loaded more than a minute ago), and a
grounding cannot be interrupted once started. So the command runs a watchdog beside the run: when
the command's time limit has passed by :data:`GRACE` seconds, or when the process comes within
:data:`MEMORY_MARGIN` of its memory limit, and the command has not answered yet, the watchdog
answers for it with what the run knows (:meth:`dmapf.online.OnlineRun.answer_now`: the best valid
plan of the stage in progress, marked not optimal) and ends the process with the answer's exit
code. clingo releases Python's lock while it grounds and solves, so the watchdog runs meanwhile.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable

from dmapf.limits import MIB, resident_memory

# Seconds after the command's time limit at which the watchdog answers if the run has not: the
# run's own deadline is OUTPUT_RESERVE (0.3 s) before the limit, so the run has half a second
# past its deadline to answer by itself; the watchdog's own answer (the records printed, the
# files written) takes a tenth of a second on large plans, well within the second the
# promise allows (SPEC section 3).
GRACE = 0.2
# The watchdog answers when the process's resident memory comes within this much of its limit
# (what answering needs: the plan's JSON, the records).
MEMORY_MARGIN = 32 * MIB
# How often it looks at the clock and the memory, in seconds.
POLL = 0.02


class Watchdog:
    """Answers with ``answer(why)`` (which prints the answer and returns the exit code) unless
    the command claims the answer first (:meth:`claim`); ``limit``: the ``time.monotonic()``
    value of the command's time limit (None: none); ``memory_limit`` in bytes."""

    def __init__(self, answer: Callable[[str], int], limit: float | None, memory_limit: int | None) -> None:
        self._answer = answer
        self._limit = limit
        self._memory_limit = memory_limit
        self._answering = threading.Lock()
        self._thread = threading.Thread(target=self._watch, name="dmapf-watchdog", daemon=True)

    def start(self) -> Watchdog:
        self._thread.start()
        return self

    def claim(self) -> None:
        """The command answers by itself: the watchdog stands down. If the watchdog is answering
        already, this blocks until it has ended the process."""
        self._answering.acquire()

    def _watch(self) -> None:
        while True:
            why = self._reason()
            if why is not None:
                break
            time.sleep(POLL)
        if not self._answering.acquire(blocking=False):
            return  # the command is answering by itself
        try:
            code = self._answer(why)
        except BaseException as exc:  # never a traceback: one line, exit 1
            print(f"dmapf: error: the answer at the limit failed: {exc}", file=sys.stderr)
            code = 1
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)

    def _reason(self) -> str | None:
        """Why the watchdog must answer now, or None."""
        if self._limit is not None and time.monotonic() >= self._limit + GRACE:
            return "the command's time limit was reached while the solver could not be interrupted"
        limit = self._memory_limit
        if limit is not None and resident_memory() >= limit - MEMORY_MARGIN:
            return (
                f"the process came within {MEMORY_MARGIN // MIB} MiB of its memory limit ({limit // MIB} MiB)"
            )
        return None
