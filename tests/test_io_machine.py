"""Machine files (terra.io.machine): the bundled examples load, and every bad field gets
one line naming the file, the axle, the field, the value as written and what is allowed.

The catalogue's machines are synthetic: two axles on the bundled tire 14.00-24-10PR-FG.
"""

import copy
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yaml

from terra.io import cases
from terra.io.errors import InputError
from terra.io.machine import (MAXIMUM_DEFLECTION_RATIO, MachineError, Spec, read_machine,
                              spec)

from conftest import KGF, KGF_CM2

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TIRE = "14.00-24-10PR-FG"
BASE = {"name": "test machine", "tire": TIRE, "inflation_pressure": "1.6 kgf/cm**2",
        "axles": [{"wheels": 2, "load": "2600 kgf", "driven": False},
                  {"wheels": 2, "axle_load": "5000 kgf", "driven": True}]}


def machine_file(tmp_path, change=None, text=None, name="machine.yaml"):
    """A YAML machine file: BASE with ``change(data)`` applied, or ``text`` as written."""
    data = copy.deepcopy(BASE)
    if change:
        change(data)
    path = tmp_path / name
    path.write_text(text if text is not None else yaml.safe_dump(data, sort_keys=False,
                                                                allow_unicode=True))
    return path


def axle(i, **values):
    def change(data):
        data["axles"][i].update({k: v for k, v in values.items() if v is not None})
        for k in [k for k, v in values.items() if v is None]:
            del data["axles"][i][k]
    return change


def top(**values):
    def change(data):
        data.update({k: v for k, v in values.items() if v is not None})
        for k in [k for k, v in values.items() if v is None]:
            del data[k]
    return change


@dataclass
class Bad:
    label: str
    change: object                  # a change to BASE, or the file's text
    expected: tuple                 # parts of the one line, in order


CATALOGUE = [
    Bad("missing name", top(name=None), ("machine.yaml: name: missing; allowed: the machine's "
                                         "name",)),
    Bad("no axles", top(axles=None), ("machine.yaml: axles: missing; allowed: a list of axles",)),
    Bad("an empty list of axles", top(axles=[]), ("axles: '[]' is not allowed", "a list of axles")),
    Bad("an axle that is not a mapping", top(axles=["two wheels"]),
        ("axle 1: axle: 'two wheels' is not allowed", "a mapping of the axle's fields")),
    Bad("no wheels", axle(0, wheels=None), ("axle 1: wheels: missing",)),
    Bad("0 wheels", axle(0, wheels=0), ("axle 1: wheels: '0' is not allowed; allowed: a whole "
                                        "number of wheels on the axle, ≥ 1",)),
    Bad("1.5 wheels", axle(1, wheels=1.5), ("axle 2: wheels: '1.5' is not allowed",
                                            "a whole number of wheels")),
    Bad("wheels as text", axle(0, wheels="two"), ("axle 1: wheels: 'two' is not allowed",)),
    Bad("a negative load", axle(0, load="-2600 kgf"),
        ("axle 1: load: '-2600 kgf' is not allowed; allowed: > 0 kgf",)),
    Bad("a load without its unit", axle(0, load=2600),
        ("axle 1: load: '2600' is not allowed", "a value with a unit, e.g. '2600 kgf'")),
    Bad("a load in a unit of length", axle(0, load="2600 m"),
        ("axle 1: load: '2600 m' is not allowed", "a unit convertible to N")),
    Bad("both load and axle_load", axle(1, load="2500 kgf"),
        ("axle 2: axle_load: given with a load per wheel; allowed: one of load (per wheel) "
         "and axle_load",)),
    Bad("no load", axle(0, load=None), ("axle 1: load: missing", "or the axle_load")),
    Bad("driven not a boolean", axle(0, driven="maybe"),
        ("axle 1: driven: 'maybe' is not allowed; allowed: true or false",)),
    Bad("driven as a number", axle(1, driven=1), ("axle 2: driven: '1' is not allowed",
                                                  "true or false")),
    Bad("driven missing", axle(1, driven=None), ("axle 2: driven: missing; allowed: true or "
                                                 "false",)),
    Bad("an unknown tire id", top(tire="14.00-24-99PR"),
        ("machine.yaml: tire: '14.00-24-99PR' is not allowed; allowed: a bundled id: "
         "10.00-20-10PR-FG",)),
    Bad("an axle's unknown tire id", axle(1, tire="no-such-tire"),
        ("axle 2: tire: 'no-such-tire' is not allowed", "a bundled id")),
    Bad("a tire spec missing its width", top(tire={"diameter": "1326 mm",
                                                   "section_height": "30 cm"}),
        ("machine.yaml: tire: width: missing", "a value with a unit")),
    Bad("a tire spec's unknown field", top(tire={"tire": TIRE, "colour": "black"}),
        ("tire: colour: unknown field 'colour'", "known fields: tire, diameter")),
    Bad("a tire spec's bad value", axle(0, tire={"tire": TIRE,
                                                 "carcass_pressure": "-1 kgf/cm**2"}),
        ("axle 1: tire: carcass_pressure: '-1 kgf/cm**2' is not allowed", "allowed: ≥ 0")),
    Bad("a tire spec without a section height", top(tire={
        "diameter": "1326 mm", "width": "367 mm", "carcass_pressure": "0.5 kgf/cm**2",
        "deflection": "5 cm", "rigid_rolling_resistance_coefficient": 0.03}),
        ("tire: section_height: missing", "for the deflection limit δ/h")),
    Bad("no tire anywhere", top(tire=None), ("axle 1: tire: missing; allowed: a Table 1 tire "
                                             "id or a tire spec",)),
    Bad("a load that deflects the tire to its rim", axle(0, load="60000 kgf"),
        ("axle 1: load: '60000 kgf' is not allowed", "deflection on rigid ground")),
    Bad("no pressure anywhere", top(inflation_pressure=None),
        ("axle 1: inflation_pressure: missing", "pressure_range")),
    Bad("a negative pressure", top(inflation_pressure="-1 kgf/cm**2"),
        ("machine.yaml: inflation_pressure: '-1 kgf/cm**2' is not allowed; allowed: ≥ 0",)),
    Bad("a pressure range with low = high", top(inflation_pressure=None,
                                                pressure_range=["2 kgf/cm**2", "2 kgf/cm**2"]),
        ("pressure_range: \"['2 kgf/cm**2', '2 kgf/cm**2']\" is not allowed",
         "0 ≤ low < high")),
    Bad("a pressure range with low > high", top(inflation_pressure=None, pressure_range={
        "low": "2.5 kgf/cm**2", "high": "1.0 kgf/cm**2"}), ("pressure_range:", "low < high")),
    Bad("a pressure range of one value", top(inflation_pressure=None,
                                             pressure_range="1.5 kgf/cm**2"),
        ("pressure_range: '1.5 kgf/cm**2' is not allowed", "[low, high]")),
    Bad("a pressure range beside a pressure", top(pressure_range=["1 kgf/cm**2",
                                                                  "2 kgf/cm**2"]),
        ("pressure_range: given with an inflation_pressure; allowed: one of inflation_pressure "
         "and pressure_range",)),
    Bad("a grade as text", top(grade="steep"),
        ("machine.yaml: grade: 'steep' is not allowed; allowed: a number, optionally followed "
         "by a unit",)),
    Bad("a grade without its unit", top(grade=8),
        ("grade: '8' is not allowed; allowed: a value with a unit, e.g. '8 %'",)),
    Bad("a grade beyond 100 %", top(grade="150 %"), ("grade: '150 %' is not allowed",
                                                     "between -100 % and 100 %")),
    Bad("a negative required pull", top(required_pull="-100 kgf"),
        ("required_pull: '-100 kgf' is not allowed; allowed: ≥ 0 kgf",)),
    Bad("a maximum slip above 1", top(maximum_slip=1.5),
        ("maximum_slip: '1.5' is not allowed; allowed: > 0 and ≤ 1",)),
    Bad("a deflection limit of 0", top(maximum_deflection_ratio=0),
        ("maximum_deflection_ratio: '0' is not allowed; allowed: > 0 and ≤ 1",)),
    Bad("an unknown field", top(colour="yellow"),
        ("machine.yaml: colour: unknown field 'colour'; allowed: known fields: name, axles",)),
    Bad("an axle's misspelt field", axle(0, wheel=2),
        ("axle 1: wheel: unknown field 'wheel'; allowed: did you mean 'wheels'?",)),
    Bad("a unit on a text field", top(**{"name [kg]": "x", "name": None}),
        ("name [kg]: name takes no unit",)),
    Bad("a field twice, once with its unit", axle(0, **{"load [kgf]": 2600}),
        ("axle 1: load [kgf]: given twice (also as 'load')",)),
    Bad("YAML syntax error", "name: x\naxles: [\n  {wheels: 2\n",
        ("machine.yaml: not valid YAML at line", "allowed: valid YAML")),
    Bad("a key written twice", "name: x\naxles:\n  - wheels: 2\n    wheels: 3\n",
        ("machine.yaml: axle 1: wheels: written twice (lines 3 and 4)",)),
    Bad("a list where the mapping belongs", "- name: x\n", ("machine.yaml: list where a "
                                                           "mapping belongs",)),
]


@pytest.mark.parametrize("case", CATALOGUE, ids=[c.label for c in CATALOGUE])
def test_a_bad_machine_file_gets_one_line_naming_where_and_what(tmp_path, case):
    path = (machine_file(tmp_path, text=case.change) if isinstance(case.change, str)
            else machine_file(tmp_path, case.change))
    with pytest.raises(InputError) as caught:
        read_machine(path)
    text = str(caught.value)
    assert "\n" not in text and "Traceback" not in text
    assert text.startswith(str(path)), text
    at = 0
    for part in case.expected:
        found = text.find(part, at)
        assert found >= 0, f"{part!r} not in {text!r}"
        at = found + len(part)


def test_the_catalogue_base_is_good(tmp_path):
    m = read_machine(machine_file(tmp_path))
    assert [a.load / KGF for a in m.axles] == pytest.approx([2600, 2500], rel=1e-15)
    assert m.inflation_pressure == pytest.approx(1.6 * KGF_CM2, rel=1e-15)
    assert len(m.tires) == 1 and m.required_pull == 0 and m.grade == 0
    assert m.maximum_deflection_ratio == MAXIMUM_DEFLECTION_RATIO and m.maximum_slip == 0.2


@pytest.mark.parametrize("name", ["dumper.yaml", "loader.yaml", "trailer.yaml"])
def test_the_examples_load(name):
    m = read_machine(EXAMPLES / name)
    assert m.name and len(m.axles) == 2 and len(m.tires) == 1
    loads = np.array([a.load for a in m.axles]) / KGF
    assert ((loads >= 2000) & (loads <= 5000)).all()       # Table 1's tires carry 2600–5000 kgf
    driven = [a.driven for a in m.axles]
    assert driven == {"dumper.yaml": [False, True], "loader.yaml": [True, True],
                      "trailer.yaml": [False, False]}[name]


def test_units_in_keys_cells_and_percent_grades(tmp_path):
    m = read_machine(machine_file(tmp_path, lambda d: (
        d["axles"][0].update({"load [kgf]": 2600}), d["axles"][0].pop("load"),
        d.update({"grade": "8 %", "required_pull [kN]": 10, "maximum_slip": 0.3}))))
    assert m.axles[0].load == pytest.approx(2600 * KGF, rel=1e-15)
    assert m.grade == pytest.approx(0.08) and m.required_pull == pytest.approx(1e4)
    assert m.maximum_slip == 0.3


def test_an_axle_load_is_shared_by_its_wheels_and_a_range_replaces_the_pressure(tmp_path):
    m = read_machine(machine_file(tmp_path, top(inflation_pressure=None, pressure_range={
        "low": "0.8 kgf/cm**2", "high": "2.4 kgf/cm**2"})))
    assert m.axles[1].load == pytest.approx(2500 * KGF, rel=1e-15)
    assert np.isnan(m.inflation_pressure)
    assert m.pressure_range == pytest.approx((0.8 * KGF_CM2, 2.4 * KGF_CM2), rel=1e-15)


def test_axles_on_one_tire_share_it_and_a_changed_tire_is_another(tmp_path):
    m = read_machine(machine_file(tmp_path, axle(1, tire={
        "tire": TIRE, "carcass_pressure": "0.7 kgf/cm**2"}, inflation_pressure="1.2 kgf/cm**2")))
    assert len(m.tires) == 2 and [a.tire for a in m.axles] == [0, 1]
    assert m.tires[1] == Spec("tire", TIRE, (("carcass_pressure", 0.7 * KGF_CM2),))
    assert m.axles[1].inflation_pressure == pytest.approx(1.2 * KGF_CM2)
    same = read_machine(machine_file(tmp_path, axle(1, tire=TIRE)))
    assert len(same.tires) == 1


def test_a_tire_resolves_as_a_cases_row_does(tmp_path):
    """A full spec gives the values a cases row with the same inputs gives."""
    given = {"diameter": "1326 mm", "width": "36.7 cm", "carcass_pressure": "0.5 kgf/cm**2",
             "deflection_offset": "0 cm", "deflection_coefficient": "0.0046 cm*(kgf/cm**2)/kgf",
             "deflection_exponent": 1, "hysteresis": "0.0021 cm**-1", "section_height": "33 cm"}
    m = read_machine(machine_file(tmp_path, top(tire=given)))
    row = cases.resolve_case(dict(given, soil="volcanic-clay-w98.2", load="2600 kgf",
                                  inflation_pressure="1.6 kgf/cm**2"))
    for name, value in m.tires[0].values:
        assert value == row.values[name][0], name
    assert spec("tire", given) == m.tires[0]


def test_a_soil_spec_is_checked_as_a_cases_row(tmp_path):
    soil = spec("soil", {"cone_index": "3 kgf/cm**2", "adhesion": "0.1 kgf/cm**2",
                         "friction_angle": "25 deg", "shear_modulus": "1.5 cm"})
    assert dict(soil.values)["cone_index"] == pytest.approx(3 * KGF_CM2)
    with pytest.raises(InputError, match=r"soils: soil: friction_angle: missing"):
        spec("soil", {"q": "1 kgf/cm**2", "adhesion": "0.1 kgf/cm**2",
                      "shear_modulus": "1.5 cm"}, "soils")
    with pytest.raises(InputError, match=r"soil: 'mud' is not allowed; allowed: a bundled id"):
        spec("soil", "mud")


# --------------------------------------------------------------------------- XLSX

def write_sheet(path, rows, sheet="machine"):
    from openpyxl import Workbook

    book = Workbook()
    ws = book.active
    ws.title = sheet
    headers = list(dict.fromkeys(h for r in rows for h in r))
    ws.append(headers)
    for r in rows:
        ws.append([r.get(h) for h in headers])
    book.save(path)
    return path


ROWS = [{"name": "test machine", "tire": TIRE, "inflation_pressure [kgf/cm**2]": 1.6,
         "wheels": 2, "load [kgf]": 2600, "driven": False, "grade [%]": 5},
        {"tire": TIRE, "inflation_pressure [kgf/cm**2]": 1.6, "wheels": 2,
         "axle_load [kgf]": 5000, "driven": True}]


def test_an_xlsx_sheet_gives_the_machine_its_yaml_gives(tmp_path):
    m = read_machine(write_sheet(tmp_path / "m.xlsx", ROWS))
    y = read_machine(machine_file(tmp_path, top(grade="5 %")))
    assert [(a.wheels, a.load, a.driven) for a in m.axles] == [
        (a.wheels, a.load, a.driven) for a in y.axles]
    assert (m.tires, m.grade, m.name) == (y.tires, y.grade, y.name)
    # a sheet gives each axle's pressure in its row
    assert [a.inflation_pressure for a in m.axles] == [y.inflation_pressure] * 2


@pytest.mark.parametrize("rows,sheet,expected", [
    (ROWS, "Sheet1", "m.xlsx: one sheet: 'Sheet1'; allowed: a sheet named 'machine'"),
    ([ROWS[0], dict(ROWS[1], wheels=1.5)], "machine",
     "m.xlsx: axle 2: wheels: '1.5' is not allowed; allowed: a whole number of wheels"),
    ([ROWS[0], dict(ROWS[1], **{"grade [%]": 8})], "machine",
     "m.xlsx: axle 2: grade [%]: '8' is not allowed; allowed: blank, or '5' as in the first row"),
    ([ROWS[0], dict(ROWS[1], driven="yes")], "machine",
     "m.xlsx: axle 2: driven: 'yes' is not allowed; allowed: true or false"),
    ([dict(ROWS[0], wheel=2)], "machine", "m.xlsx: wheel: unknown column 'wheel'; allowed: did "
     "you mean 'wheels'?"),
    ([ROWS[0], dict(ROWS[1], wheels="=1+1")], "machine",
     "m.xlsx: axle 2: wheels: formula '=1+1' has no saved value"),
    ([dict(ROWS[0], **{"pressure_range_low [kgf/cm**2]": 2.0,
                       "pressure_range_high [kgf/cm**2]": 1.0,
                       "inflation_pressure [kgf/cm**2]": None}),
      dict(ROWS[1], **{"inflation_pressure [kgf/cm**2]": None})], "machine",
     "m.xlsx: pressure_range_high [kgf/cm**2]: '1' is not allowed; allowed: [low, high]"),
])
def test_a_bad_xlsx_machine_gets_one_line(tmp_path, rows, sheet, expected):
    path = write_sheet(tmp_path / "m.xlsx", rows, sheet)
    with pytest.raises(InputError) as caught:
        read_machine(path)
    assert str(caught.value).startswith(str(tmp_path / expected)), str(caught.value)


def test_a_file_of_another_kind_is_refused(tmp_path):
    path = tmp_path / "machine.csv"
    path.write_text("name\nx\n")
    with pytest.raises(InputError, match=r"unknown file type '.csv' for a machine"):
        read_machine(path)
    with pytest.raises(InputError, match=r"no such file"):
        read_machine(tmp_path / "none.yaml")


def test_the_error_carries_axle_and_field():
    err = MachineError("> 0 kgf", axle=2, column="load", value="-1 kgf", path="m.yaml")
    assert (err.axle, err.field, err.value) == (2, "load", "-1 kgf")
    assert str(err.at(path="n.yaml")).startswith("n.yaml: axle 2: load: '-1 kgf'")
