"""What the online loop asks of a solving backend: one long-lived clingo session per online run.

Two backends implement :class:`Session`, one per encoding: ``fast`` (:mod:`dmapf.asp.fast`) and
``paper`` (:mod:`dmapf.asp.paper`, the paper's appendix listing); :func:`dmapf.asp.new_session`
chooses between them (this module imports neither). Both keep one ``clingo.Control`` for the
whole run: the initial MAPF solve and every D-MAPF stage after it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Protocol

from dmapf.methods.spec import MethodSpec
from dmapf.model import Agent, AgentId, Instance, Plan, Vertex
from dmapf.status import Status


@dataclass(frozen=True)
class SessionArgs:
    """What every backend is created with, for one online run: the instance and method, the
    largest makespan to try, the arguments of its clingo control, and ``memory_limit``, the bytes
    the process may use (:mod:`dmapf.asp.limits`)."""

    instance: Instance
    method: MethodSpec
    max_horizon: int
    solver_args: Sequence[str] = ()
    memory_limit: int | None = None


@dataclass(kw_only=True)
class SolveStats:
    """Statistics of one stage (summed over its solve calls); the online loop's stage record
    extends it with the stage's own fields."""

    ground_s: float = 0.0
    solve_s: float = 0.0
    total_s: float = 0.0
    atoms: int = 0
    rules: int = 0
    conflicts: int = 0
    choices: int = 0
    solve_calls: int = 0
    horizons: list[int] = field(default_factory=list)


@dataclass
class StageOutcome:
    """The answer of one stage: the whole plan for every agent present (from time 0 or its start).

    ``status`` is ``ok`` whenever there is a plan, proven optimal or not (docs/semantics.md, section 13);
    ``timeout`` when a limit came before any plan was known.
    """

    status: Status
    plan: Plan | None
    stats: SolveStats
    makespan: int | None = None
    message: str = ""
    # proven: no plan has a smaller makespan (or, with soc/sop, a smaller cost); false for the
    # best plan known when a limit stopped the search
    optimal: bool = False
    lower_bound: int | None = None  # the least makespan the stage can have, as far as proven
    changes_optimal: bool | None = None  # --changes min: the fewest changes are proven (None: not asked)


@dataclass(frozen=True)
class Change:
    """What the monitor saw at time ``time``, with the executed prefix fixed (docs/semantics.md, section 8).

    ``prefix`` holds, for every agent ever present, its executed traversal: times 0..k for agents
    present at k, 0..k-1 for agents leaving at k (the backends read the agents' time-k vertices
    from it); ``tunnels`` the tunnel vertices of every old agent (computed once, when it first
    became old) when the method is ``tunnels``; ``paths`` the remaining path (vertex order from
    its time-k vertex on) of every old agent when the method is ``revise``; ``present`` the agents
    admitted by k that have not left, whether they come from the instance or were observed live.
    """

    time: int
    join: tuple[Agent, ...]
    leave: tuple[AgentId, ...]
    blocked: frozenset[Vertex]
    prefix: Plan
    old_agents: frozenset[AgentId]
    tunnels: dict[AgentId, frozenset[Vertex]] = field(default_factory=dict)
    paths: dict[AgentId, tuple[Vertex, ...]] = field(default_factory=dict)
    present: tuple[Agent, ...] = ()  # every agent admitted by k that has not left (joiners too)
    before: Plan | None = None  # the plan being executed before the change (--changes min)


@dataclass
class Anytime:
    """What the stage in progress knows so far: its best valid plan and its proven lower bound.

    The session updates it as the stage goes on; another thread may read it at any time, even
    while the session is inside clingo (a grounding cannot be interrupted), and answer with it
    (:meth:`dmapf.online.OnlineRun.answer_now`, the watchdog of ``dmapf solve --timeout``)."""

    started: float  # time.perf_counter() when the stage's work began
    stats: SolveStats
    lower_bound: int | None = None
    best: tuple[Plan, int] | None = None  # the plan with the least makespan so far, and that makespan

    def offer(self, plan: Plan, makespan: int) -> None:
        """A valid plan of the stage: kept if no plan known so far has a smaller makespan (one
        assignment, so that a reader never sees a plan with another plan's makespan)."""
        if self.best is None or makespan < self.best[1]:
            self.best = (plan, makespan)

    def bound(self, lower: int) -> None:
        """Every makespan below ``lower`` is proven impossible."""
        self.lower_bound = lower if self.lower_bound is None else max(self.lower_bound, lower)

    def outcome(self, why: str) -> StageOutcome:
        """The stage's answer now, at a limit reached for the reason ``why``."""
        stats = replace(self.stats, horizons=list(self.stats.horizons))
        stats.total_s = time.perf_counter() - self.started
        best, lower = self.best, self.lower_bound
        if best is None:
            return StageOutcome(Status.TIMEOUT, None, stats, message=why, lower_bound=lower)
        plan, makespan = best
        optimal = lower is not None and makespan <= lower
        return StageOutcome(
            Status.OK, plan, stats, makespan=makespan, message=why, optimal=optimal, lower_bound=lower
        )


class Session(Protocol):
    """One online run's solver: created for an instance, a method and a memory limit, then asked
    stage by stage. By its ``deadline`` (a ``time.monotonic()`` value) a stage returns: with the
    best plan it knows (``optimal`` says whether it is proven) or, knowing none, ``timeout``.
    While a stage runs, ``anytime`` says what it knows so far (None before the first stage).
    ``resumes``: a new session of this kind can take up a run at any change (its first call
    :meth:`solve_change`, with no stage solved before on it; :meth:`dmapf.online.OnlineRun.rescue`)."""

    anytime: Anytime | None
    resumes: bool

    def solve_initial(self, deadline: float | None) -> StageOutcome:
        """Solve the MAPF instance (stage 0)."""
        ...

    def solve_change(self, change: Change, deadline: float | None) -> StageOutcome:
        """Solve the D-MAPF problem after ``change``, reusing this session's clingo control."""
        ...
