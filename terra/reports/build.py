"""``terra reports``: one design report per tire/soil combination, the validation report,
and the index — the glue between the bundled data or a cases file and the batch.

>>> jobs = default_jobs()
>>> len(jobs), jobs[0].key
(104, '10.00-20-10PR-FG__sandy-loam-w6.9')
"""

import re
import sys
from pathlib import Path

from .. import __version__
from ..io import paper
from ..io.cases import messages, resolve
from ..io.overrides import flat_overrides, load_overrides
from ..io.tables import read_table
from ..io.values import blank
from ..resources import notebook

DESIGN_NOTEBOOK = notebook("design_report.ipynb")
VALIDATION_NOTEBOOK = notebook("validation.ipynb")
VALIDATION_KEY = "validation"

#: Index columns: (summary field, header, format).
INDEX_COLUMNS = [
    ("state", "State (towed)", None),
    ("probability_immobilised", "P(stuck), towed", ".0%"),
    ("inflation_pressure_kgf_cm2", "pi [kgf/cm²]", ".3g"),
    ("critical_pressure_kgf_cm2", "Critical q − p0 [kgf/cm²]", ".3g"),
    ("sinkage_cm", "Rut depth z′0 [cm]", ".3g"),
    ("rolling_resistance_kgf", "Rolling resist. R′ [kgf]", ".4g"),
    ("max_drawbar_pull_kgf", "Max pull P′ [kgf]", ".4g"),
    ("max_net_drawbar_pull_kgf", "Net pull P′ − f′W, s = 1 [kgf]", ".4g"),
    ("max_torque_kgf_m", "Max torque T′ [kgf·m]", ".4g"),
    ("cross_check_resistance_ratio", "Cone-index models ÷ F., R′ towed (RCI = CI)", None),
    ("cross_check_pull_ratio", "Cone-index models ÷ F., net pull s = 1 (RCI = CI)", None),
]


def _slug(text):
    return re.sub(r"[^A-Za-z0-9._-]+", "-", str(text)).strip("-") or "case"


def default_jobs(overrides=None, law=None, k=None):
    """Every Table 1 tire on every Table 2 soil at the tire's Table 1 load and pressure."""
    from ..batch import Job

    jobs = []
    for tire in paper.tire_ids():
        for soil in paper.soil_ids():
            params = {"tire": tire, "soil": soil,
                      "overrides": flat_overrides(overrides, tire, soil)}
            params.update({n: v for n, v in (("law", law), ("k", k)) if v is not None})
            jobs.append(Job(f"{tire}__{soil}", DESIGN_NOTEBOOK, params,
                            title=paper.tire_label(tire), subtitle=paper.soil_label(soil)))
    return jobs


def case_jobs(path, overrides=None):
    """One job per row of a cases file, and a message for each row that cannot be computed.

    The file goes through the same input layer as ``terra predict`` and is refused as a
    whole for the same reasons. A row that ``terra predict`` would refuse still gets its
    job, which fails with the same message, so the index shows it among the reports.
    """
    from ..batch import Job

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
        key = _slug(f"{row:03d}-{label}")
        if key in seen:
            key = f"{key}-{row}"
        seen.add(key)
        tire, soil = ids.get("tire"), ids.get("soil")
        params = {"tire": tire, "soil": soil, "inputs": inputs,
                  "overrides": flat_overrides(overrides, tire, soil)}
        if "law" in ids:
            params["law"] = ids["law"]
        title = paper.tire_label(tire) if tire else label
        subtitle = paper.soil_label(soil) if soil else f"{Path(path).name}, {label}"
        jobs.append(Job(key, DESIGN_NOTEBOOK, params, title=title, subtitle=subtitle))
    return jobs, messages(table)


def _is_number(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


def validation_job(measured=None, overrides_path=None):
    from ..batch import Job

    return Job(VALIDATION_KEY, VALIDATION_NOTEBOOK,
               {"measured_path": str(Path(measured).resolve()) if measured else None,
                "overrides_path": str(Path(overrides_path).resolve()) if overrides_path else None},
               title="Validation against measurements",
               subtitle=f"measured data: {Path(measured).name}" if measured
               else "no measured data supplied")


def fingerprint_extra(*paths):
    """What every report depends on beyond its notebook: data, terra's code and version."""
    import hashlib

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
    from ..batch import IndexSpec, build

    overrides = load_overrides(args.overrides) if args.overrides else None
    if args.cases:
        jobs, refused = case_jobs(args.cases, overrides)
        for message in refused:
            print(message, file=sys.stderr)
    else:
        jobs = default_jobs(overrides)
    extra_links = []
    if VALIDATION_NOTEBOOK.exists():
        jobs.append(validation_job(args.measured, args.overrides))
        extra_links.append(("Validation report", f"{VALIDATION_KEY}/{VALIDATION_KEY}.html"))
    out = Path(args.output)
    result = build(jobs, out, n_jobs=args.jobs, pdf=not args.no_pdf,
                   extra_fingerprint=fingerprint_extra(args.cases, args.measured, args.overrides),
                   index=IndexSpec(title=f"terra {__version__} — design reports (Fujimoto 1977)",
                                   columns=INDEX_COLUMNS, extra_links=extra_links))
    for job in result.failed:
        print(f"failed: {job.key}: {job.reason}", file=sys.stderr)
    return 0 if result.ok else 1
