"""Open the report in headless Chromium (Debian's chromium package) and check that every
image on the page decoded."""

import re
import shutil
import subprocess

import pytest
from analysis_fixtures import add_family_study, write_run

from porofilm.analysis.report import build_report
from porofilm.analysis.runs import read_run
from porofilm.analysis.trace import load_study

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install chromium)")


def dumped_marker(page, profile) -> str:
    command = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
               "--no-first-run", "--disable-background-networking", "--disable-component-update",
               "--disable-sync", f"--user-data-dir={profile}", "--virtual-time-budget=10000",
               "--dump-dom", page.as_uri()]
    dom = subprocess.run(command, capture_output=True, text=True, timeout=120, check=True).stdout
    match = re.search(r'data-images="([^"]*)"', dom)
    assert match, "the page's load script did not run"
    return match.group(1)


def test_every_figure_loads_in_chromium(tmp_path):
    storage = f"sqlite:///{tmp_path / 's.db'}"
    add_family_study(storage, "lattice-ei", "ei", seed=3, count=24)
    run = read_run(write_run(tmp_path / "run"))
    stats = build_report([load_study(storage, "lattice-ei")], tmp_path / "report", runs=[run])
    expected = len(stats["figures"]) + len(stats["run_images"])
    assert expected >= 8
    assert dumped_marker(tmp_path / "report" / "index.html", tmp_path / "profile") == f"ok {expected}/{expected}"


def test_the_check_sees_a_broken_image(tmp_path):
    from porofilm.analysis.html import CHECK_SCRIPT

    page = tmp_path / "broken.html"
    page.write_text(f"<html><head><script>{CHECK_SCRIPT}</script></head><body>"
                    "<img src='data:image/png;base64,AAAA'><img src='missing.png'></body></html>")
    assert dumped_marker(page, tmp_path / "profile") == "broken 0/2"
