"""``terra predict --mobility``: the columns, their units and values, in one pass and in parts.

Every file here is a few synthetic rows on bundled tires and soils, run in-process. The
values are checked against :func:`terra.mobility.mobility` on the same rows with the
demand written out by hand (so the reading of ``required_pull`` and ``maximum_slip``
and their defaults is checked too); the limits themselves are checked in
tests/test_mobility.py.
"""

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from terra import mobility as mb
from terra.cli import build_parser, main
from terra.io import cases
from terra.io.cases import predict_table

from conftest import KGF, KGF_CM2

#: The columns --mobility adds beside the plain output: (name, SI unit, paper unit).
ADDED = (("required_pull", "N", "kgf"), ("maximum_slip", "-", "-"),
         ("minimum_q_towed", "Pa", "kgf/cm**2"), ("minimum_q_self_propelled", "Pa", "kgf/cm**2"),
         ("minimum_cone_index_towed", "Pa", "kgf/cm**2"),
         ("minimum_cone_index_self_propelled", "Pa", "kgf/cm**2"),
         ("operating_slip", "-", "-"), ("tractive_efficiency", "-", "-"),
         ("maximum_tractive_efficiency", "-", "-"),
         ("slip_at_maximum_tractive_efficiency", "-", "-"))
RESULTS = [name for name, _, _ in mb.COLUMNS]
HEADER = ("case,tire,soil,load [kgf],inflation_pressure [kgf/cm**2],required_pull [kgf],"
          "maximum_slip [-]\n")
# a tire pulling 500 kgf (operating slip ≈ 9.4 %), a light one towed on a limit of 30 %
# slip, a row refused for its load, and one that self-propels at every strength scanned
ROWS = ("pull,14.00-24-10PR-FG,volcanic-clay-w98.2,2600,1.2,500,\n"
        "light,10.00-20-10PR-FG,sandy-loam-w12.9,650,1.2,,0.3\n"
        "bad,14.00-24-10PR-FG,volcanic-clay-w98.2,-5,1.2,,\n"
        "always,10.00-20-10PR-FG,volcanic-clay-w123.6,650,1.2,,\n")
#: The demand of ROWS' good rows, by hand: required_pull [N], maximum_slip [-].
PULL = np.array([500 * KGF, 0.0, 0.0])
MAXIMUM_SLIP = np.array([0.2, 0.3, 0.2])
GOOD = np.array([True, True, False, True])


def _cases(tmp_path, text=HEADER + ROWS, name="cases.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _predict(capsys, src, out, *extra):
    code = main(["predict", str(src), "-o", str(out), *extra])
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    frame = pd.read_csv(out, keep_default_na=False,
                        na_values=[""], dtype={"warnings [-]": str, "error [-]": str,
                                               "estimated_inputs [-]": str})
    return code, frame, err


@pytest.fixture(scope="module")
def expected():
    """:func:`terra.mobility.mobility` of ROWS' good rows with the demand written by hand."""
    def compute(folder):
        table = cases.read_cases(_cases(folder))
        assert np.array_equal(table.ok, GOOD)
        demand = mb.Demand(required_pull=PULL, maximum_slip=MAXIMUM_SLIP)
        return mb.mobility(cases.model_arguments(table, table.ok), demand)
    return compute


def test_the_columns_and_their_units_in_si_and_paper(tmp_path, capsys):
    src = _cases(tmp_path)
    _, plain, _ = _predict(capsys, src, tmp_path / "plain.csv")
    _, si, _ = _predict(capsys, src, tmp_path / "si.csv", "--mobility")
    _, paper, _ = _predict(capsys, src, tmp_path / "paper.csv", "--mobility", "--units", "paper")
    _, plain_paper, _ = _predict(capsys, src, tmp_path / "plain_paper.csv", "--units", "paper")
    # the file gives required_pull and maximum_slip in some rows: the plain output shows
    # them as inputs already (without them: test_a_file_without_demand_columns_...)
    demand = ("required_pull", "maximum_slip")
    assert set(si.columns) - set(plain.columns) == {
        f"{n} [{u}]" for n, u, _ in ADDED if n not in demand}
    assert set(paper.columns) - set(plain_paper.columns) == {
        f"{n} [{u}]" for n, _, u in ADDED if n not in demand}
    assert {f"{n} [{u}]" for n, u, _ in ADDED} <= set(si.columns)
    # the same numbers in either system
    for name, si_unit, paper_unit in ADDED:
        factor = {"N": KGF, "Pa": KGF_CM2, "-": 1.0}[si_unit]
        assert_allclose(paper[f"{name} [{paper_unit}]"].to_numpy(float) * factor,
                        si[f"{name} [{si_unit}]"].to_numpy(float), rtol=1e-14)
    # the mobility columns follow Fujimoto's results, before the warnings
    columns = list(si.columns)
    assert columns.index("load_capacity [N]") < columns.index("minimum_q_towed [Pa]")
    assert columns.index("slip_at_maximum_tractive_efficiency [-]") < columns.index("warnings [-]")


def test_the_values_are_terra_mobility_on_the_same_rows(tmp_path, capsys, expected):
    code, frame, err = _predict(capsys, _cases(tmp_path), tmp_path / "out.csv", "--mobility")
    assert code == 1 and "row 3: load [kgf]: '-5'" in err
    m = expected(tmp_path)
    good = frame[GOOD]
    for name, unit, _ in mb.COLUMNS:
        assert_array_equal(good[f"{name} [{unit or '-'}]"].to_numpy(float), getattr(m, name),
                           err_msg=name)
    # the demand used, defaults filled in; the default maximum_slip is an assumption
    assert_array_equal(good["required_pull [N]"].to_numpy(float), PULL)
    assert_array_equal(good["maximum_slip [-]"].to_numpy(float), MAXIMUM_SLIP)
    assumed = good["estimated_inputs [-]"].str.split().map(lambda w: "maximum_slip" in w)
    assert list(assumed) == [True, False, True]
    # the notes of each row are in its warnings (the good rows have none of their own)
    assert list(good["warnings [-]"].fillna("")) == list(m.notes)
    assert "self-propels at every strength scanned" in good["warnings [-]"].iloc[2]
    # at the operating slip the tire pulls the 500 kgf asked (terra.predict at that slip)
    table = cases.read_cases(tmp_path / "cases.csv")
    slip = good["operating_slip [-]"].iloc[0]
    at = predict_table(table, slip=np.array([slip, 0.0, 0.0, 0.0]))
    assert 0.05 < slip < 0.15
    assert_allclose(at.net_drawbar_pull[0], 500 * KGF, rtol=0, atol=1e-9 * 2600 * KGF)


def test_a_row_with_an_error_keeps_empty_cells_and_the_others_are_computed(tmp_path, capsys):
    _, frame, _ = _predict(capsys, _cases(tmp_path), tmp_path / "out.csv", "--mobility")
    bad, good = frame[~GOOD].iloc[0], frame[GOOD]
    assert bad["error [-]"].startswith("load [kgf]: '-5' is not allowed")
    assert pd.isna(bad["warnings [-]"]) and pd.isna(bad["state [-]"])
    for name, unit, _ in ADDED:
        if name != "required_pull":
            assert np.isnan(bad[f"{name} [{unit}]"]), name
    # the towed limit exists for every good row; the others are finite where the
    # model defines them (no required pull: no tractive efficiency at the operating slip)
    assert np.isfinite(good["minimum_q_towed [Pa]"]).all()
    assert np.isfinite(good["maximum_tractive_efficiency [-]"]).all()
    assert list(np.isfinite(good["tractive_efficiency [-]"])) == [True, False, False]


def test_without_mobility_nothing_is_added_and_with_it_nothing_else_changes(tmp_path, capsys):
    src = _cases(tmp_path)
    _, plain, _ = _predict(capsys, src, tmp_path / "plain.csv")
    _, mobile, _ = _predict(capsys, src, tmp_path / "mobile.csv", "--mobility")
    assert not any(c.startswith(("minimum_", "operating_slip", "tractive_efficiency"))
                   for c in plain.columns)
    # every plain column is the same with --mobility, but for what it adds to
    for column in plain.columns:
        if column in ("required_pull [N]", "maximum_slip [-]", "estimated_inputs [-]",
                      "warnings [-]"):
            continue
        pd.testing.assert_series_equal(mobile[column], plain[column], obj=column)
    words = lambda s: set(str(s).split()) if pd.notna(s) else set()  # noqa: E731
    for before, after in zip(plain["estimated_inputs [-]"], mobile["estimated_inputs [-]"]):
        assert words(after) - words(before) <= {"maximum_slip"}
        assert words(before) <= words(after)


def test_a_file_without_demand_columns_shows_the_defaults(tmp_path, capsys):
    src = _cases(tmp_path, "tire,soil,load [kgf]\n14.00-24-10PR-FG,volcanic-clay-w98.2,2600\n")
    _, frame, _ = _predict(capsys, src, tmp_path / "out.csv", "--mobility", "--units", "paper")
    assert frame["required_pull [kgf]"].tolist() == [0.0]
    assert frame["maximum_slip [-]"].tolist() == [mb.MAXIMUM_SLIP]
    assert "maximum_sinkage [cm]" not in frame       # none by default: not shown
    assert np.isfinite(frame["minimum_cone_index_self_propelled [kgf/cm**2]"]).all()


def test_a_maximum_sinkage_given_shows_and_is_used(tmp_path, capsys):
    """A rut limit of 2 cm: the towed 14.00-24 sinks 4.5 cm on its own soil, so it needs a
    firmer soil to move towed than without the limit."""
    text = ("tire,soil,load [kgf],inflation_pressure [kgf/cm**2],maximum_sinkage [cm]\n"
            "14.00-24-10PR-FG,volcanic-clay-w98.2,2600,1.2,\n"
            "14.00-24-10PR-FG,volcanic-clay-w98.2,2600,1.2,2\n")
    _, frame, _ = _predict(capsys, _cases(tmp_path, text), tmp_path / "out.csv", "--mobility",
                           "--units", "paper")
    assert frame["maximum_sinkage [cm]"].tolist()[1] == 2.0
    free, limited = frame["minimum_q_towed [kgf/cm**2]"]
    assert limited > 2.1 > free         # 2.1 kgf/cm²: the soil's own q, where it sinks 4.5 cm
    assert frame["sinkage [cm]"].iloc[0] > 2.0


def test_parts_of_two_rows_give_the_bytes_of_one_pass(tmp_path, capsys):
    # maximum_sinkage only in the last part: that part has inputs of its own, and the
    # parts before it are computed again with the file's layout
    text = HEADER.replace("\n", ",maximum_sinkage [cm]\n") + ROWS.replace("\n", ",\n") + \
        "rut,14.00-24-10PR-FG,volcanic-clay-w98.2,2600,1.2,100,,20\n"
    src = _cases(tmp_path, text)
    for extra in ((), ("--units", "paper")):
        whole = tmp_path / "whole.csv"
        parts = tmp_path / "parts.csv"
        code, _, err = _predict(capsys, src, whole, "--mobility", *extra)
        code_parts, _, err_parts = _predict(capsys, src, parts, "--mobility",
                                            "--partition-rows", "2", *extra)
        assert code == code_parts == 1
        assert parts.read_bytes() == whole.read_bytes()
        assert [ln for ln in err.splitlines() if ln.startswith("row ")] == \
            [ln for ln in err_parts.splitlines() if ln.startswith("row ")]
    assert "maximum_sinkage [cm]" in whole.read_text().splitlines()[0]


def test_with_models_and_uncertainty_the_mobility_columns_are_the_same(tmp_path, capsys):
    src = _cases(tmp_path)
    _, alone, _ = _predict(capsys, src, tmp_path / "alone.csv", "--mobility")
    _, both, _ = _predict(capsys, src, tmp_path / "both.csv", "--mobility", "--models", "all",
                          "--uncertainty", "8", "--seed", "3")
    for name, unit, _ in ADDED:
        pd.testing.assert_series_equal(both[f"{name} [{unit}]"], alone[f"{name} [{unit}]"])
    # the mobility notes and the cross-check notes are both in the warnings
    assert "self-propels at every strength scanned" in both["warnings [-]"].iloc[3]
    assert "VTI: no net pull at s = 0" in both["warnings [-]"].iloc[3]


def test_help_has_one_line_on_mobility_with_the_default_slip():
    text = build_parser()._subparsers._group_actions[0].choices["predict"].format_help()
    assert "--mobility" in text
    help_ = " ".join(text.split("\n  --mobility", 1)[1].split("\n  --seed")[0].split())
    assert f"maximum_slip (default {mb.MAXIMUM_SLIP:g}" in help_ and "docs/mobility.md" in help_


def test_blocks_of_rows_give_the_numbers_of_one_block(tmp_path, capsys, monkeypatch):
    """The mobility of a big table is computed in blocks (bounded memory): a row's numbers
    do not depend on the rows computed with it."""
    from terra import output

    src = _cases(tmp_path)
    whole, one = tmp_path / "whole.csv", tmp_path / "one.csv"
    _predict(capsys, src, whole, "--mobility")
    monkeypatch.setattr(output, "MOBILITY_BLOCK", 1)
    seen = []
    output.table_mobility(cases.read_cases(src), seen.append)
    assert seen == [1, 1, 1]
    _predict(capsys, src, one, "--mobility")
    assert one.read_bytes() == whole.read_bytes()


# --------------------------------------------------------------------------- the peers' limits

PEERS = (("wismer-luth", "wismer_luth_minimum_cone_index"),
         ("brixius", "brixius_minimum_cone_index"), ("vti", "vti_minimum_cone_index"))
# a tire given by its constants, without a section height: Brixius and VTI are empty
NO_HEIGHT = ("bare,,volcanic-clay-w98.2,2600,1.2,300,,120,40,0.5,4,0.03\n")


def test_models_add_the_peers_limits_as_crosscheck_gives_them(tmp_path, capsys):
    from terra.crosscheck import minimum_cone_index

    text = (HEADER.replace("\n", ",diameter [cm],width [cm],carcass_pressure [kgf/cm**2],"
                                 "deflection [cm],rigid_rolling_resistance_coefficient [-]\n")
            + ROWS.replace("\n", ",,,,,\n") + NO_HEIGHT)
    src = _cases(tmp_path, text)
    _, si, _ = _predict(capsys, src, tmp_path / "si.csv", "--mobility", "--models", "all")
    _, paper, _ = _predict(capsys, src, tmp_path / "paper.csv", "--mobility", "--models", "all",
                           "--units", "paper")
    good = np.append(GOOD, True)
    f = si[good]
    expected = minimum_cone_index(f["required_pull [N]"], f["maximum_slip [-]"], f["width [m]"],
                                  f["diameter [m]"], f["load [N]"], f["deflection [m]"],
                                  f["section_height [m]"])
    for _, name in PEERS:
        assert_array_equal(f[f"{name} [Pa]"].to_numpy(float), expected.values[name], name)
        assert_allclose(paper[f"{name} [kgf/cm**2]"] * KGF_CM2, si[f"{name} [Pa]"], rtol=1e-14)
        assert np.isnan(si[~good][f"{name} [Pa]"]).all()
    assert np.isfinite(f["wismer_luth_minimum_cone_index [Pa]"]).all()
    assert np.isfinite(f["brixius_minimum_cone_index [Pa]"].iloc[:3]).all()
    # the row without h: its note once, though the models' columns say it too
    bare = f["warnings [-]"].iloc[-1]
    assert np.isnan(f["brixius_minimum_cone_index [Pa]"].iloc[-1])
    assert bare.count("Brixius: needs section_height") == 1, bare
    assert bare.count("VTI: needs section_height") == 1, bare
    # the peers' columns follow the models' own, before what they assume
    columns = list(si.columns)
    assert columns.index("turnage_numeric [-]") < columns.index(
        "wismer_luth_minimum_cone_index [Pa]") < columns.index("cross_check_assumptions [-]")


@pytest.mark.parametrize("models, limits", [
    ("wismer-luth", ["wismer_luth_minimum_cone_index"]),
    ("brixius,turnage", ["brixius_minimum_cone_index"]), ("turnage", [])])
def test_only_the_models_chosen_give_a_limit(tmp_path, capsys, models, limits):
    src = _cases(tmp_path)
    _, frame, _ = _predict(capsys, src, tmp_path / "out.csv", "--mobility", "--models", models)
    assert [name for _, name in PEERS if f"{name} [Pa]" in frame] == limits
    _, plain, _ = _predict(capsys, src, tmp_path / "plain.csv", "--models", models)
    assert not [c for c in plain.columns if "minimum_cone_index" in c]


# --------------------------------------------------------------------------- how sure

SPREAD = ("minimum_q_towed", "minimum_q_self_propelled", "minimum_cone_index_towed",
          "minimum_cone_index_self_propelled")


def test_uncertainty_adds_the_limits_spread_as_mobility_spread_gives_it(tmp_path, capsys):
    from terra.mobility_spread import spread_table

    src = _cases(tmp_path)
    _, si, _ = _predict(capsys, src, tmp_path / "si.csv", "--mobility", "--uncertainty", "16",
                        "--seed", "5")
    _, paper, _ = _predict(capsys, src, tmp_path / "paper.csv", "--mobility", "--uncertainty",
                           "16", "--seed", "5", "--units", "paper")
    spread = spread_table(cases.read_cases(src), 16, 5)
    for name in SPREAD:
        for j, p in enumerate(("p05", "p50", "p95")):
            got = si[f"{name} {p} [Pa]"].to_numpy(float)
            assert_array_equal(got, spread.percentiles[name][:, j], f"{name} {p}")
            assert_allclose(paper[f"{name} {p} [kgf/cm**2]"] * KGF_CM2, got, rtol=1e-14)
    probability = si["probability_self_propelled [-]"].to_numpy(float)
    assert_array_equal(probability, spread.probability_self_propelled)
    assert ((probability[GOOD] >= 0) & (probability[GOOD] <= 1)).all()
    assert np.isnan(probability[~GOOD])
    # the samples are those of the other bands: the same share left out
    assert_array_equal(si["uncertainty_excluded [-]"][GOOD], spread.excluded[GOOD])
    columns = list(si.columns)
    assert columns.index("torque p95 [N*m]") < columns.index("minimum_q_towed p05 [Pa]")
    assert columns.index("probability_immobilised [-]") < columns.index(
        "probability_self_propelled [-]") < columns.index("uncertainty_samples [-]")


def test_without_mobility_uncertainty_adds_no_mobility_spread(tmp_path, capsys):
    _, frame, _ = _predict(capsys, _cases(tmp_path), tmp_path / "out.csv", "--uncertainty", "8",
                           "--seed", "5")
    assert not [c for c in frame.columns if c.startswith("minimum_") or "self_propelled" in c]


def test_everything_at_once_in_parts_gives_the_bytes_of_one_pass(tmp_path, capsys):
    src = _cases(tmp_path)
    common = ["--mobility", "--models", "all", "--uncertainty", "16", "--seed", "5",
              "--units", "paper"]
    whole, parts = tmp_path / "whole.csv", tmp_path / "parts.csv"
    assert _predict(capsys, src, whole, *common)[0] == 1
    assert _predict(capsys, src, parts, *common, "--partition-rows", "2")[0] == 1
    assert parts.read_bytes() == whole.read_bytes()
