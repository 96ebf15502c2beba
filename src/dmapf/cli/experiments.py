"""The paper's evaluation: `import-tplp`, `generate`, `experiment`, `pareto`, `report` and `bench`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from dmapf.cli.app import DIR, FILE, friendly, main, refuse_overwrite
from dmapf.cli.solve import CHANGES, SLACK, check_slack, memory_limit_option
from dmapf.errors import BadInput

if TYPE_CHECKING:  # the commands import what they use when they run, so that `--help` is quick
    from dmapf.model import Instance

# --- experiments (dmapf.experiments) -------------------------------------------------------------


DATA_DIR = click.option(
    "--data-dir",
    type=click.Path(file_okay=False, exists=True, path_type=Path),
    help="Benchmark data folder (dmapf-tplp2025/, movingai/) instead of $DMAPF_DATA or the packaged one.",
)


@main.command("import-tplp")
@click.argument("path", metavar="PATH", type=DIR)
@click.option("-o", "--output", "out_dir", type=DIR, required=True, help="Folder for the instance files.")
@click.option("--force", is_flag=True, help="Overwrite existing instance files.")
@friendly
def import_tplp_command(path: Path, out_dir: Path, force: bool) -> None:
    """Convert the authors' TPLP 2025 files under PATH (all, one group, or MAPF_benchmarks).

    Writes exp1/gG-base1.yaml, gG-base2.yaml, gG-instanceN.yaml, exp2/MAP-iI-base.yaml,
    exp2/MAP-iI-inputK.yaml and manifest.json under the output folder.
    """
    from dmapf.io.tplp import convert

    done = convert(path, out_dir, force)
    for note in done.notes:
        click.echo(f"dmapf: note: {note}", err=True)
    counts: dict[str, int] = {}
    for c in done.items:
        kind = f"{c.entry.experiment} {'bases' if c.entry.is_base else 'instances'}"
        counts[kind] = counts.get(kind, 0) + 1
    click.echo(", ".join(f"{n} {k}" for k, n in sorted(counts.items())) + f" written to {out_dir}")


@main.command("generate")
@click.argument("experiment_name", metavar="exp1|exp2", type=click.Choice(["exp1", "exp2"]))
@click.option("-o", "--output", "out_dir", type=DIR, required=True, help="Folder for the instance files.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the random generator.")
@click.option("--size", type=click.IntRange(min=2), default=20, show_default=True, help="Grid side N.")
@click.option(
    "--agents-scale",
    type=click.FloatRange(min=0, min_open=True),
    default=1.0,
    show_default=True,
    help="Scale every agent count (small test setups).",
)
@click.option(
    "--scaling",
    type=click.Choice(["crop", "nearest", "majority", "any"]),
    default="crop",
    show_default=True,
    help="exp2: how the 32x32 maps become NxN.",
)
@click.option("--force", is_flag=True, help="Overwrite existing instance files.")
@DATA_DIR
@friendly
def generate_command(
    experiment_name: str,
    out_dir: Path,
    seed: int,
    size: int,
    agents_scale: float,
    scaling: str,
    force: bool,
    data_dir: Path | None,
) -> None:
    """Generate instances like the paper's experiment 1 (empty grids) or 2 (maps with obstacles)."""
    from dmapf.data import MOVINGAI, benchmark_folder
    from dmapf.experiments.generators import generate

    movingai = benchmark_folder(MOVINGAI, data_dir) if experiment_name == "exp2" else None
    entries = generate(experiment_name, out_dir, seed, size, agents_scale, scaling, force, movingai)
    mine = [e for e in entries if e.experiment == experiment_name]
    bases = sum(1 for e in mine if e.is_base)
    click.echo(f"{len(mine) - bases} instances and {bases} bases written to {out_dir}")


@main.command("experiment")
@click.argument("experiment_name", metavar="exp1|exp2", type=click.Choice(["exp1", "exp2"]))
@click.option(
    "--methods",
    help="Comma list: Replan, R&A, TG_W0, TG_W2, TG_W5, TG_W20, TC_W0, ... (default: the paper's table).",
)
@click.option("--limit", type=click.IntRange(min=1), help="Instances per setup (exp1) or map (exp2).")
@click.option(
    "--timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=200.0,
    show_default=True,
    help="Seconds per run.",
)
@click.option("--encoding", type=click.Choice(["fast", "paper"]), default="fast", show_default=True)
@CHANGES
@SLACK
@click.option("--workers", type=click.IntRange(min=1), help="Local worker processes (default: cores).")
@click.option("--scheduler", metavar="ADDRESS", help="Run on this Dask distributed scheduler.")
@click.option(
    "--out", "out_dir", type=DIR, default=Path("results"), show_default=True, help="Results folder."
)
@click.option(
    "--source",
    type=click.Choice(["tplp", "generated"]),
    default="tplp",
    show_default=True,
    help="The authors' instances, or generated ones.",
)
@click.option("--instances", type=DIR, help="A folder of converted or generated instances (manifest.json).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed for generated instances.")
@click.option(
    "--size", type=click.IntRange(min=2), default=20, show_default=True, help="Generated grid side."
)
@click.option(
    "--agents-scale",
    type=click.FloatRange(min=0, min_open=True),
    default=1.0,
    show_default=True,
    help="Scale generated agent counts.",
)
@click.option("--no-progress", is_flag=True, help="No progress bar.")
@DATA_DIR
@friendly
def experiment_command(
    experiment_name: str,
    methods: str | None,
    limit: int | None,
    timeout: float,
    encoding: str,
    changes: str,
    slack: int,
    workers: int | None,
    scheduler: str | None,
    out_dir: Path,
    source: str,
    instances: Path | None,
    seed: int,
    size: int,
    agents_scale: float,
    no_progress: bool,
    data_dir: Path | None,
) -> None:
    """Run the paper's methods on experiment exp1 or exp2; resumes from OUT/results.jsonl, then reports."""
    from dmapf.experiments.runner import experiment
    from dmapf.experiments.selection import comma_list

    chosen = comma_list(methods) or None
    check_slack(changes, slack)
    if changes == "min":  # the same methods with the suffix of --changes min (MethodSpec.label)
        from dmapf.experiments.paper import DEFAULT_METHODS
        from dmapf.methods.spec import Changes, changes_suffix

        suffix = changes_suffix(Changes.MIN, slack)
        chosen = [m if "+" in m else m + suffix for m in chosen or DEFAULT_METHODS[experiment_name]]
    ran = experiment(
        experiment_name,
        out_dir,
        chosen,
        limit=limit,
        timeout=timeout,
        encoding=encoding,
        workers=workers,
        scheduler=scheduler,
        source=source,
        instances=instances,
        seed=seed,
        size=size,
        scale=agents_scale,
        progress=not no_progress,
        notify=lambda m: click.echo(f"dmapf: {m}", err=True),
        data_dir=data_dir,
    )
    click.echo(f"{ran} runs made; report in {out_dir / 'report.md'}")


@main.command("pareto")
@click.argument("instance_path", metavar="INSTANCE", type=FILE)
@click.option(
    "--max-slack",
    type=click.IntRange(min=0),
    default=3,
    show_default=True,
    help="The front's makespan slacks: 0..N.",
)
@click.option(
    "--front-method",
    default="Replan",
    show_default=True,
    help="The method of the front's runs (a paper's name: Replan, R&A, TC_W0, ...).",
)
@click.option(
    "--plot",
    "plot_path",
    type=FILE,
    default=Path("pareto.png"),
    show_default=True,
    help="Where to write the plot (PNG).",
)
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), help="Seconds per run.")
@click.option("--force", is_flag=True, help="Overwrite an existing plot.")
@friendly
def pareto_command(
    instance_path: Path,
    max_slack: int,
    front_method: str,
    plot_path: Path,
    timeout: float | None,
    force: bool,
) -> None:
    """Per stage of INSTANCE, the Pareto front of (makespan, changed paths, changed plans) for
    --changes min with makespan slack 0..N, and the paper's methods beside it; writes a plot."""
    from dmapf.experiments.paper import method_spec
    from dmapf.experiments.pareto import lines, pareto, plot
    from dmapf.io import load_instance

    base = method_spec(front_method)
    refuse_overwrite(plot_path, force)
    instance = load_instance(instance_path)
    if not instance.events:
        raise BadInput("has no events: the front compares the stages after events", source=str(instance_path))
    try:
        stages = pareto(instance, max_slack, base, timeout=timeout)
    except BadInput as exc:
        raise exc.located(source=str(instance_path)) from None
    for line in lines(stages):
        click.echo(line)
    plot(stages, plot_path)
    click.echo(f"plot written to {plot_path}")


@main.command("report")
@click.argument("out_dir", metavar="DIR", type=DIR)
@friendly
def report_command(out_dir: Path) -> None:
    """Write DIR/report.md, DIR/times.png and DIR/times.svg from DIR/results.jsonl."""
    from dmapf.experiments.report import write_report

    click.echo(str(write_report(out_dir)))


@main.group("bench")
def bench_group() -> None:
    """Benchmarks: the paper and fast encodings side by side, as markdown tables (stdout)."""


def _tplp_dir(path: Path | None, data_dir: Path | None) -> Path:
    """The authors' folder: ``--tplp`` when given, else the one of the benchmark data in use."""
    from dmapf.data import TPLP2025, benchmark_folder

    if path is None:
        return benchmark_folder(TPLP2025, data_dir)
    if not path.is_dir():
        raise BadInput("the authors' instances are not found here", source="--tplp")
    return path


def _tplp_bases(tplp: Path | None, data_dir: Path | None, groups: str) -> list[tuple[str, Instance]]:
    """The authors' experiment-1 bases of ``groups``, converted: (file stem, instance) each."""
    from dmapf.experiments.selection import converted_exp1, exp1_files
    from dmapf.io import load_instance

    with converted_exp1(_tplp_dir(tplp, data_dir), "base") as converted:
        return [(p.stem, load_instance(p)) for p in exp1_files(converted, groups)]


TPLP_DIR = click.option(
    "--tplp", type=click.Path(file_okay=False, path_type=Path), help="The authors' folder."
)
BASE_GROUPS = click.option(
    "--groups", default="1,2,3,4,5", show_default=True, help="Empty-grid groups (bases)."
)
RUN_TIMEOUT = click.option("--timeout", type=float, default=200.0, show_default=True, help="Seconds per run.")


@bench_group.command("mapf")
@TPLP_DIR
@BASE_GROUPS
@click.option(
    "--maps",
    default="random-32-32-10,random-32-32-20,room-32-32-4,maze-32-32-2",
    show_default=True,
    help="MovingAI maps (full size) for the N-agent series.",
)
@click.option("--start", type=int, default=10, show_default=True, help="First N of the series.")
@click.option("--step", type=int, default=10, show_default=True, help="N grows by this much.")
@click.option("--stop", type=int, default=200, show_default=True, help="Largest N tried.")
@click.option("--limit", type=float, default=60.0, show_default=True, help="Seconds per series run.")
@click.option("--base-timeout", type=float, default=200.0, show_default=True, help="Seconds per base run.")
@click.option(
    "--paper-up-to",
    type=int,
    default=30,
    show_default=True,
    help="Run the paper encoding on the series only up to this N.",
)
@DATA_DIR
@friendly
def bench_mapf_command(
    tplp: Path | None,
    groups: str,
    maps: str,
    start: int,
    step: int,
    stop: int,
    limit: float,
    base_timeout: float,
    paper_up_to: int,
    data_dir: Path | None,
) -> None:
    """Stage 0 (MAPF) with both encodings: the authors' bases, then MovingAI N-agent series."""
    from dmapf.data import MOVINGAI, benchmark_folder
    from dmapf.experiments.bench import compare, header, line, movingai_series, summary
    from dmapf.experiments.selection import comma_list
    from dmapf.methods.spec import MethodSpec

    rows = []
    click.echo("## Empty 20x20 grid: the authors' Base-1 and Base-2 (stage 0)\n")
    for text in header():
        click.echo(text)
    if comma_list(groups):  # no group: no need for the authors' files
        for name, inst in _tplp_bases(tplp, data_dir, groups):
            for row in compare(name, inst, MethodSpec(), base_timeout, initial_only=True):
                rows.append(row)
                click.echo(line(row))
    click.echo(f"\n{summary(rows)}\n")
    movingai = benchmark_folder(MOVINGAI, data_dir)
    for name in comma_list(maps):
        click.echo(f"## {name}: first N agents of {name}-random-1.scen, limit {limit:.0f} s\n")
        for text in header():
            click.echo(text)
        series = movingai_series(
            movingai / "maps" / f"{name}.map",
            movingai / "scen" / f"{name}-random-1.scen",
            start=start,
            step=step,
            limit=limit,
            stop=stop,
            paper_up_to=paper_up_to,
        )
        for row in series:
            click.echo(line(row))
        click.echo("")


@bench_group.command("dmapf")
@TPLP_DIR
@click.option("--groups", default="1", show_default=True, help="Empty-grid groups.")
@click.option("--methods", default="Replan,R&A,TG_W0,TC_W0", show_default=True)
@click.option("--instances", default="1,2,3,4,5", show_default=True, help="Instance numbers (setups).")
@RUN_TIMEOUT
@DATA_DIR
@friendly
def bench_dmapf_command(
    tplp: Path | None, groups: str, methods: str, instances: str, timeout: float, data_dir: Path | None
) -> None:
    """Every stage of the authors' experiment-1 instances: each method against its paper formulation."""
    from dmapf.experiments.bench import compare, header, line, summary
    from dmapf.experiments.selection import converted_exp1, exp1_files, method_specs
    from dmapf.io import load_instance

    specs = method_specs(methods)
    rows = []
    with converted_exp1(_tplp_dir(tplp, data_dir), "instance") as converted:
        for text in header():
            click.echo(text)
        for p in exp1_files(converted, groups, instances):
            inst = load_instance(p)
            for spec in specs:
                for row in compare(p.stem, inst, spec, timeout):
                    rows.append(row)
                    click.echo(line(row))
    click.echo(f"\n{summary(rows)}")


@bench_group.command("config")
@TPLP_DIR
@BASE_GROUPS
@click.option(
    "--configurations",
    default="auto,frumpy,jumpy,tweety,handy,crafty,trendy",
    show_default=True,
    help="clingo --configuration values.",
)
@RUN_TIMEOUT
@DATA_DIR
@friendly
def bench_config_command(
    tplp: Path | None, groups: str, configurations: str, timeout: float, data_dir: Path | None
) -> None:
    """The fast encoding's stage 0 on the authors' bases under each clingo configuration."""
    from dmapf.experiments.bench import configurations_table
    from dmapf.experiments.selection import comma_list

    bases = _tplp_bases(tplp, data_dir, groups)
    for text in configurations_table(bases, comma_list(configurations), timeout):
        click.echo(text)


def _movingai_maps(names: list[str], data_dir: Path | None) -> Path:
    """The MovingAI folder, once each map of ``names`` is known to be in it (BadInput if not)."""
    from dmapf.data import MOVINGAI, benchmark_folder
    from dmapf.experiments.deadlines import scenario_paths

    movingai = benchmark_folder(MOVINGAI, data_dir)
    for name in names:
        map_path, _ = scenario_paths(movingai, name)
        if not map_path.is_file():
            raise BadInput(f"no MovingAI map {map_path.name} in {map_path.parent}", source="--cases")
    return movingai


# The cases of issue 12: 20 % more agents than the largest N solved (proven) within 60 s at the
# last scale measurement (280 / 180 / 100 / 100), on each map's random-1 scenario.
DEADLINE_CASES = "random-32-32-10=336,random-32-32-20=216,room-32-32-4=120,maze-32-32-2=120"


@bench_group.command("deadlines")
@click.option(
    "--cases",
    default=DEADLINE_CASES,
    show_default=True,
    help="MAP=N,...: the first N agents of MAP-random-1.scen (MovingAI maps).",
)
@click.option("--timeouts", default="10,30", show_default=True, help="The --timeout values, in seconds.")
@memory_limit_option("The --memory-limit of each command, in MiB.")
@DATA_DIR
@friendly
def bench_deadlines_command(cases: str, timeouts: str, memory_limit: int, data_dir: Path | None) -> None:
    """`dmapf solve --timeout T` as a user runs it: wall time past the limit, peak memory, the answer."""
    import tempfile

    from dmapf.experiments import deadlines
    from dmapf.experiments.selection import comma_list

    try:
        limits = [float(t) for t in comma_list(timeouts)]
        todo = deadlines.parse_cases(cases, limits)
    except ValueError as exc:
        raise BadInput(str(exc), source="--cases / --timeouts") from None
    movingai = _movingai_maps([case.name for case in todo], data_dir)
    for text in deadlines.header():
        click.echo(text)
    rows = []
    with tempfile.TemporaryDirectory(prefix="dmapf-deadlines-") as work:
        for case in todo:
            rows.append(deadlines.run_case(case, movingai, Path(work), memory_limit))
            click.echo(deadlines.line(rows[-1]))
    click.echo(f"\n{deadlines.summary(rows, memory_limit)}")


# The cases of issue 12: the largest N solved (proven) within 60 s at the last scale measurement
# (280 / 180 / 100 / 100), on each map's random-1 scenario.
JOIN_CASES = "random-32-32-10=280,random-32-32-20=180,room-32-32-4=100,maze-32-32-2=100"


@bench_group.command("joins")
@click.option(
    "--cases",
    default=JOIN_CASES,
    show_default=True,
    help="MAP=N,...: the first N agents of MAP-random-1.scen (MovingAI maps) at stage 0.",
)
@click.option(
    "--share",
    type=click.FloatRange(min=0, min_open=True),
    default=0.1,
    show_default=True,
    help="The agents joining, as a share of N (at least one): the scenario's next rows.",
)
@click.option("--at", "at", type=click.IntRange(min=1), default=5, show_default=True, help="When they join.")
@click.option("--methods", default="Replan,TC_W0", show_default=True, help="The paper's column names.")
@click.option(
    "--timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=120.0,
    show_default=True,
    help="The --timeout of each command, in seconds.",
)
@DATA_DIR
@friendly
def bench_joins_command(
    cases: str, share: float, at: int, methods: str, timeout: float, data_dir: Path | None
) -> None:
    """MAPF on the first N agents, then more joining: each method's re-planning time (target 5 s)."""
    import tempfile

    from dmapf.experiments import joins
    from dmapf.experiments.selection import method_specs

    try:
        todo = joins.parse_cases(cases, share, at)
    except ValueError as exc:
        raise BadInput(str(exc), source="--cases") from None
    specs = method_specs(methods)
    movingai = _movingai_maps([case.name for case in todo], data_dir)
    for text in joins.header():
        click.echo(text)
    rows = []
    with tempfile.TemporaryDirectory(prefix="dmapf-joins-") as work:
        for case in todo:
            for spec in specs:
                rows.append(joins.run_case(case, spec, movingai, Path(work), timeout))
                click.echo(joins.line(rows[-1]))
    click.echo(f"\n{joins.summary(rows)}")
