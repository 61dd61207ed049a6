"""CPU a design report spends on its mobility: the limits, the two go/no-go maps, their figure.

Run from the repository root::

    .venv/bin/python benchmarks/bench_report_mobility.py [--repeat 3]

Over a spread of the 13 × 8 matrix (every third tire on every third soil, at the tables'
load and pressure, in every state), after the batch workers' warm-up
(``terra.reports.build.warm_up``), the CPU of this process per report, best of
``--repeat``: the maps (:func:`terra.reports.mobility_map.mobility_maps`: both maps'
limits, cells and probability contours), the case's limits and percentiles
(:func:`~terra.reports.mobility_map.case_limits`, reusing the maps' case row), the maps'
figure drawn to its PNG, and beside them everything else a report computes and draws
(its notebook's calls, for scale). The build's own figures (forked kernels, PDFs) are
``bench_reports.py``'s.
"""

import argparse
import gc
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from terra.io import paper  # noqa: E402
from terra.reports import design, mobility_map, page_one, plots, sheet, text  # noqa: E402
from terra.reports.build import warm_up  # noqa: E402


def rest_of_report(d, case, facts, spread):
    """What the notebook computes and draws besides the mobility (for scale)."""
    page_one.summary_box(d, case, spread, facts)
    text.inputs_table(d)
    sheet.calculation_sheet(d)
    text.results_table(d, spread)
    for plot, args in ((plots.sensitivity_chart, ()), (plots.tire_in_rut, ()),
                       (plots.slip_curves, ((0.0, 1.0), design.BAND_SAMPLES, design.BAND_SEED,
                                            facts["limits"])),
                       (plots.pressure_curve, ()), (plots.load_curve, ()),
                       (plots.cross_check_curves, ())):
        try:
            plots.compact_png(plot(d, *args))
        except ValueError:          # "not drawn: …", as the report says
            pass
        plt.close("all")
    text.cross_check_table(d)


def cpu(function, repeat):
    """Best CPU time [s] of ``function()`` over ``repeat`` runs, and its last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.process_time()
        out = function()
        best = min(best, time.process_time() - start)
    return best, out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with matplotlib.rc_context(plots.REPORT_STYLE):
        warm_up()
        gc.collect()
        gc.freeze()                 # as a report's kernel, forked from a warmed worker
        cases = [(t, s) for t in paper.tire_ids()[::3] for s in paper.soil_ids()[::3]]
        totals = dict.fromkeys(("maps", "limits", "figure", "rest"), 0.0)
        states = set()
        for tire, soil in cases:
            case = design.build_case(tire=tire, soil=soil)
            d = design.design(case)
            states.add(d.towed.state)
            spread = design.result_spread(d)
            seconds, maps = cpu(lambda: mobility_map.mobility_maps(d, seed=spread.seed),
                                args.repeat)
            totals["maps"] += seconds
            seconds, limits = cpu(lambda: mobility_map.case_limits(
                d, mobility_map.LIMIT_SAMPLES, spread.seed, maps), args.repeat)
            totals["limits"] += seconds
            facts = {**text.summary_facts(d, spread), "maps": maps, "limits": limits}

            def figure():
                png = plots.compact_png(mobility_map.maps_figure(d, maps, limits))
                plt.close("all")
                return png
            totals["figure"] += cpu(figure, args.repeat)[0]
            totals["rest"] += cpu(lambda: rest_of_report(d, case, facts, spread),
                                  args.repeat)[0]
    n = len(cases)
    mobility = totals["maps"] + totals["limits"] + totals["figure"]
    print(f"{n} design reports ({', '.join(sorted(states))}); CPU per report, best of "
          f"{args.repeat}:")
    print(f"  maps (2 × {mobility_map.MAP_CELLS} × {mobility_map.MAP_CELLS} cells, contours "
          f"from {mobility_map.MAP_SAMPLES} samples)  {totals['maps'] / n:.3f} s")
    print(f"  limits and percentiles ({mobility_map.LIMIT_SAMPLES} samples)"
          f"{' ' * 19}{totals['limits'] / n:.3f} s")
    print(f"  the maps' figure (drawn, PNG){' ' * 30}{totals['figure'] / n:.3f} s")
    print(f"  mobility in all{' ' * 44}{mobility / n:.3f} s")
    print(f"  the rest of the report's computations and figures{' ' * 10}"
          f"{totals['rest'] / n:.3f} s  (mobility: {mobility / (mobility + totals['rest']):.0%}"
          " of the two)")


if __name__ == "__main__":
    main()
