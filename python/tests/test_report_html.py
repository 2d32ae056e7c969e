"""out/report.html, the report as a reader opens it: one self-contained file (every figure
inline) that headless Chromium (Debian's `chromium`, a test package of scripts/setup.sh) loads
and renders, every figure decoded at its PNG's size, and a screenshot of the page."""
import pathlib
import re
import shutil
import struct
import subprocess

import pytest

from keso_asmc.paper import plots
from keso_asmc.paper.experiments import summarize
from keso_asmc.paper.report import write_scenarios

CHROMIUM = shutil.which("chromium")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]
# After load, the page's title lists each image as "complete:naturalWidth x naturalHeight".
PROBE = ("<script>window.addEventListener('load', () => { document.title = 'IMAGES ' + "
         "Array.from(document.images).map(i => i.complete + ':' + i.naturalWidth + 'x' + i.naturalHeight)"
         ".join(' '); });</script>")


@pytest.fixture(scope="module")
def report(tmp_path_factory, paper_results):
    out = tmp_path_factory.mktemp("report")
    results = paper_results
    summary = summarize(results)
    figures = plots.all_figures(results, summary, out)
    write_scenarios({"calibrated": summary}, {"calibrated": figures}, out)
    # Every image of the report (the calibration's history too, when it is there).
    images = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", (out / "report.md").read_text())
    assert set(figures.values()) <= set(images)
    return out, images


def chromium(tmp_path, *args):
    if CHROMIUM is None:
        pytest.skip("Debian's chromium is not installed (scripts/setup.sh installs it with the test packages)")
    profile = tmp_path / "profile"  # a new user-data-dir: nothing of another session
    return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, text=True, timeout=120)


def test_the_html_report_is_self_contained(report):
    out, figures = report
    html = (out / "report.html").read_text()
    sources = re.findall(r'<img[^>]* src="([^"]+)"', html)
    assert len(sources) == len(figures) >= 6
    assert all(s.startswith("data:image/png;base64,") for s in sources), "a figure is not inline"
    assert "<table>" in html  # the Markdown tables became HTML tables


def test_chromium_renders_every_figure_and_takes_a_screenshot(report, tmp_path):
    out, figures = report
    page = tmp_path / "probe.html"
    shutil.copy(out / "report.html", page)
    page.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    dom = chromium(tmp_path, "--virtual-time-budget=10000", "--dump-dom", page.as_uri())
    assert dom.returncode == 0, dom.stderr[-2000:]
    title = re.search(r"<title>IMAGES ([^<]*)</title>", dom.stdout)
    assert title, dom.stdout[:500]
    rendered = title.group(1).split()
    sizes = []
    for name in figures:
        head = (out / name).read_bytes()[16:24]
        sizes.append("%dx%d" % struct.unpack(">II", head))
    assert len(rendered) == len(figures)
    for state in rendered:
        complete, size = state.split(":")
        assert complete == "true" and not size.startswith("0x"), rendered
    assert sorted(s.split(":")[1] for s in rendered) == sorted(sizes)

    shot = tmp_path / "report.png"
    r = chromium(tmp_path, f"--screenshot={shot}", "--window-size=1280,2000", (out / "report.html").as_uri())
    assert r.returncode == 0, r.stderr[-2000:]
    width, height = struct.unpack(">II", shot.read_bytes()[16:24])
    assert (width, height) == (1280, 2000)
