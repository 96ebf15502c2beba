"""`dmapf solve`, the online framework on an instance file, and `dmapf demo`."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

from dmapf.cli.app import EXIT_NEGATIVE, EXIT_OK, FILE, end_process, friendly, main, refuse_overwrite
from dmapf.cli.watchdog import Watchdog
from dmapf.errors import BadInput
from dmapf.limits import MIB, default_memory_limit_mib, time_left
from dmapf.status import Status

F = TypeVar("F", bound=Callable[..., Any])

if TYPE_CHECKING:  # the commands import what they use when they run, so that `--help` is quick
    from dmapf.methods.spec import MethodSpec
    from dmapf.model import Instance
    from dmapf.online import OnlineRun, RunResult, StageRecord

# --- solving (dmapf.online, dmapf.asp) -----------------------------------------------------------


def _method_spec(
    method: str, tunnels: str, width: int, metric: str, changes: str = "any", slack: int = 0
) -> MethodSpec:
    from dmapf.methods.spec import Changes, MethodName, MethodSpec, TunnelImpl, TunnelMetric

    if width < 0:
        raise BadInput("the tunnel width must be a non-negative integer", source="--width")
    check_slack(changes, slack)
    return MethodSpec(
        MethodName(method), TunnelImpl(tunnels), width, TunnelMetric(metric), Changes(changes), slack
    )


def check_slack(changes: str, slack: int) -> None:
    """A makespan slack is only meaningful with ``--changes min``."""
    if slack and changes != "min":
        raise BadInput("a makespan slack only trades makespan for fewer changes: add --changes min")


CHANGES = click.option(
    "--changes",
    type=click.Choice(["any", "min"]),
    default="any",
    show_default=True,
    help="After an event: any optimal plan, or the one changing the fewest old agents' paths and plans.",
)
SLACK = click.option(
    "--makespan-slack",
    "slack",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    help="With --changes min: allow up to N steps above the optimal makespan for fewer changes.",
)


def memory_limit_option(help_text: str) -> Callable[[F], F]:
    """``--memory-limit MIB``, by default half of the machine's memory."""
    return click.option(
        "--memory-limit",
        type=click.IntRange(min=1),
        default=default_memory_limit_mib,
        show_default="half of the machine's memory",
        help=help_text,
    )


def _stage_line(rec: StageRecord) -> str:
    head = f"stage {rec.stage} at time {rec.time} ({rec.label}): {rec.status}"
    if rec.status != Status.OK:
        return f"{head}: {rec.message}" if rec.message else head
    extra = ""
    if rec.plan_changes is not None:
        extra = f", {rec.plan_changes} plan / {rec.path_changes} path changes"
    return (
        f"{head}, makespan {rec.makespan}{extra}, "
        f"ground {rec.ground_s:.2f} s, solve {rec.solve_s:.2f} s, total {rec.total_s:.2f} s"
    )


def _write_json(path: Path, data: Any) -> None:

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")


@main.command("solve")
@click.argument("instance_path", metavar="INSTANCE", type=FILE)
@click.option(
    "--method",
    type=click.Choice(["replan", "revise", "tunnels"]),
    default="replan",
    show_default=True,
    help="The D-MAPF method: Replan-All, Revise-and-Augment, Revise-and-Augment-in-Tunnels.",
)
@click.option(
    "--tunnels",
    "tunnel_impl",
    type=click.Choice(["tg", "tc"]),
    default="tg",
    show_default=True,
    help="Tunnels in the generate rules (tg) or as forbidden-location constraints (tc).",
)
@click.option("--width", type=int, default=0, show_default=True, help="Tunnel width W.")
@click.option(
    "--tunnel-metric",
    type=click.Choice(["manhattan", "graph"]),
    default="manhattan",
    show_default=True,
    help="Tunnel width as Manhattan distance (the paper) or grid-graph distance (the authors' code).",
)
@click.option(
    "--encoding",
    type=click.Choice(["fast", "paper"]),
    default="fast",
    show_default=True,
    help="dmapf's encoding, or the paper's appendix listing.",
)
@CHANGES
@SLACK
@click.option(
    "--timeout",
    type=click.FloatRange(min=0),
    help="Seconds for the whole command, start-up included; at the limit a stage answers with "
    "the best plan it knows.",
)
@click.option("--stage-timeout", type=click.FloatRange(min=0), help="Seconds for each stage.")
@memory_limit_option("MiB the process may use; a grounding that would exceed it is not started.")
@click.option("--max-horizon", type=click.IntRange(min=0), help="Give up beyond this makespan.")
@click.option("-o", "--output", type=FILE, help="Write the executed trajectory (plan JSON).")
@click.option("--stats", "stats_path", type=FILE, help="Write one JSON record per stage.")
@click.option(
    "--trace",
    "trace_dir",
    type=click.Path(file_okay=False, path_type=Path),
    help="Write DIR/stage-N.json: the whole plan of every stage.",
)
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
@friendly
def solve_command(
    instance_path: Path,
    method: str,
    tunnel_impl: str,
    width: int,
    tunnel_metric: str,
    encoding: str,
    changes: str,
    slack: int,
    timeout: float | None,
    stage_timeout: float | None,
    memory_limit: int,
    max_horizon: int | None,
    output: Path | None,
    stats_path: Path | None,
    trace_dir: Path | None,
    force: bool,
) -> None:
    """Run the online framework on INSTANCE: the initial MAPF plan, then each event in order.

    A stage stopped by a limit answers with the best plan it knows, marked not optimal (one line
    on stderr). Exits 0 when every stage has a plan, 1 when a stage is unsolvable or has none by
    its limit (the stages solved so far are still printed and written to --stats and --trace),
    2 on bad input.
    """
    from dmapf.io import load_instance
    from dmapf.online import OnlineRun

    spec = _method_spec(method, tunnel_impl, width, tunnel_metric, changes, slack)
    for p in (output, stats_path):
        if p is not None and p.resolve() == instance_path.resolve():
            raise BadInput("would overwrite the instance file", source=str(p))
        refuse_overwrite(p, force)
    if trace_dir is not None and not force and any(trace_dir.glob("stage-*.json")):
        raise BadInput("holds stage files already; pass --force to overwrite them", source=str(trace_dir))
    instance = load_instance(instance_path)
    limit = None if timeout is None else time.monotonic() + time_left(timeout, reserve=0.0)
    runner: list[OnlineRun] = []  # the run, once it exists

    def answer_now(why: str) -> int:  # the watchdog's answer, while the run may still be working
        if not runner:
            click.echo(f"dmapf: timeout: {why}, before the first stage began", err=True)
            return EXIT_NEGATIVE
        return _answer(runner[0].answer_now(why), instance, output, stats_path, trace_dir)

    def work() -> None:  # in the run's thread, watched (cli/watchdog.py)
        runner.append(
            OnlineRun(
                instance,
                method=spec,
                encoding=encoding,
                timeout=None if timeout is None else time_left(timeout),
                stage_timeout=stage_timeout,
                memory_limit_mib=memory_limit,
                max_horizon=max_horizon,
            )
        )
        runner[0].start()
        runner[0].replay()

    watchdog = Watchdog(answer_now, limit, memory_limit * MIB, lambda: runner[0] if runner else None)
    try:
        watchdog.run(work)
    except BadInput as exc:  # an event the executed plan cannot honour: name the file it came from
        raise exc.located(source=str(instance_path)) from None
    code = _answer(runner[0].result(), instance, output, stats_path, trace_dir)
    if watchdog.abandoned:  # a thread is still inside clingo: end without waiting for it
        watchdog.exit(code)
    end_process(code)  # the answer is out: not a wait for clingo to free its ground programs
    if code != EXIT_OK:
        sys.exit(code)


def _answer(
    result: RunResult,
    instance: Instance,
    output: Path | None,
    stats_path: Path | None,
    trace_dir: Path | None,
) -> int:
    """Print the stages and the costs, write the files asked for; the exit code."""
    from dmapf.io import dump_plan

    for rec in result.stages:
        click.echo(_stage_line(rec))
    if stats_path is not None:
        _write_json(stats_path, [r.as_dict() for r in result.stages])
    if trace_dir is not None:
        from dmapf.costs import plan_costs

        goals = {a.id: a.goal for a in instance.all_agents().values()}
        for n, plan in enumerate(result.stage_plans):
            trace_dir.mkdir(parents=True, exist_ok=True)
            dump_plan(
                plan,
                trace_dir / f"stage-{n}.json",
                plan_costs(plan, goals, set(instance.timeline.leave_time)),
            )
    if result.plan is None or result.costs is None:
        click.echo(f"dmapf: {result.status.value}: {result.message}", err=True)
        return EXIT_NEGATIVE
    if output is not None:
        output.parent.mkdir(parents=True, exist_ok=True)
        dump_plan(result.plan, output, result.costs)
    c = result.costs
    click.echo(f"solved: makespan {c.makespan}, soc {c.soc}, sop {c.sop} ({len(result.plan)} agents)")
    return EXIT_OK


@main.command("demo")
@click.option(
    "-o",
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("out/demo"),
    show_default=True,
    help="Where to write plans and pictures.",
)
@friendly
def demo_command(out_dir: Path) -> None:
    """Solve the shipped warehouse example with every method, validate, and draw the replanning."""
    from dmapf.demo import describe, example_instance, run_demo, table_header, table_line

    instance, where = example_instance()
    click.echo(describe(instance, where))
    click.echo(table_header())
    for row in run_demo(instance, out_dir):
        click.echo(table_line(row))
    click.echo(f"plans, replan.gif and replan.html written to {out_dir}/")
    click.echo(
        "the same example as a service: `dmapf serve --data dmapf-data`, then the dashboard at "
        "http://127.0.0.1:8000/ (README, 'The service', has a curl session)"
    )
