"""terra.io.yamlfile: every YAML file terra reads (cases, measured data, overrides).

YAML as written works (anchors, aliases, merge keys, a long file of merges); what aliases
stand for is bounded, counted before anything is built; a key written twice is refused in
every kind of file, naming its lines and, in a table, its row. The ``terra predict`` side
is in the catalogue of tests/test_io_cases.py.
"""

import pytest
import yaml

from terra.io import yamlfile
from terra.io.errors import TableError
from terra.io.measured import read_measured
from terra.io.overrides import OverridesError, load_overrides

TIRE, SOIL = "14.00-24-10PR-FG", "volcanic-clay-w98.2"


def bomb(levels, per=9):
    """``levels`` anchored lists, each of ``per`` aliases of the one before."""
    lines = [f"l0: &l0 [{', '.join(['x'] * per)}]"]
    lines += [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * per)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


def test_yaml_as_safe_load_reads_it():
    text = ("- &base {a: 1, b: [1, 2]}\n- {<<: *base, b: 3}\n- <<: [*base, {c: 4}]\n"
            "  a: 0\n- *base\n")
    assert yamlfile.load_yaml(text) == yaml.safe_load(text)
    assert yamlfile.load_yaml("") is None


def test_a_long_file_of_merges_is_not_a_bomb():
    """Ten aliased nodes per node written are allowed beyond the first 10,000."""
    base = "- &base\n" + "".join(f"  key{i}: {i}\n" for i in range(10))
    rows = "".join(f"- <<: *base\n  case: row{i}\n  slip: 0.{i % 10}\n" for i in range(1500))
    data = yamlfile.load_yaml(base + rows)
    assert len(data) == 1501 and data[-1]["key9"] == 9 and data[-1]["case"] == "row1499"


def test_what_aliases_stand_for_is_bounded():
    assert len(str(yamlfile.load_yaml(bomb(4)))) > 10_000     # 9**4 values: allowed
    with pytest.raises(TableError) as caught:
        yamlfile.load_yaml(bomb(5))                          # 9**5 > 10,000: refused
    assert "stand for more than 10,000 nodes by line 5" in str(caught.value)


def test_a_bomb_fails_fast_however_deep():
    """Counted while composing: 60 levels (9**60 values) are refused at once."""
    with pytest.raises(TableError, match="stand for more than 10,000 nodes"):
        yamlfile.load_yaml(bomb(60))


def test_keys_written_twice_anywhere():
    with pytest.raises(TableError) as caught:
        yamlfile.load_yaml("a:\n  b: 1\n  c: 2\n  b: 3\n")
    err = caught.value
    assert (err.column, err.row) == ("b", None)
    assert str(err) == ("b: written twice (lines 2 and 4); allowed: each key once in a "
                        "mapping (YAML keeps only one of the two)")
    with pytest.raises(TableError) as caught:       # in a row of a table: the row is named
        yamlfile.load_yaml("cases:\n  - {x: 1}\n  - {y: 1, y: 2}\n", rows_key="cases")
    assert caught.value.row == 2
    assert yamlfile.load_yaml("- {<<: {a: 1}, a: 2}\n") == [{"a": 2}]   # a merge is no repeat


def test_overrides_file_refuses_a_bomb_and_a_key_twice(tmp_path):
    path = tmp_path / "overrides.yaml"
    path.write_text("all:\n  shear_modulus: 2 cm\n  shear_modulus: 3 cm\n", encoding="utf-8")
    with pytest.raises(OverridesError) as caught:
        load_overrides(path)
    assert str(caught.value) == (f"{path}: shear_modulus: written twice (lines 2 and 3); "
                                 "allowed: each key once in a mapping (YAML keeps only one "
                                 "of the two)")
    path.write_text(bomb(9) + "all: {k: 1.4}\n", encoding="utf-8")
    with pytest.raises(OverridesError, match="stand for more than 10,000 nodes"):
        load_overrides(path)
    path.write_text("base: &b {k: 1.4}\nall: *b\n", encoding="utf-8")
    with pytest.raises(OverridesError, match="section"):   # aliases work; 'base' is no section
        load_overrides(path)
    path.write_text("all: &b {k: 1.4}\ntire:\n  " + TIRE + ": *b\n", encoding="utf-8")
    assert load_overrides(path) == {"all": {"k": 1.4}, "tire": {TIRE: {"k": 1.4}}}


def test_measured_yaml_refuses_a_key_twice(tmp_path):
    path = tmp_path / "measured.yaml"
    path.write_text(f"measured:\n  - test_id: t1\n    source: SYNTHETIC\n    tire: {TIRE}\n"
                    f"    soil: {SOIL}\n    sinkage [cm]: 5\n  - test_id: t2\n"
                    f"    test_id: t3\n    source: SYNTHETIC\n", encoding="utf-8")
    with pytest.raises(TableError) as caught:
        read_measured(path)
    assert str(caught.value).startswith(f"{path}: row 2: test_id: written twice (lines 7 and 8)")
