"""The fast session: one clingo control for a whole online run, stage by stage, attempt by attempt."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import clingo

import dmapf.asp.control as ctlx
import dmapf.asp.fast.attempts as policy
import dmapf.asp.fast.changes as changes
import dmapf.asp.fast.facts as facts
import dmapf.asp.fast.program as program
from dmapf.asp.fast import entries, subsets
from dmapf.asp.fast.attempts import Attempt, Hint, HorizonSearch
from dmapf.asp.fast.graphs import Graphs, Stage, StageAgent, home_since, lower_bound, pinned, walled_in
from dmapf.asp.fast.ladder import LADDER_SPAN, Ladder, cut, enough_undecided, worth_a_window
from dmapf.asp.fast.models import decode, hint_positions, merge, node_positions
from dmapf.asp.limits import Budget
from dmapf.asp.session import Anytime, Change, SessionArgs, SolveStats, StageOutcome
from dmapf.errors import SolverError
from dmapf.limits import MIB, resident_memory
from dmapf.methods.spec import Changes, MethodName
from dmapf.model import Agent, AgentId, AtGoal, AtStart, Objective, Plan, Vertex
from dmapf.search import departures
from dmapf.search.prioritized import Node
from dmapf.status import Status

log = logging.getLogger(__name__)

# an agent's graph in a stage is built from: the agent, its position (None: outside), its tunnel
# and its remaining path (methods that confine it), since when it has been on its goal
Place = tuple[Agent, Vertex | None, frozenset[Vertex] | None, tuple[Vertex, ...] | None, int | None]


class FastSession:
    """A :class:`dmapf.asp.session.Session` on the fast encoding."""

    def __init__(self, args: SessionArgs) -> None:
        """An attempt that would exceed ``args.memory_limit`` is not started (neither is one that
        would overrun a stage's deadline)."""
        self.instance = args.instance
        self.budget = Budget(args.memory_limit)
        self.method = args.method
        self.max_horizon = args.max_horizon
        self.settings = args.instance.settings
        self.grid = args.instance.grid
        self.graphs = Graphs(self.grid, args.method)
        self.control = ctlx.new_control(args.solver_args)
        if self.settings.objective is not Objective.MAKESPAN:
            solve_conf = self.control.configuration.solve
            assert isinstance(solve_conf, clingo.Configuration)
            solve_conf.models = "0"  # optimise: enumerate up to the optimum
        self._stage: Stage | None = None
        self._query: clingo.Symbol | None = None
        # the live attempt (its query still on) when it found a plan: its number, horizon, window
        self._found: tuple[int, int, Attempt] | None = None
        # --changes min: an earlier attempt of the stage that found a plan on its full window,
        # switched off (its query false, not released) while the search decides lower horizons,
        # kept for the fewest-changes optimisation to switch on again (_reuse); with its query
        self._kept: tuple[int, int, Attempt, clingo.Symbol] | None = None
        # the full window of a horizon with a plan, on which the stage decides lower horizons
        # (asp/fast/ladder.py); switched off while other attempts solve, released with the stage
        self._ladder: Ladder | None = None
        self._attempt = 0  # numbers the step(s,a,h) parts of the whole run
        self._last_plan: Plan | None = None  # the plan of the last stage solved
        self._before: changes.Before | None = None  # --changes min: what the stage compares with
        self.anytime: Anytime | None = None  # the stage in progress (the Session protocol)
        self.resumes = True  # every stage's program is its own (the Session protocol)
        self.hint_misses = 0  # hints whose window had no plan: a bug (the tests check it stays 0)
        self._base_stats = SolveStats()
        ctlx.load_encodings(self.control, program.ENCODING_PACKAGE, [program.ENCODING_FILE])
        ctlx.add_facts(self.control, facts.base_facts(self.grid, self.settings), self._base_stats)
        ctlx.ground(self.control, [("base", [])], self._base_stats)

    # ---- the Session protocol -------------------------------------------------------------------

    def solve_initial(self, deadline: float | None) -> StageOutcome:
        started = time.perf_counter()
        self.anytime = None  # until the stage's own (_solve_stage)
        obstacles = self.grid.obstacles
        agents = []
        for a in self.instance.agents:
            if ctlx.expired(deadline):  # many agents on a large map: each costs two searches
                return self._too_late(started, 0)
            agents.append(self.graphs.stage_agent(a, a.start, obstacles, None, None))
        outcome = self._solve_stage(0, 0, agents, Plan(()), deadline, started)
        outcome.stats.ground_s += self._base_stats.ground_s
        outcome.stats.total_s += self._base_stats.ground_s
        return outcome

    def solve_change(self, change: Change, deadline: float | None) -> StageOutcome:
        started = time.perf_counter()
        self.anytime = None  # until the stage's own (_solve_stage)
        k = change.time
        self.graphs.keep_only(change.blocked)  # not the graphs of earlier stages' pinned agents
        agents: list[StageAgent] = []
        places: list[Place] = []  # what each agent's graph is built from
        joining = {j.id for j in change.join}
        for a in change.present:
            if ctlx.expired(deadline):
                return self._too_late(started, k)
            r = change.prefix.by_agent.get(a.id)
            if r is not None and r.start_time <= k:
                pos: Vertex | None = r.at(k)
                if pos is None:  # vanished at its goal before k
                    continue
                if self.settings.at_goal is AtGoal.VANISH and pos == a.goal and r.end_time <= k:
                    continue  # reaches its goal (and vanishes) exactly at k
            else:
                pos = None  # waiting outside (at_start: wait), or joining now
                if a.id in joining and self.settings.at_start is AtStart.APPEAR:
                    pos = a.start
            old = a.id in change.old_agents
            home = home_since(r, a.goal, k) if r is not None and pos == a.goal else None
            tunnel = change.tunnels.get(a.id) if old else None
            path = change.paths.get(a.id) if old else None
            places.append((a, pos, tunnel, path, home))
            agents.append(self.graphs.stage_agent(a, pos, change.blocked, tunnel, path, home))
        if self.settings.at_goal is AtGoal.STAY:
            agents = self._around_pinned(places, agents, change.blocked)
        index = (self._stage.index + 1) if self._stage else 1
        if self._last_plan is None:  # a session taking up the run (OnlineRun.rescue)
            self._last_plan = change.before
        before = change.before if self.method.changes is Changes.MIN else None
        self._before = changes.Before(before, change.old_agents) if before is not None else None
        return self._solve_stage(index, k, agents, change.prefix, deadline, started)

    def _around_pinned(
        self, places: list[Place], agents: list[StageAgent], blocked: frozenset[Vertex]
    ) -> list[StageAgent]:
        """The stage's agents with the vertices of the pinned ones (those that cannot leave their
        goal: :func:`graphs.pinned`) taken out of the others' graphs, until no more are pinned.
        The plans are the same (a pinned vertex is taken at every time); the windows are smaller,
        the distances longer (a stronger lower bound), and a goal walled in by pinned agents is
        seen as unreachable at once instead of at every horizon up to the cap."""
        pins: dict[Vertex, AgentId] = {}
        while True:
            found = {v: sa.agent.id for sa in agents if (v := pinned(sa)) is not None}
            if found.keys() <= pins.keys():
                break
            pins = found
            held = blocked | frozenset(pins)
            agents = [
                self.graphs.stage_agent(a, pos, held, tunnel, path, home)
                if pinned(sa) is None and any(v in pins for v in sa.graph.vertex.values())
                else sa  # a pinned agent, or one whose graph has no pinned vertex: as it is
                for sa, (a, pos, tunnel, path, home) in zip(agents, places, strict=True)
            ]
        if not pins:
            return agents
        log.debug("%d agents cannot leave their goals: out of the others' graphs", len(pins))
        for sa, (_, pos, *_) in zip(agents, places, strict=True):
            if sa.dgoal.get(sa.graph.begin) is None:
                sa.graph.restriction += walled_in(self.grid, sa, pos, pins)
        return agents

    # ---- one stage -----------------------------------------------------------------------------

    def _too_late(self, started: float, k: int) -> StageOutcome:
        """The deadline passed while the stage at ``k`` was set up: no plan, no bound beyond ``k``."""
        stats = SolveStats(total_s=time.perf_counter() - started)
        why = "the deadline passed before the stage was set up"
        return StageOutcome(Status.TIMEOUT, None, stats, message=why, lower_bound=k)

    def _release(self, keep: bool = False) -> None:
        """Switch the last attempt's copy off for good; with ``keep``, a copy that found a plan on
        its stage's full window is only switched off, and kept for :meth:`_reuse` (the one kept
        before it is released). Without ``keep``, the kept copy is released too. The ladder is
        only switched off (:meth:`_drop_ladder` releases it)."""
        if self._ladder is not None:
            self._ladder.switch_off(self.control)
        stage, found, query = self._stage, self._found, self._query
        if query is not None:
            if keep and stage is not None and found is not None and self._full(stage, found):
                self._drop_kept()
                self.control.assign_external(query, False)
                self._kept = (*found, query)
            else:
                self.control.release_external(query)
            self._query = None
        self._found = None
        if not keep:
            self._drop_kept()

    def _drop_ladder(self) -> None:
        if self._ladder is not None:
            self._ladder.release(self.control)
            self._ladder = None

    def _drop_kept(self) -> None:
        if self._kept is not None:
            self.control.release_external(self._kept[3])
            self._kept = None

    @staticmethod
    def _full(stage: Stage, found: tuple[int, int, Attempt]) -> bool:
        """Whether attempt ``found`` (its number, horizon, window) had the full window of its horizon."""
        return found[2].cuts_nothing(policy.full_delay(stage, found[1]))

    def _solve_stage(
        self, s: int, k: int, agents: list[StageAgent], prefix: Plan, deadline: float | None, started: float
    ) -> StageOutcome:
        """Ground stage ``s`` (times k..h) and raise h from the lower bound until a plan exists;
        ``started``: when the stage's work began (its total time counts from then).

        At a limit (``deadline``, or an attempt that would overrun the time or the memory left,
        which is then not started) the stage answers with the best plan it knows: the plan of
        the least horizon solved so far, or the prioritized plan; ``optimal`` says whether its
        makespan is the proven lower bound."""
        stats = SolveStats()
        anytime = self.anytime = Anytime(started, stats, lower_bound=k)
        ctl = self.control
        self._release()  # the previous stage's last attempt
        self._drop_ladder()
        stage = Stage(s, k, {sa.agent.id: sa for sa in agents})
        self._stage = stage
        if not agents:
            stats.total_s = time.perf_counter() - started
            plan = merge(prefix, {}, k)
            return StageOutcome(Status.OK, plan, stats, makespan=k, optimal=True, lower_bound=k)
        lb, why = lower_bound(k, agents)
        anytime.bound(lb)
        cap = self.max_horizon
        if self.settings.objective is Objective.MAKESPAN and self.settings.bound is not None:
            cap = min(cap, self.settings.bound)
        if why is not None or lb > cap:
            stats.total_s = time.perf_counter() - started
            reason = why or f"the lower bound {lb} on the makespan exceeds the horizon cap {cap}"
            return StageOutcome(Status.UNSAT, None, stats, message=reason)
        if ctlx.expired(deadline):
            stats.total_s = time.perf_counter() - started
            return StageOutcome(Status.TIMEOUT, None, stats, message="the deadline passed", lower_bound=lb)
        ctlx.add_facts(ctl, facts.stage_facts(self.grid, self.settings, s, k, agents, prefix), stats)
        ctlx.ground(ctl, [("stage", [clingo.Number(s)])], stats)
        first = policy.first_delay(self.settings, self.max_horizon)
        limit = policy.hint_limit(k, lb, cap)
        saves = self._full_window_seconds(stage, lb, deadline)
        quick = policy.planning_limits(deadline, len(agents), saves)
        if saves is None:
            limit = cap  # the bound's full window is out of reach: a quick plan at any horizon
        raised = [lb]  # the bound once the subsets have ruled out the horizons they can

        def raise_bound(bound: int) -> tuple[int, dict[AgentId, list[Node]] | None]:
            raised[0], paths = self._raise_bound(stage, prefix, bound, cap, deadline, stats)
            return raised[0], paths

        hint = policy.prioritized_hint(
            self.grid, self.settings, k, agents, lb, limit, first, self._last_plan, quick, raise_bound
        )
        lb = raised[0]
        if hint is None and limit < cap and not ctlx.expired(deadline):
            # none within the hint's reach: a plan up to the cap is still an answer at a limit,
            # and an upper bound for the search (joins that must wait for the old agents)
            # (without displacing again: where it found nothing it was stuck, not short of time)
            hint = policy.prioritized_hint(
                self.grid, self.settings, k, agents, lb, cap, first, self._last_plan, quick, displacing=False
            )
        anytime.bound(lb)
        plans: dict[int, Plan] = {}
        if hint is not None:  # a valid plan already, kept in case a limit comes before a better one
            stay = self.settings.at_goal is AtGoal.STAY
            plans[hint.horizon] = merge(prefix, hint_positions(stage, hint, stay), k)
            anytime.offer(plans[hint.horizon], hint.horizon)
        if self._at_the_bound(stage, hint, lb):
            proven, limit_reason = lb - 1, ""
            log.debug("stage %d: the quick plan reaches the bound %d, no window grounded", s, lb)
        else:
            proven, limit_reason = self._search(stage, prefix, lb, cap, hint, plans, deadline, stats)
        stats.total_s = time.perf_counter() - started
        lower = proven + 1  # every horizon below has no plan
        if not plans:
            if limit_reason:
                return StageOutcome(Status.TIMEOUT, None, stats, message=limit_reason, lower_bound=lower)
            return StageOutcome(Status.UNSAT, None, stats, message=f"no plan with a makespan up to {cap}")
        best = min(plans)  # the search's best, or else the prioritized plan's horizon
        optimal = best <= lower
        plan, makespan, changes_optimal = plans[best], best, None
        if self._before is not None and optimal and not ctlx.expired(deadline):
            # --changes min: one more attempt among the optimal plans (asp/fast/changes.py)
            found = changes.fewest_changes(
                self._changes_attempt,
                ctl,
                self.grid,
                self.settings,
                stage,
                self._before,
                prefix,
                plan,
                best,
                cap,
                self.method.makespan_slack,
                deadline,
                stats,
                time.perf_counter() - started,
                self._reuse(stage, best),
                self.method.name is MethodName.REPLAN,
            )
            changes_optimal = found is not None and found.proven
            if found is not None:
                plan, makespan = found.plan, found.makespan
            stats.total_s = time.perf_counter() - started
        elif self._before is not None:
            changes_optimal = False  # the makespan itself was not proven: no changes were minimised
        moving = stage  # the graphs the late departures keep to
        doors = self.instance.entries
        if optimal and self._before is None and doors and entries.on_others_entries(plan, k, doors, agents):
            # the entries kept free at the same makespan, if the quick planners or one clingo
            # attempt on the full window find such a plan (asp/fast/entries.py)
            narrow, kept_off = entries.narrowed(stage, doors)
            offenders = [stage.agents[i] for i in kept_off]  # those that can keep off
            if entries.on_others_entries(plan, k, doors, offenders):
                free = None
                if hint is not None and hint.horizon <= makespan:
                    # (where the stage's quick planners found no plan this short, they find none
                    # on the graphs without the entries either: a subgraph, a quarter of the work)
                    free = entries.keep_entries_free(
                        self.grid,
                        self.settings,
                        narrow,
                        prefix,
                        makespan,
                        self._last_plan,
                        entries.budget(quick),
                    )
                if free is None:
                    free = self._entries_attempt(stage, prefix, makespan, deadline, stats, kept_off)
                if free is not None:
                    plan, moving = free, narrow
            stats.total_s = time.perf_counter() - started
        movers = {
            i: departures.Mover(sa.agent.goal, sa.graph.vertex.values()) for i, sa in moving.agents.items()
        }
        if not ctlx.expired(deadline):  # a tie-break: at a limit the answer comes first
            plan = departures.depart_late(self.grid, plan, k, movers, self.settings, self._last_plan)
        self._last_plan = plan
        msg = ""
        if self.settings.objective is not Objective.MAKESPAN and (limit_reason or ctlx.expired(deadline)):
            optimal = False  # the cost was not proven least
            msg = "the cost was not proven least: the best plan found is returned"
        elif not optimal:
            msg = limit_reason
        return StageOutcome(
            Status.OK,
            plan,
            stats,
            makespan=makespan,
            message=msg,
            optimal=optimal,
            lower_bound=lower,
            changes_optimal=changes_optimal,
        )

    def _at_the_bound(self, stage: Stage, hint: Hint | None, lb: int) -> bool:
        """Whether the quick plan of a D-MAPF stage is its answer as it is: it reaches the lower
        bound, so the bound proves it optimal (and it is valid: the tests validate every plan),
        and no window need be grounded for it. Not with --changes min, whose optimisation starts
        from the search's window; nor at stage 0 (see docs/benchmarks.md)."""
        return hint is not None and hint.horizon <= lb and self._before is None and stage.index > 0

    def _search(
        self,
        stage: Stage,
        prefix: Plan,
        lb: int,
        cap: int,
        hint: Hint | None,
        plans: dict[int, Plan],
        deadline: float | None,
        stats: SolveStats,
    ) -> tuple[int, str]:
        """Search the least horizon with a plan from ``lb`` up, adding the plans found to ``plans``;
        the largest horizon proven to have no plan, and the limit that cut the search short ("")."""
        k = stage.time
        agents = stage.agents.values()
        first = policy.first_delay(self.settings, self.max_horizon)
        search = HorizonSearch(lb, hint.horizon if hint is not None else cap)
        refused = ""  # why the first attempt that was not started could not be
        proven = lb - 1
        while (h := self._next_horizon(search)) is not None:
            if ctlx.expired(deadline):  # before sizing its windows: on large stages that alone
                # takes 0.3 s a horizon (maze-32-32-2, 120 agents), and refused horizons go on
                return proven, f"stopped at horizon {h}: the deadline passed"
            full = policy.full_delay(stage, h)  # a delay bound this large cuts nothing
            status = Status.UNSAT
            refusal = ""
            if h not in plans:  # first on subsets of the agents: a proof or a plan, on tiny windows
                decided, paths = self._on_subsets(stage, prefix, h, deadline, stats)
                if decided is Status.TIMEOUT:
                    return proven, f"stopped at horizon {h}: the deadline passed"
                if decided is not None:
                    if paths is not None:
                        plans[h] = merge(prefix, node_positions(stage, paths), k)
                        if self.anytime is not None:
                            self.anytime.offer(plans[h], h)
                    else:
                        proven = max(proven, h)
                        if self.anytime is not None:
                            self.anytime.bound(proven + 1)
                    search.record(h, decided is Status.OK)
                    continue
            tries = policy.attempts(h, full, stage, first, hint, self._corridors)
            top, top_units = self._ladder_top(stage, h, search.lo, plans, deadline) or (None, 0)
            grounded = top is not None and self._ladder is not None and self._ladder.horizon == top
            if grounded:  # the ladder decides h for a solve: no narrower window is worth more
                tries = tries[-1:]
            for attempt, units in policy.worth_grounding(
                tries,
                lambda attempt: facts.window_size(stage, attempt, h),
                lambda units: not self.budget.refusal(units, deadline),
            ):
                if ctlx.expired(deadline):
                    return proven, f"stopped at horizon {h}: the deadline passed"
                if not (grounded and attempt is tries[-1]):  # a solve only needs no budget
                    if top is not None and attempt is tries[-1]:  # the ladder may ground top's window
                        # (checked again: the attempts before it took time since _ladder_top's check)
                        units = max(units, top_units)
                    refusal = self.budget.refusal(units, deadline) or ""
                if refusal:  # the attempts after it are larger still
                    break
                if top is not None and attempt is tries[-1]:
                    status, symbols = self._on_ladder(h, top, deadline, stats, top_units or None)
                else:
                    status, symbols = self._attempt_at(h, attempt, units, deadline, stats)
                if status is Status.OK:
                    positions = decode(stage, self.grid.width, symbols)
                    if top is not None and attempt is tries[-1]:  # the ladder's plan goes on to top
                        positions = cut(positions, h)
                    missing = [sa.agent.id for sa in agents if not positions.get(sa.agent.id)]
                    if missing:  # a broken encoding, never an answer
                        raise SolverError(f"the model has no positions for agents {missing}")
                    plans[h] = merge(prefix, positions, k)
                    if self.anytime is not None:
                        self.anytime.offer(plans[h], h)
                elif status is Status.TIMEOUT:
                    return proven, f"stopped at horizon {h}: the deadline passed"
                if status is not Status.UNSAT:
                    break
            # a horizon left undecided is searched past as if it had no plan, so that a plan at a
            # horizon above it can still improve the answer; only what was decided is proven
            search.record(h, status is Status.OK)
            if refusal:
                refused = refused or f"stopped at horizon {h}: {refusal}"
            elif status is Status.UNSAT:
                proven = max(proven, h)
                if self.anytime is not None:
                    self.anytime.bound(proven + 1)
            if hint is not None and h == hint.horizon and status is not Status.OK and not refusal:
                search.cap = cap  # never expected: the hint's window holds a plan
                self.hint_misses += 1
        return proven, refused

    def _next_horizon(self, search: HorizonSearch) -> int | None:
        """The search's next horizon; while it gallops past the ladder, the ladder's own horizon
        first: a solve, and without a plan there, none below it either."""
        h = search.next()
        ladder = self._ladder
        if h is not None and ladder is not None and search.best is None and search.lo < ladder.horizon < h:
            return ladder.horizon
        return h

    def _raise_bound(
        self, stage: Stage, prefix: Plan, lb: int, cap: int, deadline: float | None, stats: SolveStats
    ) -> tuple[int, dict[AgentId, list[Node]] | None]:
        """The lower bound raised past the horizons that a subset of the agents proves impossible
        (:meth:`_on_subsets`), asked for when the prioritized plan misses the bound, before
        PIBT/LaCAM aim at it; with the plan the subsets found at the raised bound, if they found
        one (then no other search is needed). At most RAISE_STEPS horizons."""
        for _ in range(policy.RAISE_STEPS):
            if lb >= cap or ctlx.expired(deadline):
                break
            status, paths = self._on_subsets(stage, prefix, lb, deadline, stats)
            if status is Status.OK:
                return lb, paths
            if status is not Status.UNSAT:
                break
            lb += 1
        return lb, None

    def _on_subsets(
        self, stage: Stage, prefix: Plan, h: int, deadline: float | None, stats: SolveStats
    ) -> tuple[Status | None, dict[AgentId, list[Node]] | None]:
        """Horizon ``h`` decided on subsets of the agents (asp/fast/subsets.py): UNSAT when a
        subset has no plan (proven), OK and every agent's nodes when the others could be planned
        around a subset's plan, TIMEOUT at the deadline, None when undecided (the subsets grew
        as far as they may; the search's windows decide). Each horizon is tried once a stage."""
        if h in stage.subsets_tried or self.settings.objective is not Objective.MAKESPAN:
            return None, None
        stage.subsets_tried.add(h)  # the search need not try them again
        members = subsets.first_members(stage, h)
        full = policy.full_delay(stage, h)
        allowed: float | None = None  # the largest subset window, once the full one is sized
        left = 0.0  # and the units all of them may have together
        stay, following = self.settings.at_goal is AtGoal.STAY, self.settings.following_conflicts
        last: tuple[frozenset[AgentId], set[AgentId], dict[AgentId, list[Node]]] | None = None
        units: int | None = None  # the size of the subset's window, when sized already
        for _ in range(subsets.GROWTH_ROUNDS):
            if members is None or len(members) == len(stage.agents) or ctlx.expired(deadline):
                break
            attempt = subsets.window(stage, h, members, full)
            if units is None:
                units = facts.window_size(stage, attempt, h)
            if allowed is None:
                allowed = subsets.allowed_units(facts.window_size(stage, policy.full_window(stage, h), h))
                left = subsets.ROUNDS_SHARE * allowed
            if units > min(allowed, left) or self.budget.refusal(units, deadline):
                break
            left -= units
            status, symbols = self._attempt_at(h, attempt, units, deadline, stats)
            if status is not Status.OK:
                return status, None  # no plan for some agents: none for all (or the deadline)
            mine = merge(prefix, decode(stage, self.grid.width, symbols), stage.time)
            planning = time.perf_counter()
            partial: dict[AgentId, list[Node]] = {}
            ours = subsets.SubsetPlan(self.grid, stage, members, mine, h, stay, following, deadline)
            paths, stuck = ours.extended(partial=partial)
            log.debug(
                "stage %d, horizon %d on %d of %d agents: %s (%.3f s)",
                stage.index,
                h,
                len(members),
                len(stage.agents),
                "the others planned around their plan" if paths is not None else f"{len(stuck)} stuck",
                time.perf_counter() - planning,
            )
            if paths is not None:
                return Status.OK, paths
            last = (members, stuck, partial)
            members, units = subsets.grown(
                stage,
                h,
                members,
                stuck,
                lambda larger: facts.window_size(stage, subsets.window(stage, h, larger, full), h),
                min(allowed, left),
            )
            # the subset's agents first on their plan but movable: by promotions, then by stepping
            # aside for those that find no way (the others on their plans from before the change,
            # then afresh: W2 tunnels on room need the latter, i1-input7), each on a budget that
            # is a share of what the next subset's grounding costs
            budget = subsets.cooperative_budget(policy.grounding_seconds(units))
            paths = ours.cooperative(budget)
            if paths is None:
                paths = ours.displaced(budget, self._last_plan)
            if paths is None and self._last_plan is not None:
                paths = ours.displaced(budget)
            if paths is not None:
                return Status.OK, paths
        if last is None or allowed is None or ctlx.expired(deadline):
            return None, None
        members, stuck, partial = last
        # the last subset (and the ones stuck around it) on their full windows, the others on
        # their paths around its plan: clingo may find them a way through
        attempt = subsets.around(stage, members | stuck, partial, full)
        units = facts.window_size(stage, attempt, h)
        if units > allowed or self.budget.refusal(units, deadline):
            return None, None
        status, symbols = self._attempt_at(h, attempt, units, deadline, stats)
        if status is Status.OK:
            whole = merge(prefix, decode(stage, self.grid.width, symbols), stage.time)
            paths = subsets.node_paths(self.grid, stage, whole)
            if paths is not None:
                return Status.OK, paths
        return (Status.TIMEOUT, None) if status is Status.TIMEOUT else (None, None)

    def _ladder_top(
        self, stage: Stage, h: int, lo: int, plans: dict[int, Plan], deadline: float | None
    ) -> tuple[int, int] | None:
        """The horizon at or above ``h`` whose full window is to decide ``h`` (asp/fast/ladder.py),
        with the units of that window still to ground (0: grounded already), or None for ``h``'s
        own: the ladder's when one is grounded there; else the search's live or kept full window
        above ``h`` (grounded already); else, below a horizon with a plan, the window LADDER_SPAN
        above ``h`` (at most that horizon), when it is worth it (ladder.enough_undecided, the
        horizons up to ``lo`` being decided, and ladder.worth_a_window) and fits the budget."""
        settings = self.settings
        if settings.objective is not Objective.MAKESPAN or settings.at_goal is not AtGoal.STAY:
            return None
        if h in plans:
            return None
        if self._ladder is not None and self._ladder.horizon >= h:
            return self._ladder.horizon, 0
        if self._found is not None and self._found[1] > h and self._full(stage, self._found):
            return self._found[1], 0
        if self._kept is not None and self._kept[1] > h:
            return self._kept[1], 0
        above = [x for x in plans if x > h]
        if not above:
            return None
        top = min(above)
        if not enough_undecided(top, lo):  # before sizing windows: on large stages that takes a while
            return None
        high = min(top, h + LADDER_SPAN)
        high_units, own_units = (facts.window_size(stage, policy.full_window(stage, x), x) for x in (high, h))
        if not worth_a_window(high_units, own_units) or self.budget.refusal(high_units, deadline):
            return None
        return high, high_units

    def _on_ladder(
        self, h: int, top: int, deadline: float | None, stats: SolveStats, units: int | None = None
    ) -> tuple[Status, list[clingo.Symbol]]:
        """Decide horizon ``h`` on the full window of ``top``: the ladder's, the search's live or
        kept attempt there, or a new one grounded now (of ``units``, sized here if not given);
        its rung of ``h`` on."""
        stage = self._stage
        assert stage is not None
        ctl = self.control
        ladder = self._ladder
        if ladder is None or ladder.horizon != top:
            self._drop_ladder()
            found, kept = self._found, self._kept
            if found is not None and found[1] == top and self._query is not None and self._full(stage, found):
                ladder = Ladder(stage.index, found[0], top, self._query)
                self._query, self._found = None, None
            elif kept is not None and kept[1] == top:
                ladder = Ladder(stage.index, kept[0], top, kept[3])
                self._kept = None
            else:
                window = policy.full_window(stage, top)
                size = units if units is not None else facts.window_size(stage, window, top)
                n, query = self._ground_attempt(top, window, size, stats)
                ladder = Ladder(stage.index, n, top, query)
            ladder.add_program(ctl)
            self._ladder = ladder
        self._release(keep=self._before is not None)  # the live attempt, if another
        if h < top:
            ladder.rung(ctl, h, stats)
        ladder.switch_on(ctl, h if h < top else None)
        if h not in stats.horizons:
            stats.horizons.append(h)
        answer = ctlx.solve(ctl, deadline, stats)
        log.debug(
            "stage %d, horizon %d on the window of attempt %d (horizon %d): %s",
            stage.index,
            h,
            ladder.attempt,
            top,
            answer[0].value,
        )
        return answer

    def _full_window_seconds(self, stage: Stage, lb: int, deadline: float | None) -> float | None:
        """About how long grounding the full window at the lower bound takes (what a quick plan
        at the bound saves), or None if that grounding could not start before ``deadline``."""
        units = facts.window_size(stage, policy.full_window(stage, lb), lb)
        if self.budget.refusal(units, deadline):
            return None
        return policy.grounding_seconds(units)

    def _corridors(self) -> dict[AgentId, frozenset[Vertex]]:
        """After a change: the old agents' corridors (see attempts.corridors); none at stage 0."""
        stage = self._stage
        assert stage is not None
        return policy.corridors(self.grid, stage, self._last_plan) if stage.index > 0 else {}

    def _entries_attempt(
        self,
        stage: Stage,
        prefix: Plan,
        h: int,
        deadline: float | None,
        stats: SolveStats,
        kept_off: frozenset[AgentId],
    ) -> Plan | None:
        """A plan of horizon ``h`` with no agent on another's entry after the stage's time, from
        one clingo attempt on the full window; None when there is none, or when its grounding
        would overrun the budget or take longer than ENTRIES_MAX_S: a preference is not worth a
        long grounding. Where the search's window that found the plan is still grounded (the
        usual case, :meth:`_holding`), the entries are forbidden on it: one more solve, no
        grounding but the constraint's."""
        doors = self.instance.entries

        def forbid(n: int) -> list[ctlx.Part]:
            ctlx.add_facts(self.control, entries.banned_facts(self.grid, stage, n, doors, kept_off), stats)
            name = f"entries{n}"
            self.control.add(name, ["s", "a"], entries.forbid_program(n))
            return [(name, [clingo.Number(stage.index), clingo.Number(n)])]

        holding = self._holding(stage, h, rungs=True)
        if holding is not None:
            n, top = holding
            self._switch_to(n, h)
            ctlx.ground(self.control, forbid(n), stats)
            status, symbols = ctlx.solve(self.control, deadline, stats)
            log.debug(
                "stage %d, entries kept free at horizon %d on the window of attempt %d (horizon %d): %s",
                stage.index,
                h,
                n,
                top,
                status.value,
            )
            if status is not Status.OK:
                return None
            positions = decode(stage, self.grid.width, symbols)
            return merge(prefix, cut(positions, h) if top > h else positions, stage.time)
        window = policy.full_window(stage, h)
        units = facts.window_size(stage, window, h)
        worth = policy.grounding_seconds(units) <= entries.ENTRIES_MAX_S
        if not worth or self.budget.refusal(units, deadline):
            return None
        status, symbols = self._attempt_at(h, window, units, deadline, stats, forbid)
        if status is not Status.OK:
            return None
        return merge(prefix, decode(stage, self.grid.width, symbols), stage.time)

    def _changes_attempt(
        self,
        h: int,
        attempt: Attempt,
        deadline: float | None,
        stats: SolveStats,
        extra: Callable[[int], list[ctlx.Part]] | None = None,
        solve_until: Callable[[float], float | None] | None = None,
    ) -> tuple[Status, list[clingo.Symbol]]:
        """The fewest-changes attempt, under the same budget as the search's: one that could
        overrun the time or memory left is not started (the stage keeps the plan it has).
        ``solve_until(seconds)``: the solve's deadline once the grounding took ``seconds``
        (default: ``deadline``)."""
        stage = self._stage
        assert stage is not None
        units = facts.window_size(stage, attempt, h)
        if self.budget.refusal(units, deadline):
            return Status.TIMEOUT, []
        return self._attempt_at(h, attempt, units, deadline, stats, extra, solve_until)

    def _attempt_at(
        self,
        h: int,
        attempt: Attempt,
        units: int,
        deadline: float | None,
        stats: SolveStats,
        extra: Callable[[int], list[ctlx.Part]] | None = None,
        solve_until: Callable[[float], float | None] | None = None,
    ) -> tuple[Status, list[clingo.Symbol]]:
        """Ground and solve the stage at horizon ``h`` in the window of ``attempt`` (a new copy,
        of ``units`` in size: what it cost teaches the budget); ``extra(n)`` adds more of attempt
        ``n`` and names the parts to ground with its copy; ``solve_until(seconds)``: the solve's
        deadline once the grounding took ``seconds`` (default: ``deadline``)."""
        stage = self._stage
        assert stage is not None
        self._release(keep=self._before is not None)
        memory_before, ground_before = resident_memory(), stats.ground_s
        n, query = self._ground_attempt(h, attempt, units, stats, extra, learn=False)
        self.control.assign_external(query, True)
        self._query = query
        if h not in stats.horizons:
            stats.horizons.append(h)
        if solve_until is not None:
            deadline = solve_until(stats.ground_s - ground_before)
        answer = ctlx.solve(self.control, deadline, stats)
        grounding, grown = stats.ground_s - ground_before, resident_memory() - memory_before
        log.debug(
            "stage %d, attempt %d at horizon %d%s: %d units, grounding %.3f s, memory %+d MiB: %s",
            stage.index,
            n,
            h,
            f" ({len(attempt.delays)} of {len(stage.agents)} agents)" if attempt.subset else "",
            units,
            grounding,
            grown // MIB,
            answer[0].value,
        )
        if not attempt.subset:  # a subset's window is shaped otherwise: it would mislead the rates
            self.budget.learn(units, grounding, grown)
        if answer[0] is Status.OK:
            self._found = (n, h, attempt)
        return answer

    def _ground_attempt(
        self,
        h: int,
        attempt: Attempt,
        units: int,
        stats: SolveStats,
        extra: Callable[[int], list[ctlx.Part]] | None = None,
        learn: bool = True,
    ) -> tuple[int, clingo.Symbol]:
        """Ground a new copy of the step program at horizon ``h`` in the window of ``attempt``
        (``units`` in size; with ``learn``, what it cost teaches the budget), switched off: its
        number and its ``query`` external."""
        stage = self._stage
        assert stage is not None
        ctl = self.control
        memory_before, ground_before = resident_memory(), stats.ground_s
        self._attempt += 1
        n = self._attempt
        new_facts = facts.distance_facts(stage, attempt) + facts.attempt_facts(self.grid, stage, n, attempt)
        ctlx.add_facts(ctl, new_facts, stats)
        name = f"step{n}"
        ctl.add(name, ["s", "a", "h"], program.step_copy(n))
        s, a = clingo.Number(stage.index), clingo.Number(n)
        more = extra(n) if extra is not None else []
        ctlx.ground(ctl, [(name, [s, a, clingo.Number(h)]), *more], stats)
        if learn and not attempt.subset:
            grounding, grown = stats.ground_s - ground_before, resident_memory() - memory_before
            log.debug(
                "stage %d, attempt %d at horizon %d grounded: %d units, %.3f s",
                stage.index,
                n,
                h,
                units,
                grounding,
            )
            self.budget.learn(units, grounding, grown)
        return n, clingo.Function("query", [s, a])

    def _holding(self, stage: Stage, h: int, rungs: bool = False) -> tuple[int, int] | None:
        """The attempt still grounded whose full window holds the plans of horizon ``h`` (every
        delay bound in full, no corridor, span or subset), and that window's horizon: the live
        attempt or the one kept switched off (see :meth:`_release`) at ``h``, or the ladder's
        window at ``h`` or, with ``rungs``, above it with a rung of ``h``; None if there is none."""
        if self._found is not None and self._found[1] == h and self._full(stage, self._found):
            return self._found[0], h
        if self._kept is not None and self._kept[1] == h:
            return self._kept[0], h
        ladder = self._ladder
        if ladder is not None and (ladder.horizon == h or (rungs and h in ladder.rungs)):
            return ladder.attempt, ladder.horizon
        return None

    def _switch_to(self, n: int, h: int) -> None:
        """Switch attempt ``n``'s window (one of :meth:`_holding`) on for the plans of ``h``."""
        ladder = self._ladder
        if ladder is not None and ladder.attempt == n:  # the ladder's window, only h's rung on
            self._release(keep=True)
            ladder.switch_on(self.control, h if h < ladder.horizon else None)
            return
        kept = self._kept
        if kept is not None and kept[0] == n:  # switch the live attempt off, the kept one on
            if self._query is not None:
                self.control.release_external(self._query)
            self.control.assign_external(kept[3], True)
            self._query, self._found, self._kept = kept[3], kept[:3], None

    def _reuse(self, stage: Stage, h: int) -> changes.Reuse | None:
        """When an attempt found the plan at ``h`` on the full window of ``stage`` and is still
        grounded (:meth:`_holding`): a function that grounds more parts of that attempt
        (``extra(n)``), switches it on and solves it again, for the fewest-changes optimisation
        (asp/fast/changes.py) to add to the ground window instead of grounding it once more."""
        holding = self._holding(stage, h)
        if holding is None:
            return None
        n = holding[0]

        def solve(
            deadline: float | None, stats: SolveStats, extra: Callable[[int], list[ctlx.Part]]
        ) -> tuple[Status, list[clingo.Symbol]]:
            self._switch_to(n, h)
            ctlx.ground(self.control, extra(n), stats)
            return ctlx.solve(self.control, deadline, stats)

        return solve
