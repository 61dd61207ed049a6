"""A catalogue of bad and odd inputs to ``terra predict``, and what each must give.

Each entry writes a small cases file (2–4 rows, at least one good row beside the odd one)
into ``tmp_path``, runs :func:`terra.cli.main` in-process and checks, by the project's
rules for the input layer:

* the exit code: 0 when every row computed, 1 when a row failed, 2 when the file cannot
  be read at all (then ``terra predict: error: ...`` on stderr and no output file);
* one stderr line holding the key parts of the message: the row (data rows counted from
  1 below the header), the column header as written, the value as written in quotes and
  a distinctive part of what is allowed; never a traceback; no numpy RuntimeWarning;
* which rows computed (a state) and which did not (no state, blank results, the message
  in ``error [-]``), and that every computed row gives exactly what the same row gives
  when computed alone.

Rows carry a ``case`` label, so output rows are found by label. All inputs are synthetic:
the bundled tire 14.00-24-10PR-FG (D 1326 mm, b 367 mm, Table 1: 1.6 kgf/cm², 2600 kgf)
on the bundled soil volcanic-clay-w98.2 (q 2.10 kgf/cm², CI 4.0 kgf/cm²).
"""

import os
import re
import subprocess
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
import pytest
import yaml
from numpy.testing import assert_allclose

from terra.cli import main
from terra.io.cases import resolve_case
from terra.io.errors import InputError
from terra.table_files import unguard

KGF = 9.80665                 # N, exact
KGF_CM2 = 98066.5             # Pa, exact
TIRE, SOIL = "14.00-24-10PR-FG", "volcanic-clay-w98.2"
OTHER_TIRE = "10.00-20-10PR-FG"
RESULTS = ("sinkage [m]", "rut_resistance [N]", "tire_resistance [N]",
           "rolling_resistance [N]", "drawbar_pull [N]", "torque [N*m]", "theta1 [rad]",
           "theta2 [rad]", "deformed_radius [m]", "deflection [m]", "load_capacity [N]")
TEXT_COLUMNS = ("case", "case [-]", "tire", "tire [-]", "soil", "soil [-]", "law [-]",
                "state [-]", "warnings [-]", "error [-]", "estimated_inputs [-]")


# --------------------------------------------------------------------------- helpers

def row(label="good", cells=None, drop=()):
    """A case on the bundled tire and soil (elastic at 1.2 kgf/cm²), with ``cells`` changed."""
    out = {"case": label, "tire": TIRE, "soil": SOIL, "load [kgf]": "2600",
           "inflation_pressure [kgf/cm**2]": "1.2"}
    out.update(cells or {})
    return {k: v for k, v in out.items() if k not in drop}


def headers_of(rows):
    headers = []
    for r in rows:
        headers += [h for h in r if h not in headers]
    return headers


def csv_text(rows, delimiter=",", headers=None):
    """CSV text of ``rows`` (dicts header → cell), cells as given: no quoting, no guessing."""
    headers = headers or headers_of(rows)
    lines = [delimiter.join(headers)]
    lines += [delimiter.join("" if r.get(h) is None else str(r.get(h)) for h in headers)
              for r in rows]
    return "\n".join(lines) + "\n"


class Formula(str):
    """A cell written as a formula, with no saved value (as openpyxl and pandas write)."""


class ErrorValue(str):
    """A cell holding an error value such as '#DIV/0!' (a formula that failed)."""


def write_xlsx(path, sheets):
    """An XLSX workbook with one sheet per entry of ``sheets`` (name → rows).

    Text cells are text ('=1+1' included); :class:`Formula` and :class:`ErrorValue`
    cells are a formula and an error value. A header beginning with '=' is a formula.
    """
    from openpyxl import Workbook

    book = Workbook()
    book.remove(book.active)
    for name, rows in sheets.items():
        sheet = book.create_sheet(name)
        headers = headers_of(rows)
        sheet.append(headers)
        for r in rows:
            values = [r.get(h) for h in headers]
            sheet.append(values)
            for cell, value in zip(sheet[sheet.max_row], values):
                if isinstance(value, (Formula, ErrorValue)):
                    cell.data_type = "f" if isinstance(value, Formula) else "e"
                elif isinstance(value, str):
                    cell.data_type = "s"          # text as text, '=1+1' included
    book.save(path)
    return path


def read_output(path):
    path = Path(path)
    frame = pd.read_excel(path) if path.suffix == ".xlsx" else pd.read_csv(
        path, dtype={c: str for c in TEXT_COLUMNS})
    for column in TEXT_COLUMNS:
        if column in frame:
            # as terra reads its own CSV back: without the apostrophe before a formula
            frame[column] = ["" if pd.isna(v) else unguard(str(v)) for v in frame[column]]
    # the label column is carried through under its header as written ("case" or "case [-]")
    if "case [-]" not in frame and "case" in frame:
        frame = frame.rename(columns={"case": "case [-]"})
    return frame


def run(src, out, capsys, *extra):
    """``terra predict src -o out``: (exit code, stderr, output frame or None).

    Fails on any numpy RuntimeWarning raised during the run.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main(["predict", str(src), "-o", str(out), *extra])
    err = capsys.readouterr().err
    runtime = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert not runtime, f"RuntimeWarnings reached the user: {runtime}"
    frame = read_output(out) if code in (0, 1) and Path(out).is_file() else None
    return code, err, frame


def message_line(err, parts):
    """The stderr line holding every one of ``parts``."""
    lines = [line for line in err.splitlines() if all(p in line for p in parts)]
    assert lines, f"no stderr line holds all of {parts!r}:\n{err}"
    return lines[0]


def by_label(frame, label):
    hits = frame.index[frame["case [-]"] == label]
    assert len(hits) == 1, f"row {label!r} not once in the output: {list(frame['case [-]'])}"
    return frame.loc[hits[0]]


_ALONE = {}


@pytest.fixture(scope="session")
def alone(tmp_path_factory):
    """The output row of one case computed alone (a one-row CSV), cached."""
    def compute(case_row):
        key = tuple(sorted((k, str(v)) for k, v in case_row.items()))
        if key not in _ALONE:
            folder = tmp_path_factory.mktemp("alone")
            src = folder / "cases.csv"
            src.write_text(csv_text([case_row]), encoding="utf-8")
            out = folder / "results.csv"
            with warnings.catch_warnings(record=True):
                warnings.simplefilter("always")
                code = main(["predict", str(src), "-o", str(out)])
            assert code == 0, f"the row alone does not compute: {case_row}"
            _ALONE[key] = read_output(out).iloc[0]
        return _ALONE[key]
    return compute


# --------------------------------------------------------------------------- catalogue

@dataclass
class Case:
    """One input and what it must give (see the module docstring)."""

    rows: list                    #: the rows as dicts (written, and computed alone)
    code: int                     #: exit code
    msg: tuple = ()               #: parts of one stderr line (row, column, 'value', allowed)
    states: str = ""              #: per row: "c" computed, "x" refused
    fmt: str = "csv"              #: csv, text (content as is), xlsx, yaml, none (no file)
    delimiter: str = ","
    content: object = None        #: text/bytes for fmt text; sheets for xlsx; data for yaml
    name: str = "cases.csv"
    out: str = "results.csv"
    warnings: dict = field(default_factory=dict)   #: label → part of warnings ("" = none)
    check: Callable = None        #: extra check(frame, err, tmp_path)
    setup: Callable = None        #: setup(tmp_path), after the file is written (links, ...)

    def write(self, tmp_path):
        path = tmp_path / self.name
        if self.fmt == "csv":
            path.write_text(csv_text(self.rows, self.delimiter), encoding="utf-8")
        elif self.fmt == "text":
            content = self.content
            if isinstance(content, bytes):
                path.write_bytes(content)
            else:
                path.write_text(content, encoding="utf-8")
        elif self.fmt == "xlsx":
            write_xlsx(path, self.content or {"cases": self.rows})
        elif self.fmt == "yaml":
            data = self.rows if self.content is None else self.content
            path.write_text(yaml.safe_dump(data, allow_unicode=True, sort_keys=False),
                            encoding="utf-8")
        return path


def refused(rows, states, *msg, **options):
    """A file with a row that is refused (exit 1)."""
    return Case(rows, 1, msg, states, **options)


def computes(rows, **options):
    """A file whose every row computes (exit 0)."""
    return Case(rows, 0, (), "c" * len(rows), **options)


def unreadable(*msg, rows=(), **options):
    """A file that cannot be read at all (exit 2)."""
    return Case(list(rows), 2, msg, "", **options)


GOOD, GOOD2 = row("good"), row("good2", {"load [kgf]": "3000"})


def bad(cells=None, drop=(), label="bad"):
    return row(label, cells, drop)


def plain_load(value, label):
    return row(label, {"load": value}, drop=("load [kgf]",))


def _load_si(frame, label):
    return float(by_label(frame, label)["load [N]"])


def _check_table1_fallback(frame, err, tmp_path):
    r = by_label(frame, "blank")
    assert_allclose(float(r["load [N]"]), 2600 * KGF, rtol=1e-12)
    assert_allclose(float(r["inflation_pressure [Pa]"]), 1.6 * KGF_CM2, rtol=1e-12)


def _check_unit_in_cell(frame, err, tmp_path):
    assert_allclose(_load_si(frame, "kgf-in-cell"), 2600 * KGF, rtol=1e-12)
    assert_allclose(_load_si(frame, "kgf-in-cell2"), 3000 * KGF, rtol=1e-12)


def _check_kilonewton(frame, err, tmp_path):
    assert_allclose(_load_si(frame, "kN"), 26000.0, rtol=1e-12)
    assert_allclose(_load_si(frame, "kN") / KGF, 2651.3, rtol=2e-5)
    out = tmp_path / "paper.csv"
    assert main(["predict", str(tmp_path / "cases.csv"), "-o", str(out),
                 "--units", "paper"]) == 0
    assert_allclose(float(by_label(read_output(out), "kN")["load [kgf]"]), 2651.3, rtol=2e-5)


def _check_slip_percent(frame, err, tmp_path):
    assert float(by_label(frame, "half")["slip [-]"]) == 0.5


def _check_laws(frame, err, tmp_path):
    assert by_label(frame, "law1")["law [-]"] == "1-x^k"
    assert by_label(frame, "law2")["law [-]"] == "(1-x)^k"
    assert by_label(frame, "law1")["sinkage [m]"] != by_label(frame, "law2")["sinkage [m]"]


def _check_formula_text(frame, err, tmp_path):
    from openpyxl import load_workbook

    sheet = load_workbook(tmp_path / "results.xlsx").active
    header = [c.value for c in sheet[1]]
    label = "case [-]" if "case [-]" in header else "case"     # the label's header as written
    cell = sheet.cell(row=2, column=header.index(label) + 1)
    assert cell.data_type == "s" and cell.value == "=1+1"
    for c in sheet[2]:
        assert c.data_type != "f", f"formula written: {c.coordinate} {c.value!r}"


def _check_same_file(frame, err, tmp_path):
    assert (tmp_path / "cases.csv").read_text(encoding="utf-8") == csv_text([GOOD, GOOD2])


def _check_duplicate_named_twice(frame, err, tmp_path):
    line = message_line(err, ("appears twice",))
    assert line.count("load [kgf]") >= 2, line


def _check_q_from_cone_index(frame, err, tmp_path):
    # eq. 31: q = 0.7 CI − 0.6 kgf/cm²; CI 4 → 2.2 kgf/cm² (the soil's own q is 2.10)
    assert_allclose(float(by_label(frame, "ci4")["q [Pa]"]), 2.2 * KGF_CM2, rtol=1e-12)


def _check_section_height_with_models(frame, err, tmp_path):
    # the same file with the cone-index models: the refused row stays refused, the given
    # h is used where it is good, and Table 1's (D − rim)/2 where the cell is blank
    out = tmp_path / "models.csv"
    assert main(["predict", str(tmp_path / "cases.csv"), "-o", str(out), "--units", "paper",
                 "--models", "all"]) == 1
    models = read_output(out)
    assert_allclose(float(by_label(models, "good")["section_height [cm]"]), 35.8, rtol=1e-12)
    assert_allclose(float(by_label(models, "good2")["section_height [cm]"]),
                    (132.6 - 24 * 2.54) / 2, rtol=1e-12)
    for label in ("good", "good2"):
        assert np.isfinite(float(by_label(models, label)["brixius_numeric [-]"])), label
    assert np.isnan(float(by_label(models, "bad")["brixius_numeric [-]"]))
    assert np.isnan(float(by_label(models, "bad")["wismer_luth_numeric [-]"]))


def _check_mobility_refused(frame, err, tmp_path):
    """With --mobility too: the refused row stays refused with empty mobility cells, the
    good row gets them."""
    out = tmp_path / "mobility.csv"
    assert main(["predict", str(tmp_path / "cases.csv"), "-o", str(out), "--mobility"]) == 1
    mobile = read_output(out)
    assert by_label(mobile, "bad")["error [-]"] == by_label(frame, "bad")["error [-]"]
    columns = ["minimum_q_towed [Pa]", "minimum_q_self_propelled [Pa]", "operating_slip [-]",
               "maximum_tractive_efficiency [-]"]
    assert np.isnan(by_label(mobile, "bad")[columns].to_numpy(float)).all()
    assert np.isfinite(by_label(mobile, "good")[columns].to_numpy(float)).all()


def _symlink(name):
    return lambda tmp_path: os.symlink(tmp_path / "cases.csv", tmp_path / name)


def _hardlink(name):
    return lambda tmp_path: os.link(tmp_path / "cases.csv", tmp_path / name)


def _folder(name):
    return lambda tmp_path: (tmp_path / name).mkdir()


def _raw_rows(path):
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.reader(f))


def _check_formula_csv(frame, err, tmp_path):
    rows = _raw_rows(tmp_path / "results.csv")
    header, labels = rows[0], [r[0] for r in rows[1:]]
    # a text cell a spreadsheet would run gets an apostrophe; numbers and "+1.5" do not
    assert labels == ["'=1+1", "'-x", "-5", "'@SUM(A1)", "+1.5", "good"], labels
    pull = [r[header.index("drawbar_pull [N]")] for r in rows[1:]]
    assert all(v.startswith("-") and float(v) < 0 for v in pull), pull  # numeric: as is


def _check_apostrophe_read_back(frame, err, tmp_path):
    # the label as written by terra ('=1+1 in the CSV) is read as =1+1, and written again
    # as '=1+1: an output read back as a cases file gives the same output
    assert _raw_rows(tmp_path / "results.csv")[1][0] == "'=1+1"
    again = tmp_path / "again.csv"
    assert main(["predict", str(tmp_path / "results.csv").replace("results", "cases"),
                 "-o", str(again)]) == 0
    assert again.read_bytes() == (tmp_path / "results.csv").read_bytes()
    xlsx = tmp_path / "again.xlsx"
    assert main(["predict", str(tmp_path / "cases.csv"), "-o", str(xlsx)]) == 0
    assert pd.read_excel(xlsx)["case"].tolist()[0] == "=1+1"


def _check_no_rename(frame, err, tmp_path):
    assert "rename it to .csv" not in err, err


def _ole(*streams):
    """The first bytes of an OLE compound file whose directory names *streams*: what
    Office writes for an encrypted workbook ([MS-OFFCRYPTO]) or an Excel 97–2003 file."""
    names = b"".join(name.encode("utf-16-le").ljust(64, b"\x00") + b"\x00" * 64
                     for name in streams)
    return b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + b"\x00" * 504 + names


ENCRYPTED = _ole("Root Entry", "EncryptionInfo", "EncryptedPackage")
OLE_XLS = _ole("Root Entry", "Workbook")
UNCLOSED = (f"case,tire,soil,load [kgf]\ngood,{TIRE},{SOIL},2600\n"
            f'"bad,{TIRE},{SOIL},2600\ngood2,{TIRE},{SOIL},3000\n')
UNCLOSED_LONG = (f"case,tire,soil,load [kgf]\ngood,{TIRE},{SOIL},2600\n"
                 f'"bad{"x" * 300_000},{TIRE},{SOIL},2600\ngood2,{TIRE},{SOIL},3000\n')



# ---- YAML as written (anchors, aliases, merge keys), and what aliases may stand for

def yaml_row(r, indent="  "):
    """One block-style YAML mapping of a row, keys and values as written."""
    lines = [f"{k}: {v}" for k, v in r.items()]
    return f"- {lines[0]}\n" + "".join(f"{indent}{line}\n" for line in lines[1:])


def _list_of(level, per):
    """An anchored list of ``per`` aliases of the level below (l0: of numbers)."""
    items = ", ".join(["7"] * per if level == 0 else [f"*l{level - 1}"] * per)
    return f"  l{level}: &l{level} [{items}]\n"


def nested_aliases(levels, per=9, cell="load [kgf]"):
    """``levels`` lists of ``per`` aliases of the one below, the last in row 2's ``cell``."""
    parts = "".join(_list_of(i, per) for i in range(levels))
    return ("parts:\n" + parts + "cases:\n" + yaml_row(GOOD, "    ").replace("- ", "  - ", 1)
            + yaml_row(row("bad", drop=(cell,)), "    ").replace("- ", "  - ", 1)
            + f"    {cell}: *l{levels - 1}\n")


def merge_bomb(levels, per=9):
    """Mappings that merge ``per`` copies of the one below, ``levels`` deep."""
    keys = ", ".join(f"x{i}: {i}" for i in range(per))
    parts = f"  m0: &m0 {{{keys}}}\n" + "".join(
        f"  m{i}: &m{i} {{<<: [{', '.join([f'*m{i - 1}'] * per)}]}}\n" for i in range(1, levels))
    return "parts:\n" + parts + "cases:\n" + yaml_row(GOOD, "    ").replace("- ", "  - ", 1)


SPIN = row("spin", {"slip [-]": "1.0"})
YAML_MERGE = (yaml_row(GOOD).replace("- case", "- &base\n  case", 1)
              + "- <<: *base\n  case: good2\n  load [kgf]: 3000\n"
              + '- {<<: *base, case: spin, "slip [-]": 1.0}\n')
YAML_MERGE_LIST = f"""parts:
  tire: &tire
    tire: {TIRE}
    inflation_pressure [kgf/cm**2]: 1.2
  soil: &soil
    soil: {SOIL}
cases:
  - <<: [*tire, *soil]
    case: good
    load [kgf]: 2600
  - <<: [*tire, *soil]
    case: good2
    load [kgf]: 3000
"""
YAML_MERGE_CHAIN = (yaml_row(GOOD).replace("- case", "- &base\n  case", 1)
                    + "- &spin\n  <<: *base\n  case: spin\n  slip [-]: 1.0\n"
                    + "- <<: *spin\n  case: spin-heavy\n  load [kgf]: 3000\n")
YAML_SCALAR_ALIASES = f"""- case: good
  tire: &t {TIRE}
  soil: &s {SOIL}
  load [kgf]: 2600
  inflation_pressure [kgf/cm**2]: &p 1.2
- case: good2
  tire: *t
  soil: *s
  load [kgf]: 3000
  inflation_pressure [kgf/cm**2]: *p
"""
YAML_RECURSIVE_CELL = yaml_row(GOOD) + yaml_row(bad(drop=("load [kgf]",))) + \
    "  load [kgf]: &r [*r]\n"
YAML_DUPLICATE_KEY = yaml_row(GOOD) + yaml_row(bad({"load [kgf]": "2600"})) + \
    "  load [kgf]: 3000\n"
YAML_DUPLICATE_QUOTED_KEY = yaml_row(GOOD) + yaml_row(bad({"load [kgf]": "2600"})) + \
    '  "load [kgf]": 3000\n'
YAML_DUPLICATE_FLOW = yaml_row(GOOD) + yaml_row(GOOD2) + \
    f"- {{case: bad, tire: {TIRE}, soil: {SOIL}, case: bad2}}\n"
YAML_DUPLICATE_IN_ANCHOR = (yaml_row(GOOD).replace("- case", "- &base\n  case", 1)
                            + "  case: again\n" + "- <<: *base\n  case: good2\n")
YAML_DUPLICATE_CASES_KEY = ("cases:\n" + yaml_row(GOOD, "    ").replace("- ", "  - ", 1)
                            + "cases:\n" + yaml_row(GOOD2, "    ").replace("- ", "  - ", 1))
YAML_TWO_UNITS = yaml_row(GOOD) + yaml_row(bad()) + "  load [N]: 25497\n"
LONG = "x" * 5000


def _check_merges(frame, err, tmp_path):
    if (frame["case [-]"] == "good2").any():
        assert_allclose(_load_si(frame, "good2"), 3000 * KGF, rtol=1e-12)  # own key wins
    for label in ("spin", "spin-heavy"):
        if (frame["case [-]"] == label).any():
            assert float(by_label(frame, label)["slip [-]"]) == 1.0
            assert by_label(frame, label)["tire"] == TIRE                   # from the anchor
    assert float(by_label(frame, "good")["slip [-]"]) == 0.0


def _check_capped(frame, err, tmp_path):
    """Message and ``error`` cell repeat at most 200 characters of the value."""
    line = message_line(err, ("characters cut",))
    assert len(line) < 600, len(line)
    cell = by_label(frame, "bad")["error [-]"]
    assert "characters cut" in cell and len(cell) < 600, len(cell)


def _check_capped_unreadable(frame, err, tmp_path):
    """No run of the long value's character longer than the 200 a message repeats."""
    line = message_line(err, ("characters cut",))
    assert max(len(m[0]) for m in re.finditer(r"(.)\1*", line)) <= 200, len(line)


def _check_models_skip_refused_height(frame, err, tmp_path):
    """With the cone-index models, too: the refused row has no model cells."""
    out = tmp_path / "models.csv"
    assert main(["predict", str(tmp_path / "cases.csv"), "-o", str(out), "--models",
                 "all"]) == 1
    models = read_output(out)
    assert np.isfinite(float(by_label(models, "good")["brixius_numeric [-]"]))
    assert np.isnan(float(by_label(models, "bad")["brixius_numeric [-]"]))
    assert np.isnan(float(by_label(models, "bad")["turnage_numeric [-]"]))


def _check_recursive(frame, err, tmp_path):
    assert "[[...]]" in by_label(frame, "bad")["error [-]"]


# ---- rows with fewer values than columns

SHORT_HEADER = "case,tire,soil,load [kgf],inflation_pressure [kgf/cm**2]"
SHORT = (f"{SHORT_HEADER}\ngood,{TIRE},{SOIL},2600,1.2\nbad,{TIRE},{SOIL},2600\n"
         f"good2,{TIRE},{SOIL},3000,1.2\n")
SHORT_QUOTED = (f'{SHORT_HEADER}\n"good",{TIRE},{SOIL},2600,1.2\n"bad, quoted",{TIRE},{SOIL},2600\n'
                f'"good2",{TIRE},{SOIL},3000,1.2\n')
SHORT_LABEL_ONLY = f"{SHORT_HEADER}\ngood,{TIRE},{SOIL},2600,1.2\nbad\n"
SHORT_HEADER_TRAILING = (f"{SHORT_HEADER},\ngood,{TIRE},{SOIL},2600,1.2\n"
                         f"good2,{TIRE},{SOIL},3000,1.2\n")
BLANK_LINE_INSIDE = f"{SHORT_HEADER}\ngood,{TIRE},{SOIL},2600,1.2\n   \ngood2,{TIRE},{SOIL},3000,1.2\n"


def _check_short_in_parts(frame, err, tmp_path):
    """Read in parts of one row, the short row is refused alike and the output the same."""
    out = tmp_path / "parts.csv"
    assert main(["predict", str(tmp_path / "cases.csv"), "-o", str(out),
                 "--partition-rows", "1"]) == 1
    assert out.read_bytes() == (tmp_path / "results.csv").read_bytes()


RANGE_UNITS = {"shear_modulus": "cm", "deflection": "cm", "carcass_pressure": "kgf/cm**2",
               "q": "kgf/cm**2"}


def ranged(label, **cells):
    """A row with inputs and ranges (``shear_modulus_low=...``) in the paper's units."""
    return row(label, {f"{name} [{RANGE_UNITS[name.rpartition('_')[0] or name]}]"
                       if name not in RANGE_UNITS else f"{name} [{RANGE_UNITS[name]}]": value
                       for name, value in cells.items()})

TEXT_LOAD_KGF_DOT_1 = ("case,tire,soil,load [kgf].1\n"
                       f"good,{TIRE},{SOIL},2600\ngood2,{TIRE},{SOIL},3000\n")
TEXT_DUPLICATE = ("case,tire,soil,load [kgf],load [kgf]\n"
                  f"good,{TIRE},{SOIL},2600,2600\ngood2,{TIRE},{SOIL},3000,3000\n")
TEXT_DUPLICATE_UNITS = ("case,tire,soil,load [kgf],load [N]\n"
                        f"good,{TIRE},{SOIL},2600,25497\ngood2,{TIRE},{SOIL},3000,29420\n")
TWO_GOOD = csv_text([GOOD, GOOD2])
LINES = TWO_GOOD.splitlines()
# quoted values, and a last record of one quoted value holding line breaks (a blank row,
# with one delimiter too many: read line by line, where unclosed quotes are looked for)
QUOTED_LINE_BREAK = TWO_GOOD.replace(f"good2,{TIRE}", f'"good2",{TIRE}').replace(
    f"good,{TIRE},{SOIL}", f'good,"{TIRE}",{SOIL}') + '"\n\n",,,,,\n'

CATALOGUE = [
    # ---- cells that are not numbers as terra reads them
    pytest.param(refused([GOOD, bad({"load [kgf]": "(2600"})], "cx",
                         "row 2", "load [kgf]", "'(2600'", "a number"), id="paren-open"),
    pytest.param(refused([bad({"load [kgf]": "2600 kgf)"}), GOOD], "xc",
                         "row 1", "load [kgf]", "'2600 kgf)'", "not understood"),
                 id="paren-close"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "nan"})], "cx",
                         "row 2", "load [kgf]", "'nan'", "a number"), id="nan"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "inf"})], "cx",
                         "row 2", "load [kgf]", "'inf'", "a finite number"), id="inf"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "1e400"})], "cx",
                         "row 2", "load [kgf]", "'1e400'", "a finite number"), id="1e400"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "=SUM(A1)"})], "cx",
                         "row 2", "load [kgf]", "'=SUM(A1)'", "formula"),
                 id="formula-in-numeric-column"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "2 600"}), GOOD2], "cxc",
                         "row 2", "load [kgf]", "'2 600'", "a number"), id="space-in-number"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "1_000"})], "cx",
                         "row 2", "load [kgf]", "'1_000'", "a number"),
                 id="underscore-in-number"),
    pytest.param(refused([GOOD, bad({"inflation_pressure [kgf/cm**2]": "1,5"}), GOOD2], "cxc",
                         "row 2", "inflation_pressure [kgf/cm**2]", "'1,5'", "1.5",
                         delimiter=";"), id="decimal-comma-semicolon-file"),
    pytest.param(refused([GOOD, bad({"inflation_pressure [kgf/cm**2]": "1,5"}), GOOD2], "cxc",
                         "row 2", "1.5"), id="decimal-comma-comma-file"),
    # ---- values outside the model's domain
    pytest.param(refused([GOOD, bad({"load [kgf]": "0"})], "cx",
                         "row 2", "load [kgf]", "'0'", "> 0 kgf"), id="zero-load"),
    pytest.param(refused([bad({"width [cm]": "-36.7"}), GOOD], "xc",
                         "row 1", "width [cm]", "'-36.7'", "> 0 cm"), id="negative-width"),
    pytest.param(refused([GOOD, bad({"carcass_pressure [kgf/cm**2]": "-0.5"})], "cx",
                         "row 2", "carcass_pressure [kgf/cm**2]", "'-0.5'", "≥ 0 kgf/cm**2"),
                 id="negative-carcass-pressure"),
    pytest.param(refused([row("good", {"slip [-]": "1"}), bad({"slip [-]": "1.5"})], "cx",
                         "row 2", "slip [-]", "'1.5'", "≤ 1"), id="slip-1.5"),
    pytest.param(refused([row("half", {"slip [-]": "50 %"}), bad({"slip [-]": "150 %"})], "cx",
                         "row 2", "slip [-]", "'150 %'", "≤ 1", check=_check_slip_percent),
                 id="slip-150-percent"),
    pytest.param(refused([GOOD, bad({"inflation_pressure [kgf/cm**2]": "0",
                                     "carcass_pressure [kgf/cm**2]": "0"})], "cx",
                         "row 2", "inflation_pressure [kgf/cm**2]", "'0'", "p0 + pi > 0"),
                 id="zero-inflation-and-carcass"),
    pytest.param(refused([GOOD, bad({"k": "0"})], "cx", "row 2", "k", "'0'", "> 0"),
                 id="k-zero-unitless-header"),
    pytest.param(refused([GOOD, bad({"rigid_rolling_resistance_coefficient [-]": "1"})], "cx",
                         "row 2", "rigid_rolling_resistance_coefficient [-]", "'1'", "< 1"),
                 id="rigid-rolling-resistance-1"),
    pytest.param(refused([row("good", {"friction_angle [deg]": "29"}),
                          bad({"friction_angle [deg]": "95"})], "cx",
                         "row 2", "friction_angle [deg]", "'95'", "< 90 deg"),
                 id="friction-angle-95-deg"),
    # ---- what a tire must do to count as moving (terra predict --mobility)
    pytest.param(refused([row("good", {"required_pull [kgf]": "100"}),
                          bad({"required_pull [kgf]": "-5"})], "cx",
                         "row 2", "required_pull [kgf]", "'-5'", "≥ 0 kgf",
                         check=_check_mobility_refused), id="required-pull-negative"),
    pytest.param(refused([GOOD, bad({"required_pull [kgf]": "lots"})], "cx",
                         "row 2", "required_pull [kgf]", "'lots'", "a number"),
                 id="required-pull-text"),
    pytest.param(refused([row("good", {"maximum_slip [-]": "0.3"}),
                          bad({"maximum_slip [-]": "0"})], "cx",
                         "row 2", "maximum_slip [-]", "'0'", "> 0 and ≤ 1"),
                 id="maximum-slip-zero"),
    pytest.param(refused([GOOD, bad({"maximum_slip [-]": "1.5"})], "cx",
                         "row 2", "maximum_slip [-]", "'1.5'", "> 0 and ≤ 1"),
                 id="maximum-slip-1.5"),
    pytest.param(refused([row("good", {"maximum_sinkage [cm]": "20"}),
                          bad({"maximum_sinkage [cm]": "0"})], "cx",
                         "row 2", "maximum_sinkage [cm]", "'0'", "> 0 cm",
                         check=_check_mobility_refused), id="maximum-sinkage-zero"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "50000"})], "cx",
                         "row 2", "load [kgf]", "'50000'", "below the radius"),
                 id="huge-load-deflection-beyond-radius"),
    pytest.param(refused([row("good", {"deflection [cm]": "4"}), bad({"deflection [cm]": "70"})],
                         "cx", "row 2", "deflection [cm]", "'70'", "< the radius",
                         "66.3 cm"), id="given-deflection-beyond-radius"),
    pytest.param(refused([row("ci4", {"cone_index [kgf/cm**2]": "4"}),
                          bad({"cone_index [kgf/cm**2]": "0.5"})], "cx",
                         "row 2", "cone_index [kgf/cm**2]", "'0.5'", "eq. 31 gives q ≤ 0",
                         check=_check_q_from_cone_index), id="cone-index-0.5-q-not-positive"),
    pytest.param(refused([GOOD, bad({"q [kgf/cm**2]": "2.1", "cone_index [kgf/cm**2]": "4"})],
                         "cx", "row 2", "cone_index [kgf/cm**2]", "'4'", "give one of them"),
                 id="q-and-cone-index-both"),
    pytest.param(refused([row("good", {"section_height [cm]": "35.8"}),
                          bad({"section_height [cm]": "0"}), GOOD2], "cxc",
                         "row 2", "section_height [cm]", "'0'", "> 0 cm",
                         check=_check_section_height_with_models),
                 id="zero-section-height"),
    pytest.param(refused([bad({"section_height [cm]": "-35.8"}),
                          row("good", {"section_height [cm]": "35.8"})], "xc",
                         "row 1", "section_height [cm]", "'-35.8'", "> 0 cm"),
                 id="negative-section-height"),
    # ---- units: bare numbers, units in cells, broken or wrong units in headers
    pytest.param(refused([plain_load("2600 kgf", "good"), plain_load("2600", "bad")], "cx",
                         "row 2", "load", "'2600'", "load [kgf]"),
                 id="bare-number-unitless-load"),
    pytest.param(computes([plain_load("2600 kgf", "kgf-in-cell"),
                           plain_load("3000 kgf", "kgf-in-cell2")], check=_check_unit_in_cell),
                 id="unit-in-cell-unitless-header"),
    pytest.param(refused([row("good", {"friction_angle": "29 deg"}),
                          bad({"friction_angle": "29"})], "cx",
                         "row 2", "friction_angle", "'29'", "deg"),
                 id="bare-angle-unitless-header"),
    pytest.param(refused([row("good", {"section_height": "35.8 cm"}),
                          bad({"section_height": "35.8"}), GOOD2], "cxc",
                         "row 2", "section_height", "'35.8'", "section_height [cm]"),
                 id="bare-number-unitless-section-height"),
    pytest.param(computes([row("kN", {"load [kgf]": "26 kN"}), GOOD], check=_check_kilonewton),
                 id="kN-in-kgf-column"),
    pytest.param(computes([row("pct", {"slip [%]": "100"}), row("half", {"slip [%]": "50"})],
                          check=_check_slip_percent), id="slip-percent-header"),
    pytest.param(unreadable("load [kgf].1", "one pair of brackets", fmt="text",
                            content=TEXT_LOAD_KGF_DOT_1), id="broken-header-kgf].1"),
    pytest.param(unreadable("load [m]", "'m'", "a unit of N",
                            rows=[row("good", {"load [m]": "2600"}, drop=("load [kgf]",))]),
                 id="unit-of-wrong-dimension"),
    pytest.param(unreadable("load [kgg]", "'kgg'", "not understood",
                            rows=[row("good", {"load [kgg]": "2600"}, drop=("load [kgf]",))]),
                 id="unknown-unit"),
    pytest.param(unreadable("tire [kgf]", "takes no unit",
                            rows=[row("good", {"tire [kgf]": TIRE}, drop=("tire",))]),
                 id="unit-on-text-column"),
    # ---- columns
    pytest.param(unreadable("lod [kgf]", "unknown column 'lod'", "did you mean 'load'",
                            rows=[row("good", {"lod [kgf]": "2600"}, drop=("load [kgf]",))]),
                 id="unknown-column"),
    pytest.param(unreadable("load [kgf]", "appears twice", fmt="text", content=TEXT_DUPLICATE,
                            check=_check_duplicate_named_twice), id="duplicate-column"),
    pytest.param(unreadable("load [kgf]", "load [N]", "appears twice", fmt="text",
                            content=TEXT_DUPLICATE_UNITS), id="duplicate-column-other-unit"),
    # ---- ids, laws, falling back on the ids
    pytest.param(refused([GOOD, bad({"tire": "14.00-24-99PR-XX"})], "cx",
                         "row 2", "tire", "'14.00-24-99PR-XX'", "a bundled id", TIRE),
                 id="unknown-tire-id"),
    pytest.param(refused([bad({"soil": "volcanic-clay"}), GOOD], "xc",
                         "row 1", "soil", "'volcanic-clay'", "a bundled id", SOIL),
                 id="unknown-soil-id"),
    pytest.param(refused([GOOD, bad({"tire": ""})], "cx",
                         "row 2", "diameter", "missing", "a tire id that supplies it"),
                 id="no-tire-id-no-diameter"),
    pytest.param(refused([row("good", {"law": "1-x^k"}), bad({"law": "1-x^2"})], "cx",
                         "row 2", "law", "'1-x^2'", "1-x^k, (1-x)^k"), id="unknown-law"),
    pytest.param(computes([row("law1", {"law": "1-x^k"}), row("law2", {"law": "(1-x)^k"}),
                           row("default", {"law": ""})], check=_check_laws), id="mixed-laws"),
    pytest.param(computes([row("blank", {"load [kgf]": "", "inflation_pressure [kgf/cm**2]": ""}),
                           GOOD], check=_check_table1_fallback),
                 id="empty-cells-fall-back-on-ids"),
    pytest.param(computes([row("blank", {"load [kgf]": '""',
                                         "inflation_pressure [kgf/cm**2]": '""'}), GOOD],
                          check=_check_table1_fallback), id="quoted-empty-cells"),
    # ---- implausible but legal: computed and flagged
    pytest.param(computes([row("ci4", {"cone_index [kgf/cm**2]": "4"}),
                           row("ci6", {"cone_index [kgf/cm**2]": "6"})],
                          warnings={"ci6": "outside 2.5–4.7", "ci4": ""}),
                 id="cone-index-6-warning"),
    pytest.param(computes([row("phi29", {"friction_angle [deg]": "29"}),
                           row("phi0.5", {"friction_angle [deg]": "0.5"})],
                          warnings={"phi0.5": "radians meant", "phi29": ""}),
                 id="friction-angle-0.5-deg-warning"),
    # ---- CSV dialects
    pytest.param(computes([GOOD, GOOD2], delimiter=";"), id="semicolon-file"),
    pytest.param(computes([GOOD, GOOD2], delimiter="\t"), id="tab-file"),
    pytest.param(computes([GOOD, GOOD2], fmt="text",
                          content="\n".join(line + "," for line in LINES) + "\n"),
                 id="trailing-commas"),
    pytest.param(computes([GOOD, GOOD2], fmt="text", content=TWO_GOOD + "\n,,,,\n\n \n"),
                 id="blank-trailing-rows"),
    pytest.param(computes([GOOD, GOOD2], fmt="text",
                          content=b"\xef\xbb\xbf" + TWO_GOOD.encode()), id="utf8-bom"),
    pytest.param(unreadable("UTF-8", fmt="text",
                            content=TWO_GOOD.replace("good2", "gr\u00fcn").encode("latin-1")),
                 id="not-utf8"),
    pytest.param(unreadable("no data rows", fmt="text", content=LINES[0] + "\n"),
                 id="header-only"),
    pytest.param(unreadable("empty", fmt="text", content=""), id="empty-file"),
    # ---- file types, names, in and out
    pytest.param(unreadable("would overwrite", rows=[GOOD, GOOD2], out="cases.csv",
                            check=_check_same_file), id="same-file-in-and-out"),
    pytest.param(unreadable("results.json", "'.json'", ".csv, .xlsx", rows=[GOOD, GOOD2],
                            out="results.json"), id="output-json"),
    pytest.param(unreadable("cases.txt", "'.txt'", ".csv, .xlsx, .yaml", rows=[GOOD],
                            name="cases.txt"), id="input-txt"),
    pytest.param(unreadable("missing.csv", "no such file", fmt="none", name="missing.csv"),
                 id="missing-file"),
    pytest.param(unreadable("cases.xlsx", "not an XLSX file", "rename it to .csv",
                            rows=[GOOD, GOOD2], name="cases.xlsx"), id="csv-named-xlsx"),
    pytest.param(unreadable("cases.csv", "XLSX", "rename it to .xlsx", rows=[GOOD, GOOD2],
                            fmt="xlsx"), id="xlsx-named-csv"),
    # ---- XLSX
    pytest.param(computes([row("=1+1"), GOOD], out="results.xlsx", check=_check_formula_text),
                 id="formula-label-to-xlsx"),
    pytest.param(refused([row("good", {"load [kgf]": 2600}), bad({"load [kgf]": 0})], "cx",
                         "row 2", "load [kgf]", "'0'", "> 0 kgf", fmt="xlsx",
                         name="cases.xlsx"), id="xlsx-numeric-zero-load"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "0"})], "cx",
                         "row 2", "load [kgf]", "'0'", "> 0 kgf", fmt="xlsx", name="cases.xlsx",
                         content={"notes": [{"what": "not cases", "load": "x"}],
                                  "cases": [GOOD, bad({"load [kgf]": "0"})]}),
                 id="xlsx-two-sheets-one-named-cases"),
    pytest.param(unreadable("'first'", "'second'", "a sheet named 'cases'", fmt="xlsx",
                            name="cases.xlsx", content={"first": [GOOD], "second": [GOOD2]}),
                 id="xlsx-two-sheets-none-named-cases"),
    # ---- YAML
    pytest.param(computes([GOOD, GOOD2], fmt="yaml", name="cases.yaml",
                          content={"cases": [GOOD, GOOD2]}), id="yaml-cases-key"),
    pytest.param(computes([row("good", {"load [kgf]": 2600}),
                           row("kgf", {"load [kgf]": "3000 kgf"})],
                          fmt="yaml", name="cases.yaml"), id="yaml-list-of-mappings"),
    pytest.param(refused([GOOD, bad({"load [kgf]": [2600, 3000]})], "cx",
                         "row 2", "load [kgf]", "[2600, 3000]", "a single value",
                         fmt="yaml", name="cases.yaml"), id="yaml-list-value"),
    pytest.param(refused([GOOD, {"case": ""}, GOOD2], "cxc", "row 2", "mapping", fmt="yaml",
                         name="cases.yaml", content=[GOOD, "just a text", GOOD2]),
                 id="yaml-row-not-a-mapping"),
    # ---- the output is the input, by another path; an output that cannot be written
    pytest.param(unreadable("link.csv", "would overwrite the cases file", rows=[GOOD, GOOD2],
                            out="link.csv", setup=_symlink("link.csv"),
                            check=_check_same_file), id="same-file-through-symlink"),
    pytest.param(unreadable("hard.csv", "would overwrite the cases file", rows=[GOOD, GOOD2],
                            out="hard.csv", setup=_hardlink("hard.csv"),
                            check=_check_same_file), id="same-file-through-hard-link"),
    pytest.param(unreadable("would overwrite the cases file", rows=[GOOD, GOOD2],
                            out="sub/../cases.csv", setup=_folder("sub"),
                            check=_check_same_file), id="same-file-other-spelling"),
    pytest.param(unreadable("cases.csv/results.csv", "is a file, not a folder", rows=[GOOD],
                            out="cases.csv/results.csv"), id="output-under-a-file"),
    pytest.param(unreadable("results.csv", "is a folder, not a file", rows=[GOOD],
                            setup=_folder("results.csv")), id="output-is-a-folder"),
    # ---- formula-like labels: text in every output, read back as written
    pytest.param(computes([row("=1+1"), row("-x"), row("-5"), row("@SUM(A1)"), row("+1.5"),
                           GOOD], check=_check_formula_csv), id="formula-label-to-csv"),
    pytest.param(computes([row("'=1+1"), GOOD], check=_check_apostrophe_read_back),
                 id="formula-label-read-back-from-csv-output"),
    # ---- XLSX cells that hold no value
    pytest.param(refused([GOOD, bad({"load [kgf]": Formula("=2000+600")})], "cx",
                         "row 2", "load [kgf]", "'=2000+600'", "no saved value",
                         "open and save the file in Excel, or write the value", fmt="xlsx",
                         name="cases.xlsx"), id="xlsx-formula-without-saved-value"),
    pytest.param(refused([bad({"tire": Formula('="14.00-24-10PR-FG"')}), GOOD], "xc",
                         "row 1", "tire", "formula", "no saved value", fmt="xlsx",
                         name="cases.xlsx"), id="xlsx-formula-in-text-column"),
    pytest.param(refused([GOOD, bad({"load [kgf]": ErrorValue("#DIV/0!")}), GOOD2], "cxc",
                         "row 2", "load [kgf]", "'#DIV/0!'", "error value",
                         "correct the formula", fmt="xlsx", name="cases.xlsx"),
                 id="xlsx-error-value-div0"),
    # the last row holds an error value and nothing else: a refused row, not a blank one
    pytest.param(refused([GOOD, {"load [kgf]": ErrorValue("#DIV/0!")}], "cx", "row 2",
                         "load [kgf]", "'#DIV/0!'", "error value", fmt="xlsx",
                         name="cases.xlsx"), id="xlsx-last-row-only-an-error-value"),
    pytest.param(refused([GOOD, bad({"inflation_pressure [kgf/cm**2]": ErrorValue("#N/A")})],
                         "cx", "row 2", "inflation_pressure [kgf/cm**2]", "'#N/A'",
                         "error value", fmt="xlsx", name="cases.xlsx"),
                 id="xlsx-error-value-na"),
    pytest.param(unreadable("column F", "a header is text, not a formula", "'=LEFT(A1)'",
                            fmt="xlsx",
                            name="cases.xlsx", rows=[row("good", {"=LEFT(A1)": "1"})]),
                 id="xlsx-formula-header"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "NA"})], "cx",
                         "row 2", "load [kgf]", "'NA'", "a number", fmt="xlsx",
                         name="cases.xlsx"), id="xlsx-text-NA-is-text-as-in-csv"),
    # ---- encrypted and legacy workbooks
    pytest.param(unreadable("cases.xlsx", "encrypted", "without a password", fmt="text",
                            name="cases.xlsx", content=ENCRYPTED, check=_check_no_rename),
                 id="xlsx-encrypted"),
    pytest.param(unreadable("cases.csv", "encrypted", "without a password", fmt="text",
                            content=ENCRYPTED, check=_check_no_rename),
                 id="encrypted-workbook-named-csv"),
    pytest.param(unreadable("cases.xlsx", "97–2003", "saved as XLSX", fmt="text",
                            name="cases.xlsx", content=OLE_XLS, check=_check_no_rename),
                 id="xls-named-xlsx"),
    # ---- NUL characters, unclosed quotes, lines too long: named, cut, never echoed whole
    pytest.param(unreadable("cases.csv", "NUL bytes", "not a text file", fmt="text",
                            content=b"\x00" * 5600), id="file-of-nul-bytes"),
    pytest.param(refused([GOOD, row("b\x00ad")], "cx", "row 2", "case", "'b\\x00ad'",
                         "without NUL characters"), id="nul-in-label"),
    pytest.param(refused([bad({"tire": TIRE + "\x00"}), GOOD], "xc", "row 1", "tire",
                         "without NUL characters"), id="nul-in-tire-id"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "26\x0000"})], "cx", "row 2", "load [kgf]",
                         "'26\\x0000'", "a number"), id="nul-in-number"),
    pytest.param(unreadable("row 2", "the quote at line 3", "never closed", "'\"bad",
                            fmt="text", content=UNCLOSED), id="unclosed-quote"),
    pytest.param(unreadable("row 2", "the quote at line 3", "never closed", "characters cut",
                            fmt="text", content=UNCLOSED_LONG), id="unclosed-quote-long-line"),
    pytest.param(unreadable("line 1", "never closed", fmt="text",
                            content='"' + TWO_GOOD), id="unclosed-quote-in-header"),
    pytest.param(computes([GOOD, GOOD2], fmt="text", content=QUOTED_LINE_BREAK),
                 id="quoted-line-break-is-one-value"),
    pytest.param(unreadable("column 1", "is not a column name", "characters cut",
                            fmt="text", content="x" * 140_000 + "," + TWO_GOOD),
                 id="header-over-128-kB"),
    pytest.param(refused([GOOD, bad({"load [kgf]": "26" + "0" * 298 + "x"})], "cx", "row 2",
                         "load [kgf]", "'2600000", "characters cut"), id="300-character-value-cut"),
    # ---- YAML anchors, aliases and merge keys: they work; an alias bomb is refused
    pytest.param(computes([GOOD, GOOD2, SPIN], fmt="text", name="cases.yaml",
                          content=YAML_MERGE, check=_check_merges), id="yaml-merge-key"),
    pytest.param(computes([GOOD, GOOD2], fmt="text", name="cases.yaml",
                          content=YAML_MERGE_LIST, check=_check_merges),
                 id="yaml-merge-key-list"),
    pytest.param(computes([GOOD, SPIN, row("spin-heavy", {"slip [-]": "1.0",
                                                          "load [kgf]": "3000"})],
                          fmt="text", name="cases.yaml", content=YAML_MERGE_CHAIN,
                          check=_check_merges), id="yaml-merge-of-a-merge"),
    pytest.param(computes([GOOD, GOOD2], fmt="text", name="cases.yaml",
                          content=YAML_SCALAR_ALIASES), id="yaml-scalar-aliases"),
    pytest.param(refused([GOOD, bad()], "cx", "row 2", "load [kgf]", "characters cut",
                         "a single value", fmt="text", name="cases.yaml",
                         content=nested_aliases(3), check=_check_capped),
                 id="yaml-nested-aliases-in-a-cell-capped"),
    pytest.param(refused([GOOD, bad()], "cx", "row 2", "load [kgf]", "'[[...]]'",
                         "a single value", fmt="text", name="cases.yaml",
                         content=YAML_RECURSIVE_CELL, check=_check_recursive),
                 id="yaml-alias-inside-its-own-anchor"),
    pytest.param(unreadable("cases.yaml", "stand for more than 10,000 nodes", "by line",
                            "write the values out", fmt="text", name="cases.yaml",
                            content=nested_aliases(9)), id="yaml-alias-bomb-nine-levels"),
    pytest.param(unreadable("cases.yaml", "stand for more than 10,000 nodes", fmt="text",
                            name="cases.yaml", content=nested_aliases(5, per=10)),
                 id="yaml-alias-bomb-five-levels-of-ten"),
    pytest.param(unreadable("cases.yaml", "stand for more than 10,000 nodes", fmt="text",
                            name="cases.yaml", content=merge_bomb(9)),
                 id="yaml-merge-key-bomb"),
    # ---- YAML keys written twice (a CSV column written twice is refused too)
    pytest.param(unreadable("cases.yaml", "row 2", "load [kgf]", "written twice (lines",
                            "each key once", fmt="text", name="cases.yaml",
                            content=YAML_DUPLICATE_KEY), id="yaml-duplicate-key"),
    pytest.param(unreadable("cases.yaml", "row 2", "load [kgf]", "written twice", fmt="text",
                            name="cases.yaml", content=YAML_DUPLICATE_QUOTED_KEY),
                 id="yaml-duplicate-key-quoted-once"),
    pytest.param(unreadable("cases.yaml", "row 3", "case", "written twice (lines 11 and 11)",
                            fmt="text", name="cases.yaml", content=YAML_DUPLICATE_FLOW),
                 id="yaml-duplicate-key-flow-mapping"),
    pytest.param(unreadable("cases.yaml", "row 1", "case", "written twice (lines 2 and 7)",
                            fmt="text", name="cases.yaml", content=YAML_DUPLICATE_IN_ANCHOR),
                 id="yaml-duplicate-key-in-an-anchor"),
    pytest.param(unreadable("cases.yaml", "cases", "written twice (lines 1 and 7)",
                            fmt="text", name="cases.yaml", content=YAML_DUPLICATE_CASES_KEY),
                 id="yaml-duplicate-cases-key"),
    pytest.param(unreadable("cases.yaml", "load [N]", "appears twice", fmt="text",
                            name="cases.yaml", content=YAML_TWO_UNITS),
                 id="yaml-one-input-in-two-units"),
    # ---- long values: a message repeats at most 200 characters of one
    pytest.param(refused([GOOD, bad({"load [kgf]": LONG})], "cx", "row 2", "load [kgf]",
                         "(4800 characters cut)", "a number", check=_check_capped),
                 id="long-cell-capped"),
    pytest.param(refused([GOOD, bad({"load [kgf]": LONG})], "cx", "row 2", "load [kgf]",
                         "(4800 characters cut)", fmt="yaml", name="cases.yaml",
                         check=_check_capped), id="yaml-long-cell-capped"),
    pytest.param(unreadable("is not a column name", "characters cut", fmt="text",
                            name="cases.yaml",
                            content=yaml_row(GOOD) + f"  ? {'z' * 3000} [-]\n  : 1\n",
                            check=_check_capped_unreadable), id="yaml-long-unknown-key-capped"),
    pytest.param(unreadable("is not understood", "characters cut",
                            rows=[row("good", {f"load [{'k' * 300}]": "2600"},
                                      drop=("load [kgf]",))],
                            check=_check_capped_unreadable), id="long-unit-capped"),
    # ---- section height: part of the radius; h/b beside Table 1's tires
    pytest.param(refused([row("good", {"section_height [cm]": "35.8"}),
                          bad({"section_height [cm]": "500"})], "cx",
                         "row 2", "section_height [cm]", "'500'", "< D/2 = 66.3 cm",
                         warnings={"good": ""}, check=_check_models_skip_refused_height),
                 id="section-height-500-cm"),
    pytest.param(refused([row("good", {"section_height [cm]": "35.8"}),
                          bad({"section_height [cm]": "66.3"})], "cx",
                         "row 2", "section_height [cm]", "'66.3'", "< D/2 = 66.3 cm"),
                 id="section-height-half-the-diameter"),
    pytest.param(refused([bad({"section_height [mm]": "663"}),
                          row("good", {"section_height [mm]": "358"})], "xc",
                         "row 1", "section_height [mm]", "'663'", "< D/2 = 663 mm"),
                 id="section-height-half-the-diameter-in-mm"),
    pytest.param(refused([GOOD, bad({"section_height": "0.7 m"})], "cx",
                         "row 2", "section_height", "'0.7 m'", "< D/2 = 66.3 cm"),
                 id="section-height-unit-in-cell"),
    pytest.param(refused([GOOD, bad({"diameter [cm]": "100", "section_height [cm]": "50"})],
                         "cx", "row 2", "section_height [cm]", "'50'", "< D/2 = 50 cm"),
                 id="section-height-half-the-rows-own-diameter"),
    pytest.param(computes([row("good", {"section_height [cm]": "35.8"}),
                           row("tall", {"section_height [cm]": "66.2"})],
                          warnings={"good": "", "tall": "h/b = 1.8 is outside 0.48–1.00"}),
                 id="section-height-just-below-half-the-diameter"),
    pytest.param(computes([row("good", {"section_height [cm]": "35.8"}),
                           row("flat", {"section_height [cm]": "10"})],
                          warnings={"good": "", "flat": "derived from Table 1"}),
                 id="section-height-low-ratio-warning"),
    pytest.param(computes([GOOD, row("big", {"diameter [cm]": "200"})],
                          warnings={"good": "", "big": "h/b = 1.89 is outside"}),
                 id="section-height-derived-from-the-rows-own-diameter"),
    # ---- rows with fewer values than columns: refused, as rows with more are
    pytest.param(refused([GOOD, bad(), GOOD2], "cxc", "row 2", "4 values in a row of 5 columns",
                         "an empty cell for a value left out", fmt="text", content=SHORT,
                         check=_check_short_in_parts), id="short-row"),
    pytest.param(refused([GOOD, bad(), GOOD2], "cxc", "row 2", "4 values in a row of 5",
                         fmt="text", content=SHORT.replace(",", ";")), id="short-row-semicolon"),
    pytest.param(refused([GOOD, bad(), GOOD2], "cxc", "row 2", "4 values in a row of 5",
                         fmt="text", content=SHORT.replace(",", "\t")), id="short-row-tab"),
    pytest.param(refused([GOOD, row("bad, quoted"), GOOD2], "cxc",
                         "row 2", "4 values in a row of 5", fmt="text", content=SHORT_QUOTED),
                 id="short-row-quoted-delimiter"),
    pytest.param(refused([GOOD, bad()], "cx", "row 2", "1 values in a row of 5", fmt="text",
                         content=SHORT_LABEL_ONLY), id="short-row-label-only"),
    pytest.param(computes([GOOD, GOOD2], fmt="text", content=SHORT_HEADER_TRAILING),
                 id="header-trailing-delimiter-rows-without"),
    pytest.param(computes([GOOD, GOOD2], fmt="text", content=BLANK_LINE_INSIDE),
                 id="blank-line-between-rows"),
    # ---- a value and the case's own range for it: outside it, flagged
    pytest.param(computes([ranged("inside", shear_modulus="1.5", shear_modulus_low="1",
                                  shear_modulus_high="2"),
                           ranged("outside", shear_modulus="5", shear_modulus_low="1",
                                  shear_modulus_high="2")],
                          warnings={"inside": "", "outside": "shear_modulus 5 cm is outside "
                                    "the case's own range 1 cm to 2 cm"}),
                 id="shear-modulus-outside-its-own-range"),
    pytest.param(computes([ranged("end", shear_modulus="2", shear_modulus_low="1",
                                  shear_modulus_high="2"),
                           ranged("assumed", shear_modulus_low="2", shear_modulus_high="3")],
                          warnings={"end": "", "assumed": "shear_modulus 1.5 cm is outside"}),
                 id="assumed-shear-modulus-outside-its-own-range"),
    pytest.param(computes([GOOD, ranged("p0", carcass_pressure_low="0.6",
                                        carcass_pressure_high="0.8")],
                          warnings={"good": "", "p0": "carcass_pressure 0.5 kgf/cm**2 is "
                                    "outside"}), id="carcass-pressure-outside-its-own-range"),
    pytest.param(computes([GOOD, row("k", {"k_low": "1.6", "k_high": "2"})],
                          warnings={"k": "k 1.5 is outside the case's own range 1.6 to 2"}),
                 id="k-outside-its-own-range"),
    pytest.param(computes([GOOD, ranged("delta", deflection_low="0.1", deflection_high="0.2")],
                          warnings={"delta": "(computed on rigid ground) is outside"}),
                 id="computed-deflection-outside-its-own-range"),
    pytest.param(computes([ranged("given", deflection="4", deflection_low="1",
                                  deflection_high="2"), GOOD],
                          warnings={"given": "deflection 4 cm is outside the case's own range "
                                    "1 cm to 2 cm (deflection_low, deflection_high)"}),
                 id="given-deflection-outside-its-own-range"),
    pytest.param(computes([GOOD, row("r0", {
        "rigid_rolling_resistance_coefficient [-]": "0.03",
        "rigid_rolling_resistance_coefficient_low [-]": "0.04",
        "rigid_rolling_resistance_coefficient_high [-]": "0.05"})],
        warnings={"r0": "rigid_rolling_resistance_coefficient 0.03 is outside"}),
        id="rigid-rolling-resistance-outside-its-own-range"),
    pytest.param(computes([GOOD, ranged("q", q_low="1", q_high="2")],
                          warnings={"good": "", "q": "q 2.1 kgf/cm**2 is outside"}),
                 id="q-outside-its-own-range"),
]


def snapshot(folder):
    """Every entry under *folder*: its bytes, or where a link points, or 'folder'."""
    out = {}
    for path in sorted(Path(folder).rglob("*")):
        key = str(path.relative_to(folder))
        if path.is_symlink():
            out[key] = f"link to {os.readlink(path)}"
        elif path.is_dir():
            out[key] = "folder"
        else:
            out[key] = path.read_bytes()
    return out


@pytest.mark.parametrize("case", CATALOGUE)
def test_input(case, tmp_path, capsys, alone):
    src = case.write(tmp_path)
    if case.setup:
        case.setup(tmp_path)
    before = snapshot(tmp_path)
    out = tmp_path / case.out
    code, err, frame = run(src, out, capsys)

    assert "Traceback" not in err, err
    assert code == case.code, err
    assert "\x00" not in err, "a NUL character echoed to the terminal"
    assert all(len(line) < 1500 for line in err.splitlines()), "an echoed value not cut"
    if case.msg:
        line = message_line(err, case.msg)
        if code == 2:
            assert line.startswith("terra predict: error: "), line
    if code == 2:
        assert snapshot(tmp_path) == before, "a file written or changed for an unreadable file"
        if case.check:
            case.check(frame, err, tmp_path)
        return
    assert frame is not None, f"no output written:\n{err}"
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name], "a temporary file left"
    if out.suffix == ".csv":
        assert b"\x00" not in out.read_bytes(), "a NUL character written into the output"

    # computed rows: a state, no error, the same numbers as the row alone
    # as terra reads a label: a NUL never written, the apostrophe of its CSV output removed
    labels = [unguard(r.get("case", "").replace("\x00", "")) for r in case.rows]
    for label, r, state in zip(labels, case.rows, case.states):
        if state != "c":
            continue
        got, ref = by_label(frame, label), alone(r)
        assert got["state [-]"] != "" and got["error [-]"] == "", (label, got["error [-]"])
        assert got["state [-]"] == ref["state [-]"], label
        assert_allclose(got[list(RESULTS)].to_numpy(float), ref[list(RESULTS)].to_numpy(float),
                        rtol=1e-12, atol=0, err_msg=f"row {label!r} differs from it alone")
    for label, text in case.warnings.items():
        warned = by_label(frame, label)["warnings [-]"]
        assert (text in warned) if text else warned == "", (label, warned)
    if case.check:
        case.check(frame, err, tmp_path)

    # refused rows: one stderr line each, and in the output with blank results and the message
    refused_rows = [i for i, s in enumerate(case.states, start=1) if s == "x"]
    assert len(re.findall(r"\brow \d+: ", err)) == len(refused_rows), err
    assert list(frame["case [-]"]) == labels, "every row, good or bad, in the output, in order"
    for i in refused_rows:
        got = frame.iloc[i - 1]
        assert got["state [-]"] == "", got["state [-]"]
        assert np.isnan(got[list(RESULTS)].to_numpy(float)).all()
        parts = [p for p in case.msg if not p.startswith("row ")]
        assert got["error [-]"] and all(p in got["error [-]"] for p in parts), got["error [-]"]


def test_catalogue_is_large_enough():
    assert len(CATALOGUE) >= 137


# --------------------------------------------------------------------------- warnings as errors

@pytest.mark.slow
def test_no_runtime_warning_in_a_subprocess(tmp_path):
    """The installed entry point with RuntimeWarnings as errors: clean messages only."""
    rows = [GOOD, bad({"load [kgf]": "50000"}, label="huge"),
            bad({"load [kgf]": "nan"}, label="nan"),
            bad({"inflation_pressure [kgf/cm**2]": "0", "carcass_pressure [kgf/cm**2]": "0"},
                label="p0"), bad({"cone_index [kgf/cm**2]": "0.5"}, label="ci"),
            bad({"load [kgf]": "1e400"}, label="big")]
    src = tmp_path / "cases.csv"
    src.write_text(csv_text(rows), encoding="utf-8")
    out = tmp_path / "results.csv"
    proc = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "terra.cli",
                           "predict", str(src), "-o", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "RuntimeWarning" not in proc.stderr, proc.stderr
    frame = read_output(out)
    assert (frame["state [-]"] != "").tolist() == [True] + [False] * 5


# --------------------------------------------------------------------------- notebook parameters

def test_notebook_bare_number_load_is_refused():
    with pytest.raises(InputError) as caught:
        resolve_case({"tire": TIRE, "soil": SOIL, "load": 3000})
    text = str(caught.value)
    assert "'3000'" in text and "kgf" in text, text
    assert caught.value.column == "load"


def test_notebook_load_with_unit_is_used():
    table = resolve_case({"tire": TIRE, "soil": SOIL, "load": "3000 kgf"})
    assert not table.errors
    assert_allclose(table.values["load"][0], 3000 * KGF, rtol=1e-12)


def test_an_all_blank_column_means_not_given(tmp_path):
    """A column left blank in every row falls back to the ids, as a blank cell does."""
    src = tmp_path / "cases.csv"
    src.write_text("tire,soil,load [kgf]\n14.00-24-10PR-FG,volcanic-clay-w98.2,\n"
                   "14.00-24-10PR-FG,volcanic-clay-w98.2,\n")
    out = tmp_path / "out.csv"
    assert main(["predict", str(src), "-o", str(out)]) == 0
    from terra.units import KGF
    assert pd.read_csv(out)["load [N]"].tolist() == pytest.approx([2600 * KGF] * 2, rel=1e-12)


def test_notebook_section_height_half_the_diameter_is_refused():
    with pytest.raises(InputError) as caught:
        resolve_case({"tire": TIRE, "soil": SOIL, "section_height": "66.3 cm"})
    assert caught.value.column == "section_height" and caught.value.value == "66.3 cm"
    assert "< D/2 = 66.3 cm" in str(caught.value)
    assert not resolve_case({"tire": TIRE, "soil": SOIL, "section_height": "66.2 cm"}).errors


def test_every_table1_tire_is_inside_table1s_h_over_b():
    """The range is Table 1's own: none of its tires is flagged."""
    from terra.io import paper

    for tire in paper.tire_ids():
        table = resolve_case({"tire": tire, "soil": SOIL})
        assert not table.warnings, (tire, table.warnings)
    lo, hi = paper.section_height_ratios()
    assert_allclose([lo, hi], [0.4822, 1.0], atol=5e-5)    # 66×43-25; the 10.00-20 tires


def test_refused_yaml_leaves_an_existing_output_untouched(tmp_path, capsys):
    """An alias bomb is refused before anything is written: the old results stay."""
    src = tmp_path / "cases.yaml"
    src.write_text(nested_aliases(9), encoding="utf-8")
    out = tmp_path / "results.csv"
    out.write_text("old results\n", encoding="utf-8")
    code, err, _ = run(src, out, capsys)
    assert code == 2 and "stand for more than 10,000 nodes" in err
    assert out.read_text(encoding="utf-8") == "old results\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cases.yaml", "results.csv"]


def test_a_quoted_line_break_is_not_a_short_row(tmp_path):
    """Fields are counted per record, and a record may span lines inside quotes."""
    from terra.io.tables import read_table

    src = tmp_path / "cases.csv"
    src.write_text(f'{SHORT_HEADER}\n"two\nlines",{TIRE},{SOIL},2600,1.2\n'
                   f"good2,{TIRE},{SOIL},3000,1.2\n", encoding="utf-8")
    raw = read_table(src)
    assert raw.errors == {} and raw.rows.tolist() == [1, 2]
    assert raw.frame.iat[0, 0] == "two\nlines"


def test_a_case_given_as_quantities_is_the_case_given_as_text():
    from terra.units import Q_

    as_text = resolve_case({"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2",
                            "load": "2600.5 kgf", "inflation_pressure": "120 kPa"})
    as_quantities = resolve_case({"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2",
                                  "load": Q_(2600.5, "kgf"), "inflation_pressure": Q_(120, "kPa")})
    for name in ("load", "inflation_pressure"):
        assert as_quantities.values[name][0] == as_text.values[name][0]


@pytest.mark.parametrize("end", ["\r", "\r\n"])
def test_a_short_row_is_refused_whatever_the_line_ends(tmp_path, end):
    """A lone CR ends a record as LF does (old Mac files): a short row is refused there too,
    in one pass as in parts, and a quoted line break is still no short row."""
    from terra.io.tables import csv_partitions, read_table

    src = tmp_path / "cases.csv"
    lines = SHORT.splitlines() + [f'"two\nlines",{TIRE},{SOIL},2600,1.2']
    src.write_bytes(end.join(lines).encode("utf-8") + end.encode())
    raw = read_table(src)
    assert raw.rows.tolist() == [1, 2, 3, 4] and list(raw.errors) == [2]
    assert "row 2: 4 values in a row of 5 columns" in str(raw.errors[2])
    assert raw.frame.iat[3, 0] == "two\nlines"
    parts = [read_table(src, part=p) for p in csv_partitions(src, 1)]
    assert [p.rows.tolist() for p in parts] == [[1], [2], [3], [4]]
    assert [list(p.errors) for p in parts] == [[], [2], [], []]
    assert str(parts[1].errors[2]) == str(raw.errors[2])
