"""The file commands of the CLI: `dmapf instance` and `dmapf export`, invoked as a user would."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml
from click.testing import CliRunner, Result

from dmapf.cli import main
from dmapf.io import load_instance, read_map


def run(*args: str | Path) -> Result:
    return CliRunner().invoke(main, [str(a) for a in args])


def assert_bad_input(result: Result, *words: str) -> None:
    """Exit 2 with one line on stderr holding ``words``, and no traceback."""
    assert result.exit_code == 2, result.output
    assert result.stderr.count("\n") == 1, result.stderr
    assert "Traceback" not in result.output
    for word in words:
        assert word in result.stderr, result.stderr


def test_instance_to_stdout(assets: Path) -> None:
    result = run("instance", assets / "tiny.map", assets / "tiny.scen", "-k", "2")
    assert result.exit_code == 0, result.output
    data = yaml.safe_load(result.stdout)
    assert [a["id"] for a in data["agents"]] == [1, 2]
    assert Path(data["map"]).resolve() == (assets / "tiny.map").resolve()


def test_instance_to_file_and_overwrite(assets: Path, tmp_path: Path) -> None:
    out = tmp_path / "i.yaml"
    assert run("instance", assets / "tiny.map", assets / "tiny.scen", "-k", "3", "-o", out).exit_code == 0
    inst = load_instance(out)
    assert len(inst.agents) == 3
    assert inst.grid == read_map(assets / "tiny.map")

    again = run("instance", assets / "tiny.map", assets / "tiny.scen", "-k", "1", "-o", out)
    assert_bad_input(again, str(out), "exists; pass --force")
    assert len(load_instance(out).agents) == 3

    forced = run("instance", assets / "tiny.map", assets / "tiny.scen", "-k", "1", "-o", out, "--force")
    assert forced.exit_code == 0
    assert len(load_instance(out).agents) == 1


def test_instance_json(assets: Path, tmp_path: Path) -> None:
    out = tmp_path / "i.json"
    assert run("instance", assets / "tiny.map", assets / "tiny.scen", "-k", "2", "-o", out).exit_code == 0
    assert load_instance(out).map_path is not None


def test_instance_bad_inputs(assets: Path, tmp_path: Path) -> None:
    assert_bad_input(
        run("instance", assets / "tiny.map", assets / "tiny.scen", "-k", "9"), "tiny.scen", "only 3 rows"
    )
    assert_bad_input(
        run("instance", tmp_path / "no.map", assets / "tiny.scen", "-k", "1"), "no.map", "no such file"
    )
    assert_bad_input(run("instance", assets / "tiny.scen", assets / "tiny.scen", "-k", "1"), "line 1")


def test_export(assets: Path, tmp_path: Path) -> None:
    out = tmp_path / "viz.txt"
    result = run("export", assets / "tiny.yaml", assets / "tiny-plan.json", "-o", out)
    assert result.exit_code == 0, result.output
    lines = out.read_text().splitlines()
    assert lines[1] == "map_file=tiny.map"
    assert lines[-1] == "5:(3,2),(0,2),(0,0),"
    assert not (tmp_path / "viz.map").exists()  # the instance names a map already
    assert_bad_input(run("export", assets / "tiny.yaml", assets / "tiny-plan.json", "-o", out), "exists")
    assert run("export", assets / "tiny.yaml", assets / "tiny-plan.json", "-o", out, "--force").exit_code == 0


def test_export_inline_grid_writes_the_map(tmp_path: Path) -> None:
    inst = tmp_path / "i.yaml"
    inst.write_text('grid: {rows: ["..", "@."]}\nagents: [{id: 1, start: [0, 0], goal: [1, 1]}]\n')
    plan = tmp_path / "p.json"
    plan.write_text('{"agents": [{"id": 1, "start_time": 0, "path": [[0, 0], [1, 0], [1, 1]]}]}')
    out = tmp_path / "viz.txt"
    assert run("export", inst, plan, "-o", out).exit_code == 0
    assert "map_file=viz.map" in out.read_text().splitlines()
    assert read_map(tmp_path / "viz.map") == load_instance(inst).grid


def test_export_bad_inputs(assets: Path, tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"agents": [{"id": 1, "start_time": 0, "path": [[0]]}]}')
    assert_bad_input(
        run("export", assets / "tiny.yaml", bad, "-o", tmp_path / "o.txt"), "bad.json", "agents[0].path[0]"
    )
    stranger = tmp_path / "stranger.json"
    stranger.write_text('{"agents": [{"id": 8, "start_time": 0, "path": [[0, 0]]}]}')
    assert_bad_input(
        run("export", assets / "tiny.yaml", stranger, "-o", tmp_path / "o.txt"), "stranger.json", "agent 8"
    )
    assert not (tmp_path / "o.txt").exists()


def test_console_script_subprocess(assets: Path, tmp_path: Path) -> None:
    """The real entry point: exit code 2 and one line, no traceback, for a missing instance."""
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "dmapf.cli",
            "export",
            str(tmp_path / "x.yaml"),
            str(assets / "tiny-plan.json"),
            "-o",
            str(tmp_path / "o.txt"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stderr == f"dmapf: error: {tmp_path / 'x.yaml'}: no such file\n"
