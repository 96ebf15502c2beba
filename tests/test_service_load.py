"""The load test's client (docs/benchmarks/load_service.py) against a real ``dmapf serve``: a short
load of two runs loses nothing and gets valid plans, and its connection survives the server
closing it between requests."""

from __future__ import annotations

import asyncio
import importlib.util
import time
from pathlib import Path
from types import ModuleType

import pytest

from dmapf.io import instance_from_dict
from dmapf.io.instance import event_from_dict
from test_service import ROOT, Server, check_valid


def load_script() -> ModuleType:
    path = ROOT / "docs" / "benchmarks" / "load_service.py"
    spec = importlib.util.spec_from_file_location("load_service", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_short_load_loses_nothing_and_its_plans_are_valid(tmp_path: Path) -> None:
    bench = load_script()
    server = Server(tmp_path).start()
    try:
        out = asyncio.run(bench.load(server.url, runs=2, duration=2.0, rate=2.0, lockstep=False))
        assert out["errors"] == [] and out["lost"] == 0
        assert out["requests"] == 8 and len(out["runs"]) == 2
        for run_id, run in out["runs"].items():
            assert len(run["latency"]) == len(run["events"]) == len(run["stats"]) == 4
            inst = instance_from_dict(run["instance"], "load", tmp_path)
            events = [event_from_dict(e, "load", f"events[{i}]") for i, e in enumerate(run["events"])]
            plan = asyncio.run(bench.Connection(server.url).request("GET", f"/runs/{run_id}/plan"))
            assert plan[0] == 200
            check_valid(inst, events, plan[1])
    finally:
        server.stop()


@pytest.mark.slow
def test_the_connection_reopens_after_the_server_closed_it(tmp_path: Path) -> None:
    bench = load_script()
    server = Server(tmp_path).start()

    async def twice() -> list[int]:
        conn = bench.Connection(server.url)
        first = (await conn.request("GET", "/runs"))[0]
        await asyncio.sleep(6.0)  # past uvicorn's keep-alive time (5 s): the server closes it
        second = (await conn.request("GET", "/runs"))[0]
        conn.close()
        return [first, second]

    try:
        started = time.monotonic()
        assert asyncio.run(twice()) == [200, 200]
        assert time.monotonic() - started >= 6.0
    finally:
        server.stop()
