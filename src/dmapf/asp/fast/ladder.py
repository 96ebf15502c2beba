"""One ground window for several horizons: the ladder.

Deciding that a horizon has no plan takes its full window, and on the hard stages (the room map
with tunnels) that window costs 5-20 s to ground. When a plan is already known at a horizon
above the ones still undecided (the prioritized plan's, or one the search found), the stage
grounds the full window of a higher horizon ``top`` (LADDER_SPAN above the horizon to decide, at
most the plan's) and decides each horizon ``l`` below it on that window: a *rung*, the part
``ladder(s,a,l)`` of ``encodings/fast.lp`` under the attempt's names, adds an external
``by(s,a,l)`` under which every agent is at its goal at ``l``, and no agent on a cell from which
its goal is out of reach by ``l``. In stay mode the plans of that window cut at ``l`` are
exactly the plans of horizon ``l``: an agent at its goal at ``l`` waits there in a plan of
horizon ``l``, and a plan of horizon ``l`` waits on to ``top``. ``top`` itself is decided with
every rung off. The solver keeps what it learnt from one solve to the next, so the second
horizon is often decided in a fraction of a second (docs/benchmarks.md, "The ladder").

Only for the makespan objective in stay mode: the other costs count the times after ``l``, and
in vanish mode an agent reaches its goal only once, so a plan of a higher window cut at ``l`` is
not one of ``l``'s.

The switches: an external is false until it is assigned (a solve that assumes it true has no
model), so each solve assigns the window's ``query`` and every rung's ``by`` explicitly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import clingo

from dmapf.asp import control as ctlx
from dmapf.asp.fast import program
from dmapf.asp.fast.models import Positions
from dmapf.asp.session import SolveStats

LADDER_HEADER = "#program ladder(s,a,l)."
# A window above the horizon being decided is grounded (instead of that horizon's own full window)
# only when at least this many horizons are undecided below the least horizon with a plan: with
# one, the window above costs a little more and decides nothing more.
LADDER_GAP = 2
# The window grounded decides the horizons up to this many above the one being decided (at
# most the horizon with a plan): a window further above costs more to ground, which is lost when
# the horizon being decided has a plan (the usual case at the lower bound). Measured on five
# hard stages of experiment 2 (docs/benchmarks.md, "The ladder"): with 1, the stages with a plan
# at the lower bound take about as long as without the ladder, those with two horizons without
# a plan half as long; 2 and 3 cost up to 1.4x and 1.7x more on the first kind, and save no more.
LADDER_SPAN = 1
# ... and only when it is at most this many times the size (in units) of that horizon's own
# full window: grounding grows faster than the units (asp.limits), and one rung only pays for
# one grounding saved.
LADDER_GROWTH = 1.6


@cache
def ladder_program() -> str:
    """The text of the ``ladder(s,a,l)`` part, without its ``#program`` line."""
    return program.encoding_text().split(LADDER_HEADER)[1].split("#program ")[0]


@dataclass
class Ladder:
    """Attempt ``attempt``'s full window of horizon ``horizon`` in stage ``stage``, kept grounded
    for the stage's search: ``query`` switches it on, ``rungs`` maps each lower horizon decided
    on it to its external ``by(s,a,l)``."""

    stage: int
    attempt: int
    horizon: int
    query: clingo.Symbol
    rungs: dict[int, clingo.Symbol] = field(default_factory=dict)
    on: bool = False

    def name(self) -> str:
        return f"ladder{self.attempt}"

    def add_program(self, control: clingo.Control) -> None:
        """Add the rung part under the attempt's names (once per ladder, grounded per rung)."""
        control.add(self.name(), ["s", "a", "l"], program.renamed_text(ladder_program(), self.attempt))

    def rung(self, control: clingo.Control, low: int, stats: SolveStats) -> None:
        """Ground the rung of horizon ``low`` unless it is grounded already."""
        if low in self.rungs:
            return
        s, a, lo = clingo.Number(self.stage), clingo.Number(self.attempt), clingo.Number(low)
        ctlx.ground(control, [(self.name(), [s, a, lo])], stats)
        self.rungs[low] = clingo.Function("by", [s, a, lo])

    def switch_on(self, control: clingo.Control, low: int | None) -> None:
        """The window on, with the rung of ``low`` on (None: every rung off, the plans of the
        window's own horizon)."""
        control.assign_external(self.query, True)
        for horizon, by in self.rungs.items():
            control.assign_external(by, horizon == low)
        self.on = True

    def switch_off(self, control: clingo.Control) -> None:
        """The window off, kept grounded for the next rung."""
        if self.on:
            control.assign_external(self.query, False)
            for by in self.rungs.values():
                control.assign_external(by, False)
            self.on = False

    def release(self, control: clingo.Control) -> None:
        """The window off for good (the stage is over)."""
        control.release_external(self.query)
        for by in self.rungs.values():
            control.release_external(by)
        self.on = False


def cut(positions: Positions, low: int) -> Positions:
    """A plan of a ladder's window with every agent at its goal at ``low``, as one of horizon
    ``low``: each agent's positions up to ``low``."""
    return {a: {t: v for t, v in pos.items() if t <= low} for a, pos in positions.items()}


def enough_undecided(top: int, lo: int) -> bool:
    """Whether at least LADDER_GAP horizons are undecided below ``top``, the least horizon with a
    plan, when the horizons up to ``lo`` are decided."""
    return top - lo - 1 >= LADDER_GAP


def worth_a_window(window_units: int, own_units: int) -> bool:
    """Whether grounding a higher full window of ``window_units`` is worth it, to decide a horizon
    whose own full window has ``own_units`` (see LADDER_GROWTH)."""
    return window_units <= LADDER_GROWTH * own_units
