"""The fast backend's program parts and the facts it adds, checked against ``encodings/fast.lp``.

Each attempt grounds a copy of the ``step`` program in which the attempt's predicates are
renamed (:mod:`dmapf.asp.fast.program`). The lists of renamed predicates are checked here against
the program itself, parsed with ``clingo.ast``: a predicate added to the step program, or a fact
predicate added to an attempt, fails this test until the lists say how it is to be treated.
"""

from __future__ import annotations

from collections import defaultdict

import clingo
from clingo import ast

from dmapf.asp.fast import facts, program
from dmapf.asp.fast.attempts import Attempt
from dmapf.asp.fast.graphs import Graphs, Stage
from dmapf.methods.spec import MethodName, MethodSpec, TunnelImpl
from dmapf.model import Agent, Grid, Plan, Settings


def _predicates(text: str) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """The predicates in rule heads and in rule bodies (conditions included), per program part."""
    heads: dict[str, set[str]] = defaultdict(set)
    bodies: dict[str, set[str]] = defaultdict(set)
    part = "base"

    class Collect(ast.Transformer):  # type: ignore[misc]
        def __init__(self, into: set[str]) -> None:
            self.into = into

        def visit_SymbolicAtom(self, node: ast.AST) -> ast.AST:  # clingo calls visit_<ASTType>
            symbol = node.symbol
            if symbol.ast_type is ast.ASTType.Function:
                self.into.add(symbol.name)
            return node

    def on_statement(stm: ast.AST) -> None:
        nonlocal part
        if stm.ast_type is ast.ASTType.Program:
            part = stm.name
        elif stm.ast_type is ast.ASTType.Rule:
            for literal in stm.body:
                Collect(bodies[part])(literal)
            if stm.head.ast_type is ast.ASTType.Aggregate:  # a choice: its conditions are read
                for element in stm.head.elements:
                    Collect(heads[part])(element.literal)
                    for literal in element.condition:
                        Collect(bodies[part])(literal)
            else:
                Collect(heads[part])(stm.head)
        elif stm.ast_type is ast.ASTType.Minimize:
            for literal in stm.body:
                Collect(bodies[part])(literal)
        elif stm.ast_type is ast.ASTType.External:
            Collect(heads[part])(stm.atom)

    ast.parse_string(program.encoding_text(), on_statement)
    return heads, bodies


HEADS, BODIES = _predicates(program.encoding_text())


def test_every_predicate_the_step_program_defines_is_renamed_per_attempt() -> None:
    defined = HEADS["step"] - {"query"}  # query(s,a) is the attempt's own external already
    assert defined == set(program.RULE_PREDICATES)


def test_every_predicate_the_step_program_reads_is_defined_or_given() -> None:
    """A body predicate of step is defined by a part, or is a fact the session adds."""
    given = {"link", "vx", "stay", "vanish", "soc", "sop", "following"}  # the base facts
    stage = {
        *("stagetime", "bound", "agent", "dist", "goal", "waitjoin", "start", "vanishgoal"),
        *("pathnode", "home", "dd"),
    }
    defined = HEADS["base"] | HEADS["stage"] | HEADS["step"]
    assert BODIES["step"] <= defined | given | stage | set(program.FACT_PREDICATES)
    # the attempt's facts are read only by the step program, so renaming them loses nothing
    assert not set(program.FACT_PREDICATES) & (BODIES["base"] | BODIES["stage"] | defined)


def _grid() -> Grid:
    return Grid(3, 2, frozenset({(1, 1)}))


def test_the_attempt_facts_use_the_renamed_fact_predicates() -> None:
    grid = _grid()
    graphs = Graphs(grid, MethodSpec(MethodName.TUNNELS, TunnelImpl.TC))
    sa = graphs.stage_agent(Agent(1, (0, 0), (2, 1)), (0, 0), grid.obstacles, None, None)
    stage = Stage(0, 0, {1: sa})
    attempt = Attempt({1: 2}, narrow={1: frozenset({(0, 0), (1, 0)})}, spans={1: [(("v", 0), 0, 1)]})
    made = facts.attempt_facts(grid, stage, 7, attempt)
    names = {sym.name for sym in made}
    assert names == {program.renamed(p, 7) for p in program.FACT_PREDICATES}
    # the names say the stage and the attempt: the facts start with the agent
    assert all(sym.arguments[0] == clingo.Number(1) for sym in made)
    assert clingo.Function(program.renamed("delay", 7), [clingo.Number(1), clingo.Number(2)]) in made


def test_the_copy_of_an_attempt_grounds_only_its_own_atoms() -> None:
    """Two attempts of one stage: each copy's cells carry its own names, the plan is shown as at/5."""
    grid = _grid()
    graphs = Graphs(grid, MethodSpec())
    sa = graphs.stage_agent(Agent(1, (0, 0), (2, 0)), (0, 0), grid.obstacles, None, None)
    stage = Stage(0, 0, {1: sa})
    ctl = clingo.Control(["--models=1"])
    ctl.add("base", [], program.encoding_text())
    with ctl.backend() as backend:
        for sym in [
            *facts.base_facts(grid, Settings()),
            *facts.stage_facts(grid, Settings(), 0, 0, [sa], Plan(())),
        ]:
            backend.add_rule([backend.add_atom(sym)])
    ctl.ground([("base", []), ("stage", [clingo.Number(0)])])
    for n in (1, 2):
        attempt = Attempt({1: 0})
        with ctl.backend() as backend:
            for sym in facts.distance_facts(stage, attempt) + facts.attempt_facts(grid, stage, n, attempt):
                backend.add_rule([backend.add_atom(sym)])
        ctl.add(f"step{n}", ["s", "a", "h"], program.step_copy(n))
        ctl.ground([(f"step{n}", [clingo.Number(0), clingo.Number(n), clingo.Number(2)])])
    names = {a.symbol.name for a in ctl.symbolic_atoms}
    assert {"cell_1", "cell_2", "at_1", "at_2"} <= names
    assert not {"cell", "go", "delay"} & names
    query = clingo.Function("query", [clingo.Number(0), clingo.Number(2)])
    ctl.assign_external(query, True)
    shown: list[str] = []
    result = ctl.solve(on_model=lambda m: shown.extend(str(s) for s in m.symbols(shown=True)))
    assert result.satisfiable
    assert sorted(shown) == ["at(0,2,1,0,0)", "at(0,2,1,1,1)", "at(0,2,1,2,2)"]
