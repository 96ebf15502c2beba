"""The HTML viewer opened in headless Chromium and driven, without any browser-automation library.

Two ways in, both plain Chromium command lines:

- ``--screenshot`` of ``viewer.html#t=T``: the viewer reads its first time from the URL hash, so
  screenshots at two times must differ (and neither may be blank);
- ``--dump-dom`` of ``viewer.html#selftest=1``: the page drives its own controls with real DOM
  events (slider input, step buttons, a tunnel toggle, a violation click, play/pause), compares
  what the canvas shows, and writes the outcome into ``document.title``, which the dump shows.

Chromium is Debian's ``chromium``; when it is missing and the tests run as root it is installed
with apt-get once per session, otherwise the tests are skipped saying why.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from PIL import Image, ImageChops, ImageStat

from dmapf.render import Stage, render_html
from test_render import big_case, invalid_plan, tiny

pytestmark = pytest.mark.browser

NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def _find() -> str | None:
    return next((p for p in map(shutil.which, NAMES) if p), None)


@pytest.fixture(scope="session")
def chromium() -> str:
    exe = _find()
    if exe is None:
        if os.geteuid() != 0:
            pytest.skip("headless Chromium is not installed (apt-get install chromium needs root)")
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        for cmd in (
            ["apt-get", "update"],
            ["apt-get", "install", "-y", "--no-install-recommends", "chromium"],
        ):
            done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=1200, check=False)
            if done.returncode != 0:
                pytest.skip(f"could not install Chromium: {' '.join(cmd)}: {done.stderr.strip()[-300:]}")
        exe = _find()
        if exe is None:
            pytest.skip("apt-get installed chromium but no chromium executable is on PATH")
    return exe


def run_chromium(exe: str, profile: Path, url: str, *extra: str) -> str:
    cmd = [
        exe,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
        "--window-size=800,800",
        *extra,
        url,
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def screenshot(exe: str, tmp_path: Path, page: Path, fragment: str, name: str) -> Image.Image:
    out = tmp_path / f"{name}.png"
    run_chromium(exe, tmp_path / f"profile-{name}", f"{page.as_uri()}#{fragment}", f"--screenshot={out}")
    with Image.open(out) as img:
        return img.convert("RGB")


def selftest(exe: str, tmp_path: Path, page: Path, fragment: str = "") -> tuple[str, str]:
    """The page's title after its self-test, and the whole DOM."""
    dom = run_chromium(
        exe,
        tmp_path / "profile-dom",
        f"{page.as_uri()}#selftest=1{fragment}",
        "--virtual-time-budget=2000",
        "--dump-dom",
    )
    start, end = dom.find("<title>"), dom.find("</title>")
    assert start >= 0, dom[:500]
    return dom[start + len("<title>") : end], dom


def test_screenshots_at_two_times_differ(chromium: str, tmp_path: Path) -> None:
    inst, plan = tiny()
    page = tmp_path / "viewer.html"
    render_html(inst, plan, page)
    early = screenshot(chromium, tmp_path, page, "t=0", "t0")
    late = screenshot(chromium, tmp_path, page, "t=3", "t3")
    again = screenshot(chromium, tmp_path, page, "t=3", "t3-again")
    assert early.size == late.size == (800, 800)
    for img in (early, late):
        assert max(ImageStat.Stat(img).var) > 100  # the canvas drew something
    assert ImageChops.difference(early, late).getbbox() is not None
    assert ImageChops.difference(late, again).getbbox() is None  # the hash, not chance, decides


def test_selftest_drives_slider_steps_tunnels_and_play(chromium: str, tmp_path: Path) -> None:
    inst, plan = tiny()
    page = tmp_path / "viewer.html"
    render_html(inst, plan, page, width=1, stages=[Stage(0, 0), Stage(1, 2)])
    title, dom = selftest(chromium, tmp_path, page, "&t=1")
    assert title.startswith("selftest ok"), title
    assert dom.count('class="mark"') == 2  # the stages on the slider
    for check in ("slider=1", "step=1", "tunnel=1", "play=1", "pause=1"):
        assert check in title


def test_selftest_jumps_to_a_violation(chromium: str, tmp_path: Path) -> None:
    inst, _ = tiny()
    page = tmp_path / "viewer.html"
    assert render_html(inst, invalid_plan(), page)
    title, dom = selftest(chromium, tmp_path, page)
    assert title.startswith("selftest ok"), title
    assert "violation=1" in title
    assert dom.count('<li class="') + dom.count("<li>") >= 2  # both violations listed


def test_a_large_plan_loads_and_passes_the_selftest(chromium: str, tmp_path: Path) -> None:
    inst, plan = big_case()
    page = tmp_path / "big.html"
    render_html(inst, plan, page, width=2)
    title, _ = selftest(chromium, tmp_path, page, "&t=30&tunnels=all")
    assert title.startswith("selftest ok"), title
