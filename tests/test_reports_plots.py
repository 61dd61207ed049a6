"""The design report's figures: fixed margins that cut no text, compact PNGs, alt text.

The figures use fixed margins instead of tight_layout (one layout pass less per figure);
this checks, over cases of every state and the bundled extremes of size and load, that
every piece of text still lies inside its figure.
"""

import io

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from PIL import Image  # noqa: E402

from terra.reports import design, plots  # noqa: E402

CASES = [  # one of each state, the smallest and the largest tire, a high load
    dict(tire="10.00-20-10PR-FG", soil="sandy-loam-w6.9"),                 # rigid
    dict(tire="14.00-24-10PR-FG", soil="sandy-loam-w6.9"),                 # elastic
    dict(tire="14.00-24-12PR-Y67A", soil="volcanic-clay-w101.7"),          # firm
    dict(tire="10.00-20-10PR-FG", soil="volcanic-clay-w75.5"),             # immobilised towed
    dict(tire="66x43-25-6PR-SupTG", soil="sandy-loam-w6.9"),
    dict(tire="64x31-25-12PR-G29", soil="volcanic-clay-w123.6", load="9000 kgf"),
]
PLOTS = [(plots.slip_curves, ()), (plots.pressure_curve, ()), (plots.load_curve, ()),
         (plots.cross_check_curves, ()), (plots.sensitivity_chart, ()), (plots.tire_in_rut, ())]


@pytest.fixture(autouse=True)
def report_style():
    with matplotlib.rc_context(plots.REPORT_STYLE):
        yield
    plt.close("all")


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c['tire']}/{c['soil']}")
@pytest.mark.slow
def test_no_text_is_cut_off(case):
    d = design.design(design.build_case(**case))
    drawn = 0
    for plot, args in PLOTS:
        try:
            fig = plot(d, *args)
        except ValueError:          # "not drawn: ...", said in the report instead
            continue
        drawn += 1
        if plot is plots.tire_in_rut:  # cropped to its bounding box when saved
            continue
        fig.canvas.draw()
        box, renderer = fig.bbox, fig.canvas.get_renderer()
        # what each axes draws (ticks in view, labels, title, legend), and figure texts
        extents = [(ax, ax.get_tightbbox(renderer)) for ax in fig.axes]
        extents += [(t, t.get_window_extent(renderer)) for t in fig.texts if t.get_text()]
        for artist, extent in extents:
            assert (extent.x0 >= box.x0 - 1 and extent.x1 <= box.x1 + 1
                    and extent.y0 >= box.y0 - 1 and extent.y1 <= box.y1 + 1), \
                (plot.__name__, case, str(artist), extent.bounds, box.bounds)
        plt.close(fig)
    assert drawn >= 2


def test_compact_png_is_a_palette_png_of_the_figure():
    d = design.design(design.build_case(**CASES[1]))
    fig = plots.pressure_curve(d)
    png = plots.compact_png(fig)
    image = Image.open(io.BytesIO(png))
    assert image.format == "PNG" and image.mode == "P"
    expected = [v * 110 for v in fig.get_size_inches()]      # whole pixels, either way
    assert all(abs(got - want) <= 1 for got, want in zip(image.size, expected))
    full = io.BytesIO()
    fig.savefig(full, format="png")
    assert len(png) < 0.5 * len(full.getvalue())
    # the palette keeps the picture: mean colour error under 2 % of full scale
    reference = np.asarray(Image.open(io.BytesIO(full.getvalue())).convert("RGB"), float)
    assert np.abs(np.asarray(image.convert("RGB"), float) - reference).mean() < 0.02 * 255


def test_every_figure_has_its_own_alt_text():
    d = design.design(design.build_case(**CASES[1]))
    texts = {plot.__name__: plots.alt_text(plot, d) for plot, _ in PLOTS}
    assert len(set(texts.values())) == len(texts)
    assert all(len(t) > 60 and t.endswith(".") for t in texts.values())
    assert f"{d.towed.sinkage * 100:.3g} cm" in texts["tire_in_rut"]
