"""The mapf-visualizer export (LaCAM's result format), on the tiny instance and a leaving agent."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from dmapf.errors import BadInput
from dmapf.io import load_instance, load_plan, visualizer_text, write_visualizer
from dmapf.model import Agent, Event, Grid, Instance, Plan, Traversal

# the line pattern mapf-visualizer's main.cpp reads
VISUALIZER_STEP = re.compile(r"^\d+:(\(\d+,\d+\),)+$")


def test_tiny(assets: Path, tmp_path: Path) -> None:
    inst = load_instance(assets / "tiny.yaml")
    plan = load_plan(assets / "tiny-plan.json")
    write_visualizer(inst, plan, tmp_path / "out.txt")
    assert (tmp_path / "out.txt").read_text().splitlines() == [
        "agents=3",
        "map_file=tiny.map",
        "solver=dmapf",
        "solved=1",
        "soc=11",
        "makespan=5",
        "comp_time=0",
        "starts=(0,0),(3,0),(0,1),",
        "goals=(3,2),(0,2),(0,0),",
        "solution=",
        # agent 3 joins at 1: drawn at its first vertex before, at its goal once done
        "0:(0,0),(3,0),(0,1),",
        "1:(1,0),(3,1),(0,1),",
        "2:(2,0),(3,2),(0,0),",
        "3:(3,0),(2,2),(0,0),",
        "4:(3,1),(1,2),(0,0),",
        "5:(3,2),(0,2),(0,0),",
    ]


def test_leaving_agent_stays_drawn_at_its_last_vertex() -> None:
    inst = Instance(
        Grid(3, 1),
        (Agent(1, (0, 0), (1, 0)), Agent(2, (2, 0), (2, 0))),
        (Event(2, leave=(2,)),),
    )
    plan = Plan.of([Traversal(1, 0, ((0, 0), (0, 0), (0, 0), (1, 0))), Traversal(2, 0, ((2, 0), (2, 0)))])
    lines = visualizer_text(inst, plan, map_file="line.map", comp_time_ms=12).splitlines()
    assert "map_file=line.map" in lines
    assert "comp_time=12" in lines
    assert "soc=4" in lines  # 3 for agent 1, 1 step of presence for agent 2, which left
    steps = lines[lines.index("solution=") + 1 :]
    assert steps == ["0:(0,0),(2,0),", "1:(0,0),(2,0),", "2:(0,0),(2,0),", "3:(1,0),(2,0),"]
    assert all(VISUALIZER_STEP.match(s) for s in steps)


def test_stranger_in_plan(assets: Path) -> None:
    inst = load_instance(assets / "tiny.yaml")
    with pytest.raises(BadInput, match="agent 9, which is not in the instance"):
        visualizer_text(inst, Plan.of([Traversal(9, 0, ((0, 0),))]))
