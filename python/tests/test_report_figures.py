"""The report's figures, as a reader sees them: every figure of out/report.md (from a run of
the main job's `all`) is a PNG of a readable size with a caption under it, and in the
closed-loop comparison (Figs. 13-14) the difference between KESO-ASMC and KESO-SMC is visible
at the figure's scale."""
import re
import struct

import matplotlib
import pytest

matplotlib.use("Agg")

from keso_asmc.paper import plots  # noqa: E402
from keso_asmc.paper.experiments import summarize  # noqa: E402
from keso_asmc.paper.report import write_scenarios  # noqa: E402


@pytest.fixture(scope="module")
def results(paper_results):
    return paper_results


def png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", head[16:24])


def test_every_figure_of_the_report_is_a_png_with_its_caption(results, tmp_path):
    summary = summarize(results)
    figures = plots.all_figures(results, summary, tmp_path)
    assert set(figures) == set(plots.CAPTIONS), "a figure without a caption, or a caption without its figure"
    write_scenarios({"calibrated": summary}, {"calibrated": figures}, tmp_path)
    report = (tmp_path / "report.md").read_text()
    shown = re.findall(r"!\[(\w+)\]\(([^)]+)\)\n\n\*([^*]+)\*", report)
    assert {k for k, _, _ in shown} == set(figures), "a figure without its caption line"
    for key, name, caption in shown:
        width, height = png_size(tmp_path / name)
        assert width >= 800 and height >= 300, (name, width, height)
        assert caption == plots.CAPTIONS[key] and len(caption) > 40


def test_fig11s_caption_says_why_s_spikes_at_the_corners(results):
    caption = plots.CAPTIONS["fig11"]
    a_max = max(abs(results["D.ASMC"]["ddx_ref"]))
    assert f"{a_max:.2f} m/s²" in caption  # the acceleration step the spikes are
    assert "jerk" in caption and "corner" in caption


@pytest.mark.parametrize("signal,scale", [("e", 1e3), ("u", 1.0)])
def test_the_asmc_smc_difference_is_visible_at_the_figures_scale(results, signal, scale):
    fig = plots.comparison_figure(results, signal, "y", "title", scale)
    try:
        _, _, panel = fig.axes
        (line,) = [ln for ln in panel.get_lines() if ln.get_label() == "KESO-ASMC − KESO-SMC"]
        data = line.get_ydata()
        low, high = panel.get_ylim()
        height_px = panel.get_window_extent().height
        spread = (data.max() - data.min()) / (high - low)
        # The plotted difference fills most of its axis and spans far more than a line width.
        assert spread > 0.5, spread
        assert spread * height_px > 50, (spread, height_px)
        # ... while on the shared axis of the two curves, panel (b), it would be a hair.
        _, both, _ = fig.axes
        b_low, b_high = both.get_ylim()
        assert (data.max() - data.min()) / (b_high - b_low) < spread
    finally:
        matplotlib.pyplot.close(fig)


def test_every_marker_line_has_a_legend_entry(results, tmp_path):
    import matplotlib.pyplot as plt

    fig = plots.comparison_figure(results, "u", "u [V]", "title", 1.0)
    try:
        for ax in fig.axes:
            legend = ax.get_legend()
            assert legend is not None
            texts = {t.get_text() for t in legend.get_texts()}
            assert plots.SWAP_LABEL in texts
        assert "±u_max" in {t.get_text() for t in fig.axes[0].get_legend().get_texts()}
    finally:
        plt.close(fig)
