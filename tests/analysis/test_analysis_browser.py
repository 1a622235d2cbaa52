"""Open the report in headless Chromium (Debian's chromium package) and check that every
image on the page decoded and that the "What was run" and "What it found" blocks hold the
study's values."""

import html
import re
import shutil
import subprocess

import pytest
from analysis_fixtures import (
    add_family_study,
    add_study_with_runs,
    add_test_function_study,
    write_run,
    write_unconfined_run,
)

from porofilm.analysis.findings import format_number

from porofilm.analysis.report import build_report
from porofilm.analysis.run_results import read_run
from porofilm.analysis.trace import load_study

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install chromium)")


def dumped_dom(page, profile) -> str:
    command = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
               "--no-first-run", "--disable-background-networking", "--disable-component-update",
               "--disable-sync", f"--user-data-dir={profile}", "--virtual-time-budget=10000",
               "--dump-dom", page.as_uri()]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, check=True).stdout


def dumped_marker(page, profile) -> str:
    dom = dumped_dom(page, profile)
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


def block_text(dom: str, block_id: str) -> str:
    """The text of the <section> with ``block_id`` in the DOM Chromium rendered."""
    match = re.search(rf'<section id="{block_id}">(.*?)</section>', dom, flags=re.S)
    assert match, f"no {block_id} block on the page"
    return html.unescape(re.sub(r"<[^>]+>", " ", match.group(1)))


def test_the_blocks_hold_a_maximize_studys_values(tmp_path):
    storage = f"sqlite:///{tmp_path / 's.db'}"
    trials = [(4, 0.3, 1500, 21), (9, 0.7, 0, 22), (4, 0.3, 1300, 23), (12, 0.5, 800, 24)]
    add_study_with_runs(storage, tmp_path / "runs", "membrane-logei", trials, box_m=(30e-6, 30e-6, 50e-6),
                        steps=9000)
    reference = read_run(write_unconfined_run(tmp_path / "runs" / "unconfined_s1", seed=1, n_bio=40,
                                              box_m=(30e-6, 30e-6, 50e-6), steps=9000))
    stats = build_report([load_study(storage, "membrane-logei")], tmp_path / "report", reference_runs=[reference])
    dom = dumped_dom(tmp_path / "report" / "index.html", tmp_path / "profile")
    ran = block_text(dom, "what-was-run")
    assert "box 30 x 30 x 50 um" in ran and "9000 steps" in ran and "nutrients nufeb" in ran
    assert "scaffold contact nufeb" in ran and "z >= 37.5 um" in ran and "160 HET" in ran
    assert f"{len(trials)} trials ({len(trials)} completed, 0 failed)" in ran and "N_bio maximized" in ran
    found = block_text(dom, "what-it-found")
    best = stats["findings"]["studies"]["membrane-logei"]
    assert f"N_bio {format_number(max(t[2] for t in trials))} particles" in found
    assert f"mean {format_number(best['replicates']['mean'])}" in found
    assert f"{best['designs']['beat_unconfined']} of {best['designs']['evaluated']} designs" in found
    assert "1 of 3 designs were blocked" in found


def test_the_blocks_hold_a_minimize_studys_values(tmp_path):
    storage = f"sqlite:///{tmp_path / 's.db'}"
    values = [(3, 2.0, 40.5), (9, 2.5, 0.75), (12, 8.0, 120.25), (6, 4.0, 9.5)]
    add_test_function_study(storage, "branin-mi-logei-seed0", values)
    build_report([load_study(storage, "branin-mi-logei-seed0")], tmp_path / "report")
    dom = dumped_dom(tmp_path / "report" / "index.html", tmp_path / "profile")
    ran = block_text(dom, "what-was-run")
    assert "test function branin-mi, minimized" in ran and f"{len(values)} trials ({len(values)} completed, 0 failed)" in ran
    assert "n_unit integer in [1, 15]" in ran and "d_bar in [0, 15]" in ran
    found = block_text(dom, "what-it-found")
    n, d, best = min(values, key=lambda v: v[2])
    assert f"branin-mi value {format_number(best)} at n_unit {n}, d_bar {format_number(d)}" in found
    assert "no unconfined reference" in found and "N_bio" not in found
