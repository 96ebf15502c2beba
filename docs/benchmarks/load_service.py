"""Load test of ``dmapf serve`` (issue 15): R runs, one event per second each, for S seconds.

A bounded asyncio client on 127.0.0.1 in one process: each run has its own keep-alive HTTP/1.1
connection (as a controller would) and sends its events one after the other on a one-second beat
(an answer that comes late delays that run's next event, never piles them up; every request has
a timeout). The runs' beats are spread evenly over the second, as independent
controllers' would be; ``--lockstep`` sends every run's event at the same instant instead (a
burst of R stages at once, which on a small machine measures the queue for its cores). The
events toggle an obstacle: added at an odd event on a vertex no agent is at then (never a start
or a goal), removed at the next, so every event can be honoured and every stage re-plans.
Latency is event to new plan: the POST sent to its answer read and decoded (it holds the plan). The
baseline is the same stage solved by ``dmapf solve`` (the stage's ``total_s`` in ``--stats``) on
the run's instance with the events it accepted, run after the load.

    .venv/bin/python docs/benchmarks/load_service.py            # starts its own server
    .venv/bin/python docs/benchmarks/load_service.py --url http://127.0.0.1:8000

Prints one JSON summary (and writes it with ``--out``): requests, errors, lost events,
p50/p95 latency, p50/p95 of the solver's own stage time, and p50/p95 of their ratio per stage;
besides, the same stages' times as the service's workers measured them under the load, and
what each request took above its stage's own time there.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

TIMEOUT_S = 30.0


class Connection:
    """One keep-alive HTTP/1.1 connection to the service, on asyncio's streams.

    A general client (httpx) spends about 2 ms of CPU on each request and its answer, inside the
    time measured and on the cores the service needs; this one writes the request in one go and
    reads a ``Content-Length`` answer (what the service sends to every request made here), in a
    tenth of that. On any failure the connection is closed and the next request opens a new one.
    """

    def __init__(self, url: str) -> None:
        parts = urlsplit(url)
        if parts.scheme != "http" or parts.hostname is None:
            raise SystemExit(f"--url: {url!r} is not an http://HOST:PORT address")
        self.host, self.port = parts.hostname, parts.port or 80
        self._streams: tuple[asyncio.StreamReader, asyncio.StreamWriter] | None = None

    async def request(self, method: str, path: str, body: object = None) -> tuple[int, Any]:
        """The answer's status and decoded JSON body (None when empty), within ``TIMEOUT_S``."""
        try:
            return await asyncio.wait_for(self._exchange(method, path, body), TIMEOUT_S)
        except BaseException:
            self.close()  # a request cut short leaves the stream in an unknown state
            raise

    async def _exchange(self, method: str, path: str, body: object) -> tuple[int, Any]:
        if self._streams is not None and self._streams[0].at_eof():
            self.close()  # the server closed it (idle past its keep-alive time): open a new one
        if self._streams is None:
            self._streams = await asyncio.open_connection(self.host, self.port)
        reader, writer = self._streams
        data = b"" if body is None else json.dumps(body, separators=(",", ":")).encode()
        head = (
            f"{method} {path} HTTP/1.1\r\nHost: {self.host}:{self.port}\r\n"
            f"Content-Type: application/json\r\nContent-Length: {len(data)}\r\n\r\n"
        )
        writer.write(head.encode() + data)
        lines = (await reader.readuntil(b"\r\n\r\n")).decode("latin-1").split("\r\n")
        status = int(lines[0].split(" ", 2)[1])
        headers = dict(line.lower().split(": ", 1) for line in lines[1:] if line)
        if "content-length" not in headers:
            raise ValueError(f"{method} {path}: an answer without Content-Length: {headers}")
        payload = await reader.readexactly(int(headers["content-length"]))
        if headers.get("connection") == "close":
            self.close()
        return status, json.loads(payload) if payload else None

    def close(self) -> None:
        if self._streams is not None:
            self._streams[1].close()
            self._streams = None


def instance(seed: int, n: int = 14, k: int = 10) -> dict[str, Any]:
    """``k`` agents on an ``n`` x ``n`` grid with a tenth blocked (seeded), inline."""
    rng = random.Random(seed)
    cells = [(x, y) for y in range(n) for x in range(n)]
    blocked = set(rng.sample(cells, n * n // 10))
    free = [c for c in cells if c not in blocked]
    # keep one connected piece: the cells reachable from the first free one
    seen, todo = {free[0]}, [free[0]]
    while todo:
        x, y = todo.pop()
        for v in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if v in set(free) and v not in seen:
                seen.add(v)
                todo.append(v)
    blocked |= set(free) - seen
    free = sorted(seen)
    starts, goals = rng.sample(free, k), rng.sample(free, k)
    return {
        "grid": {"width": n, "height": n, "obstacles": sorted([list(v) for v in blocked])},
        "agents": [
            {"id": i + 1, "start": list(s), "goal": list(g)}
            for i, (s, g) in enumerate(zip(starts, goals, strict=True))
        ],
    }


def where(plan: dict[str, Any], t: int) -> set[tuple[int, int]]:
    out = set()
    for a in plan["agents"]:
        j = t - a["start_time"]
        if j >= 0:
            v = a["path"][min(j, len(a["path"]) - 1)]
            out.add((v[0], v[1]))
    return out


async def drive(url: str, seed: int, duration: float, rate: float, phase: float, out: dict[str, Any]) -> None:
    """One run on its own connection: create it, then one event per beat (shifted by ``phase`` of
    a beat) until ``duration`` has passed."""
    rng = random.Random(1000 + seed)
    inst = instance(seed)
    conn = Connection(url)
    try:
        await _drive(conn, inst, rng, duration, rate, phase, out)
    except (OSError, ValueError, TimeoutError, asyncio.IncompleteReadError) as e:
        out["errors"].append(f"run {seed}: {type(e).__name__}: {e}")
    finally:
        conn.close()


async def _drive(
    conn: Connection,
    inst: dict[str, Any],
    rng: random.Random,
    duration: float,
    rate: float,
    phase: float,
    out: dict[str, Any],
) -> None:
    status, created = await conn.request("POST", "/runs", {"instance": inst})
    if status != 201:
        out["errors"].append(f"POST /runs: {status} {str(created)[:200]}")
        return
    run_id, plan = created["id"], created["plan"]
    out["runs"][run_id] = {"instance": inst, "latency": [], "events": [], "stats": []}
    fixed = {tuple(a["start"]) for a in inst["agents"]} | {tuple(a["goal"]) for a in inst["agents"]}
    blocked = {tuple(v) for v in inst["grid"]["obstacles"]}
    free = sorted(
        {(x, y) for x in range(inst["grid"]["width"]) for y in range(inst["grid"]["height"])}
        - blocked
        - fixed
    )
    added: tuple[int, int] | None = None
    begin = time.monotonic() + phase / rate
    n = 0
    while (beat := begin + n / rate) < begin + duration:
        await asyncio.sleep(max(0.0, beat - time.monotonic()))
        k = n + 1
        if added is None:
            spot = rng.choice(sorted(set(free) - where(plan, k)))
            event: dict[str, Any] = {"time": k, "add_obstacles": [list(spot)]}
        else:
            event = {"time": k, "remove_obstacles": [list(added)]}
        sent = time.monotonic()
        try:
            status, answer = await conn.request("POST", f"/runs/{run_id}/events", event)
        except (OSError, ValueError, TimeoutError, asyncio.IncompleteReadError) as e:
            out["errors"].append(f"events[{n}] of {run_id}: {type(e).__name__}: {e}")
            n += 1
            continue
        took = time.monotonic() - sent  # the answer read and decoded: the new plan is in hand
        out["requests"] += 1
        if status != 200:
            # an obstacle that cuts every way is unsat (409): count it, keep the run going
            out["errors"].append(f"events[{n}] of {run_id}: {status} {str(answer)[:200]}")
        else:
            plan = answer["plan"]
            added = (
                None
                if "remove_obstacles" in event
                else (event["add_obstacles"][0][0], event["add_obstacles"][0][1])
            )
            run = out["runs"][run_id]
            run["latency"].append(took)
            run["events"].append(event)
            run["stats"].append(answer["stats"])
        n += 1
    _, got = await conn.request("GET", f"/runs/{run_id}")
    stored = got["events"]
    if stored != out["runs"][run_id]["events"]:
        out["lost"] += len(out["runs"][run_id]["events"]) - len(stored)


def solver_times(inst: dict[str, Any], events: list[dict[str, Any]], tmp: Path) -> list[float]:
    """Each stage's ``total_s`` as ``dmapf solve --stats`` measures it, for the stages after 0."""
    path, stats = tmp / "instance.json", tmp / "stats.json"
    path.write_text(json.dumps({**inst, "events": events}), encoding="utf-8")
    subprocess.run(
        [sys.executable, "-m", "dmapf.cli", "solve", str(path), "--stats", str(stats), "--force"],
        check=True,
        capture_output=True,
        timeout=600,
    )
    return [s["total_s"] for s in json.loads(stats.read_text(encoding="utf-8"))[1:]]


def quantiles(xs: list[float]) -> dict[str, float | None]:
    if not xs:
        return {"p50": None, "p95": None}
    qs = statistics.quantiles(xs, n=100, method="inclusive") if len(xs) > 1 else [xs[0]] * 99
    return {"p50": round(statistics.median(xs), 4), "p95": round(qs[94], 4)}


def start_server(data: Path) -> tuple[subprocess.Popen[bytes], str]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "dmapf.cli", "serve", "--port", str(port), "--data", str(data)]
    proc = subprocess.Popen(cmd, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if asyncio.run(Connection(url).request("GET", "/runs"))[0] == 200:
                return proc, url
        except OSError:
            time.sleep(0.2)
    proc.kill()
    raise SystemExit("the server did not start within 60 s")


async def load(url: str, runs: int, duration: float, rate: float, lockstep: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"runs": {}, "errors": [], "requests": 0, "lost": 0}
    await asyncio.gather(
        *(drive(url, seed, duration, rate, 0.0 if lockstep else seed / runs, out) for seed in range(runs))
    )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", help="A running server (default: start one on a free 127.0.0.1 port)")
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--duration", type=float, default=60.0, help="Seconds of events")
    ap.add_argument("--rate", type=float, default=1.0, help="Events per second per run")
    ap.add_argument(
        "--lockstep", action="store_true", help="Every run's event at the same instant (a burst per beat)"
    )
    ap.add_argument("--out", type=Path, help="Write the summary here too (JSON)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        proc, url = (None, args.url) if args.url else start_server(tmp / "data")
        try:
            started = time.monotonic()
            out = asyncio.run(load(url, args.runs, args.duration, args.rate, args.lockstep))
            wall = time.monotonic() - started
        finally:
            if proc is not None:
                proc.terminate()
                proc.wait(timeout=30)
        latency, solver, ratio, in_service, above = [], [], [], [], []
        for run in out["runs"].values():
            base = solver_times(run["instance"], run["events"], tmp) if run["events"] else []
            latency += run["latency"]
            in_service += [s["total_s"] for s in run["stats"]]
            above += [lat - s["total_s"] for lat, s in zip(run["latency"], run["stats"], strict=True)]
            solver += base
            ratio += [lat / max(b, 1e-4) for lat, b in zip(run["latency"], base, strict=True)]
        summary = {
            "runs": len(out["runs"]),
            "events_per_run_per_s": args.rate,
            "lockstep": args.lockstep,
            "duration_s": args.duration,
            "wall_s": round(wall, 1),
            "requests": out["requests"],
            "accepted": len(latency),
            "errors": len(out["errors"]),
            "error_lines": out["errors"][:10],
            "lost": out["lost"],
            "latency_s": quantiles(latency),
            "solver_stage_s": quantiles(solver),
            # the same stages' total_s as the service's workers measured them, under the load
            "service_stage_s": quantiles(in_service),
            # what a request costs above its own stage: HTTP, the pipe, the store, waiting for a core
            "latency_above_stage_s": quantiles(above),
            "latency_over_solver": quantiles(ratio),
            "loadavg": os.getloadavg(),
            "cpus": os.cpu_count(),
        }
    text = json.dumps(summary, indent=1)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
