"""Durability and concurrency of ``dmapf serve``: a ``kill -9`` loses nothing accepted, and a
slow run never stalls the others (each run solves in its own worker process)."""

from __future__ import annotations

import random
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import pytest

from dmapf.experiments.generators import reachable
from dmapf.io import instance_to_dict, plan_from_dict
from dmapf.io.instance import event_to_dict
from dmapf.model import Agent, Event, Grid, Instance
from test_service import REQUEST_S, Server, check_valid, expected_plan, run_body, warehouse


def test_kill_9_loses_nothing_accepted(tmp_path: Path) -> None:
    inst, events = warehouse()
    server = Server(tmp_path).start()
    try:
        with server.client() as c:
            whole = c.post("/runs", json=run_body(inst)).json()["id"]
            assert c.post(f"/runs/{whole}/events", json=event_to_dict(events[0])).status_code == 200
            assert c.post(f"/runs/{whole}/events", json=event_to_dict(events[1])).status_code == 200
            started = c.post("/runs", json=run_body(inst, method="revise")).json()["id"]
            assert c.post(f"/runs/{started}/events", json=event_to_dict(events[0])).status_code == 200
            fresh = c.post("/runs", json=run_body(inst)).json()["id"]
            gone = c.post("/runs", json=run_body(inst)).json()["id"]
            assert c.delete(f"/runs/{gone}").status_code == 204
            before = {i: c.get(f"/runs/{i}").json() for i in (whole, started, fresh)}
        server.kill9()  # in the middle of the runs: two have events still to come
        server.start()
        with server.client() as c:
            assert c.get("/runs").json() == [whole, started, fresh]
            for i, got in before.items():
                assert c.get(f"/runs/{i}").json() == got
                assert c.get(f"/runs/{i}/plan").json() == got["plan"]
            # every run accepts its further events, planned as if the server had never stopped
            later = Event(time=5, add_obstacles=((0, 3),))
            r = c.post(f"/runs/{started}/events", json=event_to_dict(later))
            assert r.status_code == 200, r.text
            from dmapf.methods.spec import MethodName, MethodSpec

            revise = MethodSpec(MethodName.REVISE)
            assert r.json()["plan"] == expected_plan(inst, [events[0], later], method=revise)
            r = c.post(f"/runs/{fresh}/events", json=event_to_dict(events[0]))
            assert r.json()["plan"] == expected_plan(inst, events[:1])
            check_valid(inst, events[:1], r.json()["plan"])
            r = c.post(f"/runs/{whole}/events", json=event_to_dict(later))
            assert r.status_code == 200 and r.json()["plan"] == expected_plan(inst, [*events, later])
            assert c.get(f"/runs/{gone}").status_code == 404
        server.stop()  # a polite stop keeps everything too
        server.start()
        with server.client() as c:
            assert len(c.get(f"/runs/{whole}").json()["events"]) == 3
    finally:
        server.stop()


def slow_instance(n: int = 32, k: int = 120, seed: int = 1) -> dict[str, Any]:
    """``k`` agents on an ``n`` x ``n`` grid, a fifth of it blocked (seeded): a stage 0 of about a
    second, many times the warehouse's."""
    rng = random.Random(seed)
    cells = [(x, y) for y in range(n) for x in range(n)]
    obstacles = frozenset(rng.sample(cells, n * n // 5))
    grid = Grid(n, n, obstacles)
    free = sorted(reachable(grid, next(c for c in cells if c not in obstacles)))
    starts, goals = rng.sample(free, k), rng.sample(free, k)
    agents = tuple(Agent(i + 1, s, g) for i, (s, g) in enumerate(zip(starts, goals, strict=True)))
    return {"instance": instance_to_dict(Instance(grid, agents))}


SLOW_S = 8.0


def test_a_slow_run_does_not_stall_the_others(tmp_path: Path) -> None:
    inst, events = warehouse()
    server = Server(tmp_path).start()
    try:
        with server.client() as c:
            quick = c.post("/runs", json=run_body(inst)).json()["id"]
            slow: dict[str, Any] = {}
            # 200 agents take minutes to prove; the stage answers at its deadline with the best
            # plan it knows, so the slow run takes about SLOW_S seconds, whatever the machine
            body = {**slow_instance(k=200), "stage_timeout": SLOW_S}

            def start_slow() -> None:
                t = time.monotonic()
                with httpx.Client(base_url=server.url, timeout=REQUEST_S) as c2:
                    slow["status"] = c2.post("/runs", json=body).status_code
                slow["done"] = time.monotonic()
                slow["took"] = slow["done"] - t

            thread = threading.Thread(target=start_slow)
            thread.start()
            time.sleep(0.3)  # the slow run is being solved now (it takes seconds)
            # the quick run's first event and a read of its plan are answered while the slow
            # run's stage 0 is still solving (the later events may come after it, on a busy machine)
            r = c.post(f"/runs/{quick}/events", json=event_to_dict(events[0]))
            assert r.status_code == 200, r.text
            assert c.get(f"/runs/{quick}/plan").status_code == 200
            answered = time.monotonic()
            for e in events[1:]:
                assert c.post(f"/runs/{quick}/events", json=event_to_dict(e)).status_code == 200
            thread.join(timeout=REQUEST_S)
            # at its deadline the slow stage answers: with the best plan it knows (201), or, when a
            # busy machine left its quick planners no plan by then, 504 (semantics.md, section 13)
            assert slow.get("status") in (201, 504), slow
            assert answered < slow["done"], (answered, slow)
    finally:
        server.stop()


def test_a_stage_past_its_deadline_answers_504_and_changes_nothing(tmp_path: Path) -> None:
    server = Server(tmp_path).start()
    try:
        with server.client() as c:
            r = c.post("/runs", json={**slow_instance(), "stage_timeout": 0.01})
            assert r.status_code == 504 and "timeout" in r.json()["error"], r.text
            assert c.get("/runs").json() == []
    finally:
        server.stop()


def test_runs_beyond_the_live_worker_cap_are_rebuilt_by_replay(tmp_path: Path) -> None:
    inst, events = warehouse()
    server = Server(tmp_path, "--max-workers", "1").start()
    try:
        with server.client() as c:
            ids = [c.post("/runs", json=run_body(inst)).json()["id"] for _ in range(3)]
            for n, e in enumerate(events, start=1):
                for run_id in ids:  # each event goes to a run whose worker was stopped meanwhile
                    r = c.post(f"/runs/{run_id}/events", json=event_to_dict(e))
                    assert r.status_code == 200, r.text
                    assert r.json()["plan"] == expected_plan(inst, events[:n])
    finally:
        server.stop()


def test_a_dropped_request_leaves_the_run_as_stored(tmp_path: Path) -> None:
    from dmapf.io import instance_from_dict
    from dmapf.io.instance import event_from_dict

    body = slow_instance()
    inst = instance_from_dict(body["instance"], "slow", tmp_path)
    server = Server(tmp_path).start()
    try:
        with server.client() as c:
            run_id = c.post("/runs", json=body).json()["id"]
            on_plan = {v for r in plan_from_dict(c.get(f"/runs/{run_id}/plan").json(), "p") for v in r.path}
            ends = {v for a in inst.agents for v in (a.start, a.goal)}
            cells = [(x, y) for y in range(inst.grid.height) for x in range(inst.grid.width)]
            free = [v for v in cells if v not in inst.grid.obstacles | ends | on_plan][:2]
            dropped = {"time": 1, "add_obstacles": [list(free[0])]}
            with pytest.raises(httpx.TimeoutException):
                httpx.post(f"{server.url}/runs/{run_id}/events", json=dropped, timeout=0.05)
            # honourable whether or not the server went on with the dropped one (it waits for it)
            nxt = {"time": 2, "add_obstacles": [list(free[1])]}
            r = c.post(f"/runs/{run_id}/events", json=nxt)
            assert r.status_code == 200, r.text
            stored = c.get(f"/runs/{run_id}").json()["events"]
            assert stored in ([nxt], [dropped, nxt])
            events = [event_from_dict(e, "e", f"events[{i}]") for i, e in enumerate(stored)]
            assert r.json()["plan"] == expected_plan(inst, events)
    finally:
        server.stop()
