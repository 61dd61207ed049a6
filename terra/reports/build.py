"""``terra reports``: one design report per tire/soil combination, the validation report,
and the index — the glue between the bundled data or a cases file and the batch.

>>> jobs = default_jobs()
>>> len(jobs), jobs[0].key
(104, '10.00-20-10PR-FG__sandy-loam-w6.9')
"""

import hashlib
import sys
from pathlib import Path

from .. import __version__, model
from ..batch import (Category, Figure, FolderBusy, IndexSpec, Job, MatrixSpec, build,
                     write_index as write_batch_index)
from ..batch.index import case_subtitle
from ..batch.jobs import key_for
from ..batch.run import check_out_dir
from ..io import paper
from ..io.cases import messages, resolve
from ..io.overrides import flat_overrides, load_overrides
from ..io.tables import read_table
from ..io.values import blank
from ..resources import notebook

DESIGN_NOTEBOOK = notebook("design_report.ipynb")
#: What the notebooks import, loaded once per batch worker (see terra.batch.forked).
PRELOAD = ("scipy.optimize", "scipy.stats", "terra.reports.design", "terra.reports.plots",
           "terra.mobility", "terra.mobility_spread", "terra.reports.mobility_map",
           "terra.reports.mobility_text",
           "terra.reports.sheet", "terra.reports.text", "terra.reports.page_one",
           "terra.reports.validation", "terra.reports.model_comparison",
           "latex2mathml.converter", "terra.reports.build:warm_up")


def warm_up():
    """Run one design report's computations and figures once, to be discarded.

    Called in each batch worker before its kernels are forked (see PRELOAD): the compiled
    kernels, SALib, fonts and glyph caches that a report loads on first use are then
    loaded already, about 0.9 s of CPU per report. Results are unaffected (these are
    caches of pure functions); matplotlib's settings are restored and its figures closed.
    """
    import matplotlib
    import matplotlib.pyplot as plt

    from . import design, mobility_map, page_one, plots, sheet  # lazy: matplotlib, in a worker only

    with matplotlib.rc_context(plots.REPORT_STYLE):
        case = design.build_case(tire=paper.tire_ids()[0], soil=paper.soil_ids()[0])
        d = design.design(case)
        model.predict(*d.arguments, engine="numba")       # the compiled kernel, from its cache
        spread = design.result_spread(d, 200)
        maps = mobility_map.mobility_maps(d, cells=5, samples=16)
        limits = mobility_map.case_limits(d, 64)
        page_one.summary_box(d, case, spread)
        sheet.calculation_sheet(d)
        for plot, args in ((plots.tire_in_rut, ()), (plots.sensitivity_chart, ()),
                           (plots.slip_curves, ((0.0, 1.0), 200, 1977, limits)),
                           (plots.pressure_curve, ()), (plots.load_curve, ()),
                           (plots.cross_check_curves, ()), (mobility_map.maps_figure, (maps,))):
            plots.compact_png(plot(d, *args))
            plt.close("all")
#: The design report's PDF: page one the answer, six pages in all (see Job.page_budget).
DESIGN_PAGE_BUDGET = 6
VALIDATION_NOTEBOOK = notebook("validation.ipynb")
VALIDATION_KEY = "validation"
VALIDATION_COST = 8.0  # about 8 design reports' time: started first, beside them

#: Index table columns: (summary field, compact header, format, full description[, regime]).
#: A regime ("s = 1") marks a result at 100 % slip: in an immobilised row it is labelled so.
INDEX_COLUMNS = [
    ("state", "State", None, "State, towed: rigid, elastic, firm or immobilised"),
    ("state_full_slip", "State s = 1", None, "State at 100 % slip (s = 1)", "s = 1"),
    ("probability_immobilised", "P(stuck)", ".0%",
     "Probability of being immobilised, towed, over the inputs' uncertainty"),
    ("inflation_pressure_kgf_cm2", "pi [kgf/cm²]", ".3g", "Inflation pressure pi"),
    ("critical_pressure_kgf_cm2", "q − p0 [kgf/cm²]", ".3g",
     "Critical inflation pressure q − p0: above it the tire acts as a rigid wheel"),
    ("sinkage_cm", "z′0 [cm]", ".3g", "Rut depth z′0, towed"),
    ("rolling_resistance_kgf", "R′ [kgf]", ".4g", "Rolling resistance R′, towed"),
    ("max_drawbar_pull_kgf", "P′ s = 1 [kgf]", ".4g",
     "Maximum drawbar pull P′, at 100 % slip (s = 1)", "s = 1"),
    ("max_net_drawbar_pull_kgf", "P′ − f′W s = 1 [kgf]", ".4g",
     "Net drawbar pull P′ − f′W at 100 % slip (s = 1)", "s = 1"),
    ("max_torque_kgf_m", "T′ s = 1 [kgf·m]", ".4g",
     "Maximum driving torque T′ at 100 % slip (s = 1)", "s = 1"),
    ("minimum_cone_index_self_propelled_kgf_cm2", "CI* driven [kgf/cm²]", ".3g",
     "Softest soil of this type the tire self-propels on: the smallest cone index above "
     "which it makes the required pull (0 unless given) at some slip up to maximum_slip "
     "(0.2 unless given, an assumption), q through eq. 31 (an estimate)"),
    ("cross_check_resistance_ratio", "CI ÷ F. R′", None,
     "Cone-index models ÷ Fujimoto, rolling resistance towed (assuming RCI = CI)"),
    ("cross_check_pull_ratio", "CI ÷ F. net pull", None,
     "Cone-index models ÷ Fujimoto, net pull at s = 1 (assuming RCI = CI)"),
]
#: The index's cell colour of each state, pale under the text, and the hatching of the
#: immobilised cells (the figures' colours are terra.reports.style.STATE_COLOURS).
INDEX_STATE_COLOURS = {"rigid": "#b7cfea", "elastic": "#a9dccb", "firm": "#efe2a2",
                       "immobilised": "#f3bfb1"}
INDEX_STUCK_HATCH = "#f7d3c9"
#: The index's overview: one row per tire, one column per soil, coloured by the towed state.
INDEX_MATRIX = MatrixSpec(
    row="tire", column="soil", state="state", base="towed",
    regimes={"s = 1": "state_full_slip"},
    figures=(Figure("sinkage_cm", "Rut depth", "z′0", "cm", ".3g"),
             Figure("rolling_resistance_kgf", "Rolling resistance", "R′", "kgf", ".0f"),
             Figure("max_drawbar_pull_kgf", "Max pull", "P′", "kgf", ".0f", "s = 1"),
             Figure("max_torque_kgf_m", "Max torque", "T′", "kgf·m", ".0f", "s = 1"),
             Figure("probability_immobilised", "Probability stuck", "P(stuck)", "", ".0%"),
             Figure("minimum_cone_index_self_propelled_kgf_cm2", "Softest soil, driven",
                    "CI*", "kgf/cm²", ".3g", every_category=True)),
    categories=tuple(Category(s, INDEX_STATE_COLOURS[s], model.STATE_MEANING[s],
                              INDEX_STUCK_HATCH if s == "immobilised" else "")
                     for s in model.STATES),
    stuck="immobilised")


def write_index(result, out_dir, columns=INDEX_COLUMNS, title="Reports", extra_links=()):
    """terra's ``index.html`` for a build's *result*: the overview above the table."""
    return write_batch_index(result, out_dir, columns, title, extra_links, INDEX_MATRIX)


def default_jobs(overrides=None, law=None, k=None):
    """Every Table 1 tire on every Table 2 soil at the tire's Table 1 load and pressure."""
    jobs = []
    for tire in paper.tire_ids():
        for soil in paper.soil_ids():
            params = {"tire": tire, "soil": soil,
                      "overrides": flat_overrides(overrides, tire, soil)}
            params.update({n: v for n, v in (("law", law), ("k", k)) if v is not None})
            jobs.append(Job(f"{tire}__{soil}", DESIGN_NOTEBOOK, params,
                            title=paper.tire_label(tire), subtitle=paper.soil_label(soil),
                            page_budget=DESIGN_PAGE_BUDGET))
    return jobs


def case_jobs(path, overrides=None):
    """One job per row of a cases file, and a message for each row that cannot be computed.

    The file goes through the same input layer as ``terra predict`` and is refused as a
    whole for the same reasons. A row that ``terra predict`` would refuse still gets its
    job, which fails with the same message, so the index shows it among the reports.
    """
    raw = read_table(path, "cases")
    table = resolve(raw, overrides)
    jobs, seen = [], set()
    for i in range(table.n):
        row = int(table.rows[i])
        inputs, ids = {}, {}
        for position, column in enumerate(raw.columns):
            value = raw.frame.iat[i, position]
            if blank(value):
                continue
            if column.name in ("tire", "soil", "case", "law"):
                ids[column.name] = str(value).strip()
            else:
                text = str(value).strip()
                inputs[column.name] = f"{text} {column.unit}".strip() if column.unit and \
                    _is_number(text) else text
        label = ids.pop("case", None) or f"row {row}"
        key = key_for(f"{row:03d}-{label}")  # a long label: a prefix and its hash
        if key in seen:
            key = f"{key}-{row}"
        seen.add(key)
        tire, soil = ids.get("tire"), ids.get("soil")
        params = {"tire": tire, "soil": soil, "inputs": inputs,
                  "overrides": flat_overrides(overrides, tire, soil)}
        if "law" in ids:
            params["law"] = ids["law"]
        title = paper.tire_label(tire) if tire else label
        where = paper.soil_label(soil) if soil else f"soil as given in {Path(path).name}"
        subtitle = case_subtitle(where, label)  # the index reads the case label back
        jobs.append(Job(key, DESIGN_NOTEBOOK, params, title=title, subtitle=subtitle,
                        page_budget=DESIGN_PAGE_BUDGET))
    return jobs, messages(table)


def _is_number(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


def validation_job(measured=None, overrides_path=None):
    return Job(VALIDATION_KEY, VALIDATION_NOTEBOOK,
               {"measured_path": str(Path(measured).resolve()) if measured else None,
                "overrides_path": str(Path(overrides_path).resolve()) if overrides_path else None},
               title="Validation against measurements",
               subtitle=f"measured data: {Path(measured).name}" if measured
               else "no measured data supplied",
               cost=VALIDATION_COST)


SELECTION_NOTEBOOK = notebook("selection_report.ipynb")
SELECTION_KEY = "selection"
#: The selection report's PDF: page one the recommendation (see Job.page_budget).
SELECTION_PAGE_BUDGET = 5


def selection_job(machine, soils="all", tires=None, pressures=None, site=None,
                  uncertainty=None):
    """The selection report of ``terra reports --selection MACHINE``: its options as
    ``terra select`` takes them, files as absolute paths (the notebook runs elsewhere)."""
    def given(text):
        return str(Path(text).resolve()) if text and Path(text).is_file() else text

    return Job(SELECTION_KEY, SELECTION_NOTEBOOK,
               {"machine": str(Path(machine).resolve()), "soils": given(soils),
                "tires": given(tires), "pressures": pressures, "site": given(site),
                "uncertainty": uncertainty},
               title="Selection of tires and pressures",
               subtitle=f"machine: {Path(machine).name}", page_budget=SELECTION_PAGE_BUDGET)


def fingerprint_extra(*paths):
    """What every report depends on beyond its notebook: data, terra's code and version."""
    digest = hashlib.sha256(paper.data_fingerprint().encode())
    digest.update(__version__.encode())
    for source in sorted(Path(__file__).resolve().parents[1].rglob("*.py")):
        digest.update(source.read_bytes())
    for path in paths:
        if path:
            digest.update(Path(path).read_bytes())
    return digest.hexdigest()


def main(args):
    """Entry point of ``terra reports``; returns the exit status."""
    out = Path(args.output)
    selection = getattr(args, "selection", None)
    chosen = [(f"--{n}", getattr(args, n, None)) for n in ("soils", "tires", "pressures",
                                                           "site", "uncertainty")]
    if not selection and any(v is not None for _, v in chosen):
        raise ValueError(f"{next(n for n, v in chosen if v is not None)} is not allowed "
                         "without --selection; allowed: with --selection MACHINE")
    site, samples = getattr(args, "site", None), getattr(args, "uncertainty", None)
    files = [f for _, f in chosen[:2] if f and Path(f).is_file()] + ([site] if site else [])
    inputs = [("cases file", args.cases), ("measured-data file", args.measured),
              ("overrides file", args.overrides), ("machine file", selection)] + [
        ("soils, tires or site file", f) for f in files]
    check_out_dir(out, (), inputs)    # before reading: the folder and its tables, index
    if selection:
        from .selection import prepare  # lazy: the machine's input layer, with --selection only

        # refused here, in one line, before any report is built
        prepare(selection, args.soils or "all", args.tires, args.pressures, "--", site,
                samples)
    overrides = load_overrides(args.overrides) if args.overrides else None
    if args.cases:
        jobs, refused = case_jobs(args.cases, overrides)
        for message in refused:
            print(message, file=sys.stderr)
    elif selection:
        jobs = []         # the selection report alone, or beside the cases' reports
    else:
        jobs = default_jobs(overrides)
    extra_links = []
    if selection:
        jobs.append(selection_job(selection, args.soils or "all", args.tires, args.pressures,
                                  site, samples))
        extra_links.append(("Selection report", f"{SELECTION_KEY}/{SELECTION_KEY}.html"))
    elif VALIDATION_NOTEBOOK.exists():
        jobs.append(validation_job(args.measured, args.overrides))
        extra_links.append(("Validation report", f"{VALIDATION_KEY}/{VALIDATION_KEY}.html"))
    no_wait = getattr(args, "no_wait", False)
    try:
        result = build(jobs, out, n_jobs=args.jobs, pdf=not args.no_pdf,
                       extra_fingerprint=fingerprint_extra(args.cases, args.measured,
                                                           args.overrides, selection, *files),
                       index=IndexSpec(title=f"terra {__version__} — design reports "
                                             "(Fujimoto 1977)",
                                       columns=INDEX_COLUMNS, extra_links=extra_links,
                                       matrix=INDEX_MATRIX),
                       version=__version__, lock_timeout=0 if no_wait else None,
                       preload=PRELOAD,
                       scheduler=getattr(args, "scheduler", None), inputs=inputs)
    except FolderBusy as err:  # only with --no-wait: otherwise build waits for the folder
        print(f"terra reports: {err} (--no-wait)", file=sys.stderr)
        return 1
    for job in result.failed:
        print(f"failed: {job.key}: {job.reason}", file=sys.stderr)
    return 0 if result.ok else 1
