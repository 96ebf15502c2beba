"""The online framework (paper section 4 and its architecture figure): solve, execute, monitor, re-solve.

``Solve MAPF`` computes the initial plan; ``Execute`` runs it step by step; the monitor sees the
events of the instance at their times; at an event at time k the executed prefix is fixed (times
0..k of the agents present at k, 0..k-1 of agents leaving at k) and ``Solve D-MAPF`` computes a
new plan with the chosen method, on the same solver session (one clingo control); execution goes on.

:class:`OnlineRun` is the live API a fleet controller drives (start, observe events as they
happen, read the current plan); :func:`run` replays an instance file's events through it.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, ParamSpec

from dmapf import __version__
from dmapf.asp import Encoding, new_session
from dmapf.asp.session import Change, Session, SessionArgs, SolveStats, StageOutcome
from dmapf.costs import Costs, plan_costs
from dmapf.errors import BadInput
from dmapf.limits import MIB, default_memory_limit_mib
from dmapf.methods import old_agent_restrictions
from dmapf.methods.spec import MethodSpec
from dmapf.metrics import Quality, quality
from dmapf.model import (
    Agent,
    AgentId,
    AtGoal,
    AtStart,
    Event,
    Instance,
    Plan,
    Traversal,
    Vertex,
    fmt_vertex,
)
from dmapf.status import Status

DEFAULT_MAX_HORIZON = 256

log = logging.getLogger(__name__)

P = ParamSpec("P")


class Abandoned(Exception):
    """Raised in the thread whose stage another thread answered for (:meth:`OnlineRun.rescue`):
    its session was replaced, its answer comes too late; the thread is to end quietly."""


@dataclass(kw_only=True)
class StageRecord(SolveStats):
    """One stage's record, those of ``dmapf solve --stats`` (docs/semantics.md, section 11): the
    stage's own fields below, then its solver statistics (:class:`SolveStats`, summed over its
    solve calls). Experiment records (:mod:`dmapf.experiments.records`) store it as it is."""

    stage: int
    time: int
    method: str = ""  # the --method of the run: replan, revise or tunnels
    label: str = ""  # the paper's column name: MAPF (stage 0), Replan, R&A, TG_W2, TC_W0, ...
    status: Status
    makespan: int | None = None
    optimal: bool = False  # its plan proven optimal (false: the best plan known at a limit)
    lower_bound: int | None = None  # the least makespan the stage can have, as far as proven
    soc: int | None = None
    sop: int | None = None
    plan_changes: int | None = None
    path_changes: int | None = None
    diverted: dict[str, dict[str, int]] = field(default_factory=dict)
    agents: int = 0
    new_agents: int = 0
    message: str = ""
    changes_optimal: bool | None = None  # --changes min: the fewest changes proven (None: any)

    def as_dict(self) -> dict[str, Any]:
        """Every field, the stage's own first, then the solver's statistics; seconds (the only
        floats) rounded to 0.1 ms."""
        stats = [f.name for f in fields(SolveStats)]
        names = [f.name for f in fields(self) if f.name not in stats] + stats
        return {n: round(v, 4) if isinstance(v := getattr(self, n), float) else v for n in names}


@dataclass
class RunResult:
    """The answer of an online run: the executed trajectory when every stage succeeded."""

    status: Status
    plan: Plan | None
    stages: list[StageRecord]
    stage_plans: list[Plan]
    costs: Costs | None
    message: str = ""
    version: str = __version__


class OnlineRun:
    """One online execution on one solver session.

    >>> run = OnlineRun(instance)            # doctest: +SKIP
    >>> run.start()                           # the initial MAPF plan (stage 0)
    >>> run.advance(3)                        # execute up to time 3: where everyone is
    >>> run.observe(event)                    # an event seen at event.time: fix the prefix, re-solve
    >>> run.plan                              # the plan being executed
    """

    def __init__(
        self,
        instance: Instance,
        *,
        method: MethodSpec = MethodSpec(),
        encoding: Encoding | str = Encoding.FAST,
        timeout: float | None = None,
        stage_timeout: float | None = None,
        memory_limit_mib: int | None = None,
        max_horizon: int | None = None,
        widths: tuple[int, ...] = (0, 2, 5),
        solver_args: Sequence[str] = (),
    ) -> None:
        """``timeout``: seconds for the whole run from now; ``stage_timeout``: seconds for each
        stage; ``memory_limit_mib``: what the process may use (default: half of the machine's
        memory). At a limit a stage answers with the best plan it knows (docs/semantics.md, section 13)."""
        self.instance = instance
        self.method = method
        self.widths = widths
        self.deadline = None if timeout is None else time.monotonic() + timeout
        self.stage_timeout = stage_timeout
        mib = default_memory_limit_mib() if memory_limit_mib is None else memory_limit_mib
        horizon = max_horizon if max_horizon is not None else _default_cap(instance)
        self._encoding = Encoding.parse(encoding)
        self._args = SessionArgs(instance, method, horizon, solver_args, mib * MIB)
        self.session: Session = new_session(self._encoding, self._args)
        self.plan: Plan | None = None
        self.stages: list[StageRecord] = []
        self.stage_plans: list[Plan] = []
        self.status = Status.OK
        self.message = ""
        self.time = 0
        self._tunnels: dict[AgentId, frozenset[Vertex]] = {}
        self._blocked = instance.grid.obstacles
        self._agents: dict[AgentId, Agent] = {a.id: a for a in instance.agents}
        self._joined: set[AgentId] = set(self._agents)
        self._left: set[AgentId] = set()
        self._stay = instance.settings.at_goal is AtGoal.STAY
        # answer_now: the lock that keeps the run's state whole for another thread, the stage in
        # progress (what _record needs of it), and how many of the instance's events were taken
        # (replay: observed, or being solved)
        self._lock = threading.Lock()
        self._pending: tuple[int, Plan | None, frozenset[AgentId], int, int] | None = None
        self._observed = 0
        self._stage_limit: float | None = None  # the stage in progress's own deadline (rescue)

    # ---- the live API ---------------------------------------------------------------------------

    def start(self, deadline: float | None = None) -> StageRecord:
        """Solve MAPF (stage 0) and start executing at time 0; answer by ``deadline`` (a
        ``time.monotonic()`` value) as well as by the run's limits."""
        stage_deadline = self._stage_deadline(deadline)
        with self._lock:
            session = self.session
            session.anytime = None  # (the session sets its own when its stage begins)
            self._pending = (0, None, frozenset(), len(self.instance.agents), 0)
            self._stage_limit = stage_deadline
        outcome = session.solve_initial(stage_deadline)
        return self._record(outcome, session)

    def advance(self, t: int) -> dict[AgentId, Vertex]:
        """Execute the plan up to time ``t``; the positions of the agents present then.

        Time only moves forward: a later event must come at ``t`` or after.
        """
        if t < self.time:
            raise BadInput(f"time only moves forward: {t} is before the current time {self.time}")
        self.time = t
        if self.plan is None:
            return {}
        return {r.agent: v for r in self.plan if (v := self.position(r.agent, t)) is not None}

    def position(self, agent: AgentId, t: int) -> Vertex | None:
        """Where the plan being executed puts ``agent`` at ``t`` (None: absent)."""
        if self.plan is None:
            return None
        return self.plan.position(agent, t, stay=self._stay)

    def observe(self, event: Event, index: int | None = None, deadline: float | None = None) -> StageRecord:
        """The monitor saw ``event`` at ``event.time``: fix the executed prefix and solve D-MAPF,
        answering by ``deadline`` (a ``time.monotonic()`` value) as well as by the run's limits."""
        stage_deadline = self._stage_deadline(deadline)
        with self._lock:  # the state changes of the event, whole or not at all for answer_now
            change = self._change(event, index)
            session = self.session
            self._stage_limit = stage_deadline
        outcome = session.solve_change(change, stage_deadline)
        return self._record(outcome, session)

    def _change(self, event: Event, index: int | None) -> Change:
        """The event's effects on the run's state, and the change the session solves; the stage
        in progress from then on (``_pending``)."""
        if self.plan is None or self.status is not Status.OK:
            raise BadInput("no plan is being executed: the previous stage did not succeed")
        k = event.time
        if k < self.time:
            raise BadInput(f"event times must be increasing: {k} is before time {self.time}")
        where = f"events[{index}]" if index is not None else f"event at time {k}"
        self._refuse_unhonourable(event, where)
        prefix = self._prefix(k, frozenset(event.leave))
        before = self.plan
        self._blocked = (self._blocked - set(event.remove_obstacles)) | set(event.add_obstacles)
        self._left |= set(event.leave)
        self._joined |= {a.id for a in event.join}
        self._agents.update({a.id: replace(a, join=k) for a in event.join})
        present = tuple(a for i, a in self._agents.items() if i not in self._left)
        old = frozenset(
            a for a in before.by_agent if a not in self._left and (before[a].end_time >= k or self._stay)
        )
        tunnels, paths = old_agent_restrictions(
            self.method, self.instance.grid, self._blocked, before, old, k, self._tunnels, self._stay
        )
        self.session.anytime = None
        self._pending = (k, before, old, len(old) + len(event.join), len(event.join))
        if index is not None:  # the instance's events up to this one are taken
            self._observed = index + 1
        return Change(
            k, event.join, event.leave, self._blocked, prefix, old, tunnels, paths, present, before=before
        )

    def _stage_deadline(self, deadline: float | None) -> float | None:
        """The earliest of ``deadline``, the run's and the stage's (counted from now)."""
        limits = [d for d in (deadline, self.deadline) if d is not None]
        if self.stage_timeout is not None:
            limits.append(time.monotonic() + self.stage_timeout)
        return min(limits, default=None)

    def replay(self, on_stage: Callable[[StageRecord], None] | None = None) -> None:
        """The batch run's monitor: observe the instance's events in order while the plan holds,
        passing each stage's record to ``on_stage``. A refused event raises BadInput. After a
        :meth:`rescue`, replay again goes on from the event after the rescued stage's."""
        events = self.instance.events
        for n in range(self._observed, len(events)):
            if self.status is not Status.OK:
                break
            rec = self.observe(events[n], n)
            if on_stage is not None:
                on_stage(rec)

    def overdue(self, grace: float) -> bool:
        """Whether the stage in progress has run ``grace`` seconds past its own deadline (that of
        :meth:`start` or :meth:`observe`: the stage's limit, the run's, or the caller's)."""
        limit = self._stage_limit
        return self._pending is not None and limit is not None and time.monotonic() >= limit + grace

    def rescue(self, why: str) -> bool | None:
        """The stage in progress answered for from another thread, while its session may be
        inside clingo past the stage's deadline (a grounding cannot be interrupted): its best
        plan (:class:`dmapf.asp.session.Anytime`, marked not optimal unless proven) is recorded
        and executed, and the run goes on with a new session of the same encoding, on which
        :meth:`replay` continues with the next event. The thread of the old session ends with
        :class:`Abandoned` when its clingo call returns (its deadline has passed by then, so it
        winds down at once). True: rescued; None: no stage is in progress (it has just
        answered); False: the run cannot go on (the stage knows no plan yet, or the encoding
        cannot take up a run at a change, the paper's): the caller answers with :meth:`answer_now`."""
        with self._lock:
            if self._pending is None:
                return None
            anytime = self.session.anytime
            if anytime is None or anytime.best is None or not self.session.resumes:
                return False
            outcome = anytime.outcome(why)  # the stage's time is what it took until now
            self.session = new_session(self._encoding, self._args)
            self._record_locked(outcome)
        return True

    def answer_now(self, why: str) -> RunResult:
        """The run's answer at once, from another thread, while this one may still be working
        (inside a clingo grounding, which cannot be interrupted): the stage in progress answers
        with the best plan its session knows (:class:`dmapf.asp.session.Anytime`, marked not
        optimal unless its makespan is the proven bound), and an event of the instance not yet
        observed gets a ``timeout`` record, as at an expired deadline. The run is over then:
        the lock is kept, so that the working thread blocks before it changes anything else (the
        caller exits the process: the watchdog of ``dmapf solve --timeout``, dmapf.cli.watchdog)."""
        self._lock.acquire()
        if self._pending is not None:
            anytime = self.session.anytime
            if anytime is None:  # the stage's session work has not begun
                lower = self._pending[0]
                self._record_locked(
                    StageOutcome(Status.TIMEOUT, None, SolveStats(), message=why, lower_bound=lower)
                )
            else:
                self._record_locked(anytime.outcome(why))
        events = self.instance.events
        if self.status is Status.OK and self.plan is not None and self._observed < len(events):
            k = events[self._observed].time
            self.stages.append(
                StageRecord(
                    stage=len(self.stages),
                    time=k,
                    method=self.method.name.value,
                    label=self.method.label(),
                    status=Status.TIMEOUT,
                    message=why,
                    lower_bound=k,
                )
            )
            self.status, self.message = Status.TIMEOUT, f"stage {len(self.stages) - 1} at time {k}: {why}"
        return self.result()

    def result(self) -> RunResult:
        costs = None
        if self.plan is not None and self.status is Status.OK:
            costs = plan_costs(self.plan, self._goals(), self._left)
        return RunResult(
            self.status,
            self.plan if self.status is Status.OK else None,
            self.stages,
            self.stage_plans,
            costs,
            self.message,
        )

    # ---- execution and monitoring -----------------------------------------------------------------

    def _goals(self) -> dict[AgentId, Vertex]:
        return {a.id: a.goal for a in self._agents.values()}

    def _prefix(self, k: int, leaving: frozenset[AgentId]) -> Plan:
        """The executed prefix at a change at ``k`` (docs/semantics.md, section 8)."""
        assert self.plan is not None
        out: list[Traversal] = []
        for r in self.plan:
            last = k - 1 if r.agent in leaving else k
            if r.start_time > last:
                continue  # still waiting outside
            if r.end_time >= last:
                out.append(r.truncated(last))
            elif self._stay and r.agent not in self._left:
                out.append(Traversal(r.agent, r.start_time, r.path + (r.path[-1],) * (last - r.end_time)))
            else:
                out.append(r)  # vanished at its goal, or left earlier
        return Plan.of(out)

    def _refuse_unhonourable(self, event: Event, where: str) -> None:
        """docs/semantics.md, section 9: events that cannot be honoured, given the plan being executed."""
        k = event.time
        occupied: dict[Vertex, AgentId] = {}
        assert self.plan is not None
        for r in self.plan:
            if r.agent in event.leave:
                continue
            v = self.plan.position(r.agent, k, stay=self._stay and r.agent not in self._left)
            if v is not None:
                occupied[v] = r.agent
        for j, v in enumerate(event.add_obstacles):
            if v in occupied:
                raise BadInput(
                    f"cannot add an obstacle on {fmt_vertex(v)} at time {k}: agent {occupied[v]} is there",
                    place=f"{where}.add_obstacles[{j}]",
                )
        if self.instance.settings.at_start is AtStart.APPEAR:
            blocked = (self._blocked - set(event.remove_obstacles)) | set(event.add_obstacles)
            for j, a in enumerate(event.join):
                if a.start in occupied:
                    raise BadInput(
                        f"agent {a.id} cannot appear on {fmt_vertex(a.start)} at time {k}: "
                        f"agent {occupied[a.start]} is there",
                        place=f"{where}.join[{j}].start",
                    )
                if a.start in blocked:
                    raise BadInput(
                        f"agent {a.id} cannot appear on {fmt_vertex(a.start)} at time {k}: it is blocked",
                        place=f"{where}.join[{j}].start",
                    )
        for j, a in enumerate(event.join):
            if a.id in self._joined:
                raise BadInput(f"agent id {a.id} is already used", place=f"{where}.join[{j}].id")
        for j, i in enumerate(event.leave):
            if i not in self._joined or i in self._left:
                raise BadInput(f"agent {i} cannot leave: it is not present", place=f"{where}.leave[{j}]")
            gone = self.plan.by_agent.get(i)
            if not self._stay and gone is not None and gone.end_time < k - 1:
                raise BadInput(
                    f"agent {i} cannot leave at time {k}: "
                    f"it reached its goal at time {gone.end_time} and vanished",
                    place=f"{where}.leave[{j}]",
                )

    def _record(self, outcome: StageOutcome, session: Session) -> StageRecord:
        """The stage in progress answered ``outcome`` on ``session``: record it, and execute its
        plan; Abandoned if the stage was answered for already (:meth:`rescue`)."""
        with self._lock:
            if session is not self.session:
                raise Abandoned
            return self._record_locked(outcome)

    def _record_locked(self, outcome: StageOutcome) -> StageRecord:
        assert self._pending is not None
        k, before, old, n_agents, n_new = self._pending
        self._pending = None
        self._stage_limit = None
        self.time = k
        rec = StageRecord(
            **asdict(outcome.stats),
            stage=len(self.stages),
            time=k,
            method=self.method.name.value,
            label=self.method.label() if self.stages else "MAPF",
            status=outcome.status,
            agents=n_agents,
            new_agents=n_new,
            message=outcome.message,
            optimal=outcome.optimal,
            lower_bound=outcome.lower_bound,
            changes_optimal=outcome.changes_optimal,
        )
        self.stages.append(rec)
        if outcome.status is not Status.OK or outcome.plan is None:
            self.status = outcome.status
            self.message = outcome.message or f"stage {rec.stage} at time {k}: {outcome.status.value}"
            return rec
        costs = plan_costs(outcome.plan, self._goals(), self._left)
        rec.makespan, rec.soc, rec.sop = costs.makespan, costs.soc, costs.sop
        if not outcome.optimal:  # docs/semantics.md, section 13: one line on stderr (through the log)
            log.warning(
                "stage %d at time %d: the plan (makespan %d) is not proven optimal, lower bound %s: %s",
                rec.stage,
                k,
                costs.makespan,
                outcome.lower_bound,
                outcome.message or "a limit was reached",
            )
        if before is not None:
            # divergence is measured with the run's tunnel metric, as its tunnels were built
            q: Quality = quality(
                self.instance.grid, before, outcome.plan, old, self._stay, self.widths, self.method.metric
            )
            rec.plan_changes, rec.path_changes = q.plan_changes, q.path_changes
            rec.diverted = q.diverted_json()
        self.plan = outcome.plan
        self.stage_plans.append(outcome.plan)
        return rec


def _default_cap(instance: Instance) -> int:
    """A horizon cap generous enough never to cut an optimal plan short in practice: after the
    last event, four crossings of the grid, and one more step per agent (each may have to wait
    for every other once)."""
    g = instance.grid
    last_event = max((e.time for e in instance.events), default=0)
    agents = len(instance.all_agents())
    return max(DEFAULT_MAX_HORIZON, last_event + 4 * (g.width + g.height) + agents)


def _replayed(online: Callable[P, OnlineRun]) -> Callable[P, RunResult]:
    """A function taking the arguments of ``online`` (:class:`OnlineRun`) and answering the run
    started and replayed to its end: one signature for the live API and the batch run."""

    def run(*args: P.args, **kwargs: P.kwargs) -> RunResult:
        """Run the online framework over an instance and its events; the executed trajectory.
        The arguments (the instance, the method, the encoding, the limits) are those of
        :class:`OnlineRun`."""
        runner = online(*args, **kwargs)
        runner.start()
        runner.replay()
        return runner.result()

    run.__qualname__ = run.__name__
    return run


run = _replayed(OnlineRun)
