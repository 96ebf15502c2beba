"""Late departures (dmapf.search.departures): the tie-break among a stage's optimal plans.

Hand-checked plans on tiny grids, then Hypothesis: on small random instances the post-pass keeps
the plan valid and the prefix, and no agent arrives later or makes more moves; and the fast session's
plans already are its fixpoint (the hook is in place).
"""

from __future__ import annotations

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dmapf.costs import cost_p, plan_costs, reach
from dmapf.model import Agent, AtGoal, Grid, Instance, Plan, Settings, Traversal, Vertex
from dmapf.online import OnlineRun
from dmapf.search import departures
from dmapf.search.departures import Mover
from dmapf.status import Status
from dmapf.validate import validate


def _movers(grid: Grid, agents: tuple[Agent, ...]) -> dict[int, Mover]:
    free = grid.free_cells()
    return {a.id: Mover(a.goal, free) for a in agents}


def _retimed(inst: Instance, plan: Plan, k: int = 0) -> Plan:
    s = inst.settings
    movers = _movers(inst.grid, inst.agents)
    stay = s.at_goal is AtGoal.STAY
    return departures.retimed(inst.grid, plan, k, movers, movers, stay=stay, following=s.following_conflicts)


def _instance(grid: Grid, *agents: Agent, following: bool = False) -> Instance:
    return Instance(grid, agents, (), Settings(following_conflicts=following))


def test_a_wait_on_the_way_becomes_a_wait_at_the_start() -> None:
    grid = Grid(4, 1, frozenset())
    inst = _instance(grid, Agent(1, (0, 0), (2, 0)))
    plan = Plan.of([Traversal(1, 0, ((0, 0), (1, 0), (1, 0), (2, 0)))])
    out = _retimed(inst, plan)
    assert out[1].path == ((0, 0), (0, 0), (1, 0), (2, 0))
    assert validate(inst, out).ok


def test_a_detour_to_fill_time_becomes_waiting_at_the_start() -> None:
    grid = Grid(3, 2, frozenset())
    inst = _instance(grid, Agent(1, (0, 0), (2, 0)))
    plan = Plan.of([Traversal(1, 0, ((0, 0), (0, 1), (1, 1), (2, 1), (2, 0)))])
    out = _retimed(inst, plan)
    assert out[1].path == ((0, 0), (0, 0), (0, 0), (1, 0), (2, 0))  # same arrival, 2 moves for 4
    assert validate(inst, out).ok
    assert plan_costs(out, {1: (2, 0)}).soc == plan_costs(plan, {1: (2, 0)}).soc


def test_an_agent_leaves_its_start_in_time_for_one_passing_through() -> None:
    # agent 2 crosses agent 1's start at time 2: agent 1 may wait there at time 1, not later
    grid = Grid(3, 3, frozenset({(0, 0), (2, 0), (0, 2), (2, 2)}))
    one = Traversal(1, 0, ((1, 1), (1, 0), (1, 0), (1, 0), (1, 1), (1, 2)))
    two = Traversal(2, 0, ((0, 1), (0, 1), (1, 1), (2, 1)))
    inst = _instance(grid, Agent(1, (1, 1), (1, 2)), Agent(2, (0, 1), (2, 1)))
    plan = Plan.of([one, two])
    assert validate(inst, plan).ok
    out = _retimed(inst, plan)
    assert validate(inst, out).ok
    assert out[2].path == ((0, 1), (0, 1), (1, 1), (2, 1))  # no time to spare: unchanged
    # it waits at its start while it can, then steps onto its goal, out of agent 2's way,
    # instead of the plan's detour up and back
    assert out[1].path == ((1, 1), (1, 1), (1, 2), (1, 2), (1, 2), (1, 2))


def test_old_agents_and_the_prefix_are_left_as_they_are() -> None:
    grid = Grid(4, 1, frozenset())
    old = Traversal(1, 0, ((0, 0), (1, 0), (1, 0), (2, 0)))
    previous = Plan.of([old])
    s = Settings()
    movers = {1: Mover((2, 0), grid.free_cells())}
    assert departures.depart_late(grid, previous, 1, movers, s, previous) == previous
    # a new agent is retimed from k on only: its position at k stays where the prefix put it
    out = departures.depart_late(grid, previous, 1, movers, s, None)
    assert out[1].path == ((0, 0), (1, 0), (1, 0), (2, 0))  # already waits as early as it can after k
    assert departures.depart_late(grid, previous, 0, movers, s, None)[1].path[:2] == ((0, 0), (0, 0))


def test_following_conflicts_are_respected() -> None:
    # agent 2 follows agent 1 along a corridor: with following conflicts it must keep a gap
    grid = Grid(5, 1, frozenset())
    one = Traversal(1, 0, ((2, 0), (3, 0), (4, 0), (4, 0)))
    two = Traversal(2, 0, ((0, 0), (1, 0), (1, 0), (2, 0), (3, 0)))
    inst = _instance(grid, Agent(1, (2, 0), (4, 0)), Agent(2, (0, 0), (3, 0)), following=True)
    plan = Plan.of([one, two])
    assert validate(inst, plan).ok
    out = _retimed(inst, plan)
    assert validate(inst, out).ok
    assert out[2].path[:2] == ((0, 0), (0, 0))


@st.composite
def solved(draw: st.DrawFn) -> tuple[Instance, Plan]:
    """A small random instance without events and the fast session's plan for it."""
    w, h = draw(st.integers(3, 5)), draw(st.integers(3, 5))
    cells = [(x, y) for y in range(h) for x in range(w)]
    n = draw(st.integers(2, min(5, len(cells) // 2)))
    ends = draw(st.lists(st.sampled_from(cells), min_size=2 * n, max_size=2 * n, unique=True))
    agents = tuple(Agent(i + 1, ends[2 * i], ends[2 * i + 1]) for i in range(n))
    s = Settings(
        at_goal=draw(st.sampled_from(list(AtGoal))),
        following_conflicts=draw(st.booleans()),
    )
    inst = Instance(Grid(w, h, frozenset()), agents, (), s)
    run = OnlineRun(inst, max_horizon=30)
    assume(run.start().status is Status.OK and run.plan is not None)
    assert run.plan is not None
    return inst, run.plan


def _moves_after(r: Traversal, k: int) -> int:
    return cost_p(r.truncated(r.end_time)) - cost_p(r.truncated(k))


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(solved(), st.integers(0, 6))
def test_the_post_pass_keeps_plans_valid_and_costs_equal(case: tuple[Instance, Plan], k: int) -> None:
    inst, plan = case
    goals: dict[int, Vertex] = {a.id: a.goal for a in inst.agents}
    assert validate(inst, plan).ok
    # the session's plan is already a fixpoint of the post-pass
    assert _retimed(inst, plan) == plan
    # from a later time on: valid, the prefix kept, each arrival kept, no more moves
    k = min(k, plan.horizon)
    out = _retimed(inst, plan, k)
    assert validate(inst, out).ok
    assert plan_costs(out, goals).makespan == plan_costs(plan, goals).makespan
    assert plan_costs(out, goals).soc <= plan_costs(plan, goals).soc
    for r in plan:
        new = out[r.agent]
        assert new.truncated(k) == r.truncated(k)
        new_reach, old_reach = reach(new, goals[r.agent]), reach(r, goals[r.agent])
        assert new_reach is not None and old_reach is not None and new_reach <= old_reach
        assert _moves_after(new, k) <= _moves_after(r, k)
