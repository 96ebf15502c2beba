"""The ``paper`` backend: the appendix listing of the paper, driven as its sections 4 and 6 describe.

One ``clingo.Control`` serves the whole online run. The encodings are the ``.lp`` files in
``asp/encodings/paper/`` (see the comments there for the few deviations from the listing).

Solve MAPF (section 4): ground ``base`` and ``check(0)``, assign ``query(0)``, solve; while there
is no plan, increase ``t``, release ``query(t-1)``, ground ``step(t)`` and ``check(t)``, assign
``query(t)`` and solve again, up to the horizon cap.

Solve D-MAPF at a change at time ``k`` (sections 4 and 6), with ``m`` the current makespan: the
executed prefix is fixed by assumptions (every ``plan`` atom of times ``0..k`` of the prefix set
true); one ``newAgent(a,i,g,k)`` part is grounded per joining agent; the method adds its part:

- Replan-All: nothing more;
- Revise-and-Augment: ``old_agent``, ``path`` and ``path_pair_count`` facts for the agents that
  have just become old, then ``path_constraints(m,k)`` with ``path_query(m,k)`` assigned, released
  and grounded again for every larger makespan tried;
- tunnels, TG: every ``tunnel(A,X)`` external starts true; the ones outside the tunnel of each
  agent that has just become old are released;
- tunnels, TC: ``forbidden(A,X)`` facts for each agent that has just become old, and its
  ``forbidden_locations(A)`` part (``forbidden_step(t)`` covers each later time step).

Then the program is solved at ``m`` and, while there is no plan, the makespan grows as in Solve
MAPF. The paper's definition covers joins, agents staying at their goals, appearing at their
starts, and the makespan objective; anything else is refused with :class:`~dmapf.errors.BadInput`.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Iterable, Iterator
from itertools import pairwise

from clingo import Function, Number, Symbol, Tuple_

import dmapf.asp.control as ctl
from dmapf.asp.limits import Budget
from dmapf.asp.session import Anytime, Change, SessionArgs, SolveStats, StageOutcome
from dmapf.errors import BadInput, SolverError
from dmapf.limits import resident_memory
from dmapf.methods.spec import Changes, MethodName, TunnelImpl
from dmapf.model import Agent, AgentId, AtGoal, AtStart, Instance, Objective, Plan, Traversal, Vertex
from dmapf.status import Status

ENCODING_FILES = ("mapf.lp", "new_agent.lp", "path_constraints.lp", "forbidden_locations.lp")
TG_FILE = "tunnels_generate.lp"
_PACKAGE = "dmapf.asp.encodings"
_FOLDER = "paper"


def unsupported(feature: str) -> BadInput:
    return BadInput(f"the paper encoding does not support {feature}; use --encoding fast")


def check_supported(instance: Instance) -> None:
    """Raise :class:`BadInput` if ``instance`` needs more than the paper's definition has."""
    s = instance.settings
    if s.at_goal is not AtGoal.STAY:
        raise unsupported(f"at_goal: {s.at_goal.value}")
    if s.at_start is not AtStart.APPEAR:
        raise unsupported(f"at_start: {s.at_start.value}")
    if s.following_conflicts:
        raise unsupported("following conflicts")
    if s.objective is not Objective.MAKESPAN:
        raise unsupported(f"the objective {s.objective.value}")
    if s.bound is not None:
        raise unsupported("a bound on the cost")
    for event in instance.events:
        if event.leave:
            raise unsupported(f"leaving agents ({event.describe()})")
        if event.add_obstacles or event.remove_obstacles:
            raise unsupported(f"obstacle changes ({event.describe()})")


def vertex_symbol(v: Vertex) -> Symbol:
    return Tuple_([Number(v[0]), Number(v[1])])


def _vertex_of(symbol: Symbol) -> Vertex:
    x, y = symbol.arguments
    return (x.number, y.number)


def _plan_atom(agent: AgentId, t: int, v: Vertex) -> Symbol:
    return Function("plan", [Number(agent), Number(t), vertex_symbol(v)])


class PaperSession:
    """The paper's multi-shot programs behind the :class:`~dmapf.asp.session.Session` protocol."""

    def __init__(self, args: SessionArgs) -> None:
        """The listing grows the horizon one time step at a time; a step is not grounded when one
        like the last could overrun the stage's deadline or ``args.memory_limit`` (the stage then
        times out, with no plan)."""
        instance, method = args.instance, args.method
        check_supported(instance)
        if method.changes is Changes.MIN:
            raise BadInput("--changes min needs the fast encoding: the paper's encoding has no such part")
        self._budget = Budget(args.memory_limit)
        self._last_step: tuple[float, int] | None = None  # seconds and bytes of the last step(t)
        self._instance = instance
        self._method = method
        self._max_horizon = args.max_horizon
        tunnels = method.name is MethodName.TUNNELS
        self._tg = tunnels and method.tunnels is TunnelImpl.TG
        self._tc = tunnels and method.tunnels is TunnelImpl.TC
        self._revise = method.name is MethodName.REVISE
        self._vertices = instance.grid.free_cells()
        self._control = ctl.new_control(args.solver_args)
        files = [*ENCODING_FILES, *([TG_FILE] if self._tg else [])]
        ctl.load_encodings(self._control, _PACKAGE, [f"{_FOLDER}/{name}" for name in files])
        self._t = 0  # the largest time step grounded (the makespan tried last)
        self._start: dict[AgentId, int] = {}  # every agent in the program, with its start time
        self._plan: Plan | None = None  # the last plan found
        self._restricted: set[AgentId] = set()  # old agents whose path or tunnel is in place
        self._path_query: Symbol | None = None  # the path_query(t,k) assigned, if any
        self._assumptions: list[tuple[Symbol, bool]] = []
        self._last_change: int | None = None  # k of the last change, the k of path_constraints(t,k)
        self._initial_done = False
        self.anytime: Anytime | None = None  # the stage in progress (the Session protocol)
        # the paper's program grows with every stage (time steps, agents, tunnels): a new session
        # cannot take up a run at a change (the Session protocol)
        self.resumes = False

    # --- Session -------------------------------------------------------------------------------

    def solve_initial(self, deadline: float | None) -> StageOutcome:
        if self._initial_done:
            raise SolverError("solve_initial was already called for this session")
        self._initial_done = True
        started = time.perf_counter()
        stats = SolveStats()
        self.anytime = Anytime(started, stats, lower_bound=0)
        ctl.add_facts(self._control, self._instance_facts())
        self._start = {a.id: 0 for a in self._instance.agents}
        ctl.ground(self._control, [("base", []), ("check", [Number(0)])], stats)
        self._control.assign_external(Function("query", [Number(0)]), True)
        return self._search(deadline, stats, started)

    def solve_change(self, change: Change, deadline: float | None) -> StageOutcome:
        started = time.perf_counter()
        stats = SolveStats()
        self.anytime = Anytime(started, stats, lower_bound=change.time)
        self._check_change(change)
        k = change.time
        if self._path_query is not None:  # the previous stage's path constraints (k is new)
            self._control.release_external(self._path_query)
            self._path_query = None
        # The paper's changes happen while the plan runs (k <= m); a change after the horizon
        # first needs the time steps up to k, for the prefix atoms and newAgent's time(T).
        while self._t < k:
            if ctl.expired(deadline):
                return self._timeout(stats, started)
            self._grow(stats)

        fresh = sorted(set(change.old_agents) - self._restricted)
        parts: list[ctl.Part] = [
            ("newAgent", [Number(a.id), vertex_symbol(a.start), vertex_symbol(a.goal), Number(k)])
            for a in change.join
        ]
        if self._revise:
            ctl.add_facts(self._control, self._path_facts(fresh))
        elif self._tg:
            for a in fresh:
                for v in self._outside_tunnel(a, change):
                    self._control.release_external(Function("tunnel", [Number(a), vertex_symbol(v)]))
        elif self._tc:
            ctl.add_facts(
                self._control,
                (
                    Function("forbidden", [Number(a), vertex_symbol(v)])
                    for a in fresh
                    for v in self._outside_tunnel(a, change)
                ),
            )
            parts += [("forbidden_locations", [Number(a)]) for a in fresh]
        if self._revise or self._tg or self._tc:
            self._restricted.update(fresh)
        if parts:
            ctl.ground(self._control, parts, stats)
        self._start.update({a.id: k for a in change.join})
        self._last_change = k
        if self._revise:
            self._ground_path_constraints(stats)
        self._assumptions = [
            (_plan_atom(r.agent, t, v), True)
            for r in change.prefix
            for t, v in enumerate(r.path, start=r.start_time)
            if t <= k
        ]
        return self._search(deadline, stats, started)

    # --- the solving procedure -----------------------------------------------------------------

    def _search(self, deadline: float | None, stats: SolveStats, started: float) -> StageOutcome:
        """Solve at the current makespan; while unsatisfiable, grow it by one step and solve again."""
        while True:
            stats.horizons.append(self._t)
            status, symbols = ctl.solve(self._control, deadline, stats, self._assumptions)
            if status is Status.OK:
                self._plan = self._decode(symbols)
                if self.anytime is not None:
                    self.anytime.offer(self._plan, self._t)
                stats.total_s = time.perf_counter() - started
                t = self._t
                return StageOutcome(Status.OK, self._plan, stats, makespan=t, optimal=True, lower_bound=t)
            if status is Status.TIMEOUT or ctl.expired(deadline):
                return self._timeout(stats, started)
            if self.anytime is not None and status is Status.UNSAT:
                self.anytime.bound(self._t + 1)
            if self._t >= self._max_horizon:
                stats.total_s = time.perf_counter() - started
                return StageOutcome(
                    Status.UNSAT, None, stats, message=f"no plan with a makespan up to {self._max_horizon}"
                )
            if self._last_step is not None and (why := self._budget.refusal_like(*self._last_step, deadline)):
                return self._timeout(stats, started, f"at makespan {self._t + 1}: {why}", self._t + 1)
            self._grow(stats)

    def _grow(self, stats: SolveStats) -> None:
        """Step 2 of Solve MAPF: t += 1, release query(t-1), ground step(t) and check(t), assign query(t)."""
        self._t += 1
        t = Number(self._t)
        memory_before, ground_before = resident_memory(), stats.ground_s
        self._control.release_external(Function("query", [Number(self._t - 1)]))
        parts: list[ctl.Part] = [("step", [t]), ("check", [t])]
        if self._tc:
            parts.append(("forbidden_step", [t]))
        ctl.ground(self._control, parts, stats)
        self._control.assign_external(Function("query", [t]), True)
        if self._path_query is not None:
            self._control.release_external(self._path_query)
            self._ground_path_constraints(stats)
        self._last_step = (stats.ground_s - ground_before, resident_memory() - memory_before)

    def _ground_path_constraints(self, stats: SolveStats) -> None:
        if self._last_change is None:
            raise SolverError("path constraints need a change")
        params = [Number(self._t), Number(self._last_change)]
        ctl.ground(self._control, [("path_constraints", params)], stats)
        self._path_query = Function("path_query", params)
        self._control.assign_external(self._path_query, True)

    def _timeout(
        self, stats: SolveStats, started: float, why: str = "the deadline passed", lower: int | None = None
    ) -> StageOutcome:
        """No plan by a limit; ``lower``: the least makespan not proven to have none (default: the
        one being tried)."""
        stats.total_s = time.perf_counter() - started
        lower = self._t if lower is None else lower
        return StageOutcome(Status.TIMEOUT, None, stats, message=why, lower_bound=lower)

    # --- facts and answers ---------------------------------------------------------------------

    def _instance_facts(self) -> Iterator[Symbol]:
        """vertex/1, edge/2 (both directions), agent/1, init/2, goal/2; blocked cells have no vertex."""
        free = set(self._vertices)
        grid = self._instance.grid
        for v in self._vertices:
            yield Function("vertex", [vertex_symbol(v)])
            for u in grid.neighbours(v):
                if u in free:
                    yield Function("edge", [vertex_symbol(v), vertex_symbol(u)])
        for a in self._instance.agents:
            yield from _agent_facts(a)

    def _path_facts(self, agents: Iterable[AgentId]) -> Iterator[Symbol]:
        """old_agent/1, path/3 and path_pair_count/4 of each agent, from its whole current path."""
        if self._plan is None:
            raise SolverError("no plan to revise")
        for a in agents:
            path = self._plan[a].vertices()
            yield Function("old_agent", [Number(a)])
            for i, v in enumerate(path):
                yield Function("path", [Number(a), vertex_symbol(v), Number(i)])
            for (u, v), count in Counter(pairwise(path)).items():
                yield Function(
                    "path_pair_count", [Number(a), vertex_symbol(u), vertex_symbol(v), Number(count)]
                )

    def _outside_tunnel(self, agent: AgentId, change: Change) -> list[Vertex]:
        """The free vertices outside ``agent``'s tunnel.

        The tunnel is around the agent's whole path, so it holds the executed prefix; the prefix's
        vertices are kept in any case, since the assumptions put the agent there.
        """
        tunnel = change.tunnels.get(agent)
        if tunnel is None:
            raise SolverError(f"no tunnel was given for the old agent {agent}")
        inside = set(tunnel)
        if agent in change.prefix:
            inside.update(change.prefix[agent].path)
        return [v for v in self._vertices if v not in inside]

    def _decode(self, symbols: Iterable[Symbol]) -> Plan:
        at: dict[AgentId, dict[int, Vertex]] = {a: {} for a in self._start}
        for s in symbols:
            if s.name == "plan" and len(s.arguments) == 3:
                agent, t, v = s.arguments
                if agent.number in at:
                    at[agent.number][t.number] = _vertex_of(v)
        traversals = []
        for a, start in self._start.items():
            times = range(start, self._t + 1)
            if any(t not in at[a] for t in times):
                raise SolverError(f"the model has no complete plan for agent {a}")
            traversals.append(Traversal(a, start, tuple(at[a][t] for t in times)))
        return Plan.of(traversals)

    def _check_change(self, change: Change) -> None:
        if self._plan is None:
            raise SolverError("solve_change needs a plan: solve_initial found none")
        if change.leave:
            raise unsupported(f"leaving agents (the change at time {change.time})")
        if change.blocked != self._instance.grid.obstacles:
            raise unsupported(f"obstacle changes (the change at time {change.time})")
        for a in change.join:
            if a.id in self._start:
                raise SolverError(f"agent {a.id} joins twice")
        if self._last_change is not None and change.time <= self._last_change:
            raise SolverError("changes must come in increasing time order")


def _agent_facts(a: Agent) -> Iterator[Symbol]:
    yield Function("agent", [Number(a.id)])
    yield Function("init", [Number(a.id), vertex_symbol(a.start)])
    yield Function("goal", [Number(a.id), vertex_symbol(a.goal)])
