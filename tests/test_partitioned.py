"""``terra predict`` in partitions: the same bytes and messages as one pass, in bounded
memory; and what a killed run leaves (nothing, on SIGTERM; stale files the next run removes).

Every test compares a partitioned run with the one-pass ``terra predict`` of the same
file (prediction against prediction: the model is the same, the question is whether
cutting the file changes anything). Cases files are synthetic, written here.
"""

import csv
import inspect
import io
import signal
import threading
import time

import pandas as pd
import pytest

from terra.cli import main
from terra import partitioned
from terra.io import tables
from terra.io.errors import TableError

from conftest import random_cases_file
from support import dead_pid, finish, peak_memory, start, wait_until

TIRE, SOIL = "14.00-24-10PR-FG", "volcanic-clay-w98.2"


def _predict(capsys, cases, out, *extra):
    code = main(["predict", str(cases), "-o", str(out), *extra])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("row ")]
    return code, out.read_bytes() if out.suffix == ".csv" else pd.read_excel(out), lines


def _same_as_one_pass(capsys, tmp_path, cases, sizes, *extra, suffix=".csv"):
    whole = _predict(capsys, cases, tmp_path / f"whole{suffix}", *extra)
    for rows in sizes:
        parts = _predict(capsys, cases, tmp_path / f"parts{rows}{suffix}",
                         "--partition-rows", str(rows), *extra)
        assert parts[0] == whole[0], rows
        if suffix == ".csv":
            assert parts[1] == whole[1], f"output differs in parts of {rows}"
        else:
            pd.testing.assert_frame_equal(parts[1], whole[1])
        assert parts[2] == whole[2], f"messages differ in parts of {rows}"
    return whole


# A file with what a reader can trip on: quoted line breaks and delimiters in labels,
# blank lines, a row with too many values, a bad value, an unknown id, CRLF endings.
AWKWARD = (
    '\ufeffcase,tire,soil,load [kgf],inflation_pressure [kgf/cm**2],slip [-]\r\n'
    f'"first, with a comma",{TIRE},{SOIL},2600,1.6,0\r\n'
    f'"a label\r\nover two lines",{TIRE},{SOIL},2600,1.2,1\r\n'
    '\r\n'
    f'too many,{TIRE},{SOIL},2600,1.6,0,7\r\n'
    f'"say ""hi""",{TIRE},{SOIL},-5,1.6,0\r\n'
    f'unknown,no-such-tire,{SOIL},2600,1.6,0\r\n'
    '\r\n'
    f'last,{TIRE},{SOIL},3000,2.0,0.5'            # no line break at the end
)


def test_parts_on_either_side_of_the_engines_threshold_give_one_pass_bytes(
        monkeypatch, tmp_path):
    # predict's "auto" engine turns on the size of the call (numba from AUTO_MIN_CASES
    # cases); the two engines agree to rounding, not to the bit. Brought down to 20 cases
    # here, one pass of 60 rows and parts of 7 straddle it, as a million-row file does.
    import terra.model
    monkeypatch.setattr(terra.model, "AUTO_MIN_CASES", 20)
    cases = random_cases_file(tmp_path / "cases.csv", 60, seed=13)
    assert main(["predict", str(cases), "-o", str(tmp_path / "whole.csv")]) == 0
    assert main(["predict", str(cases), "-o", str(tmp_path / "parts.csv"),
                 "--partition-rows", "7"]) == 0
    assert (tmp_path / "parts.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()


def test_awkward_csv_gives_the_same_bytes_and_row_numbers_in_any_parts(capsys, tmp_path):
    cases = tmp_path / "cases.csv"
    cases.write_bytes(AWKWARD.encode("utf-8"))
    code, _, lines = _same_as_one_pass(capsys, tmp_path, cases, (1, 2, 3, 4, 100))
    assert code == 1
    assert [ln.split(":")[0] for ln in lines] == ["row 4", "row 5", "row 6"]


def test_formula_like_labels_are_guarded_in_parts_as_in_one_pass(capsys, tmp_path):
    cases = tmp_path / "cases.csv"
    cases.write_text(f"case,tire,soil\n=1+1,{TIRE},{SOIL}\n@SUM(A1),{TIRE},{SOIL}\n"
                     f"-5,{TIRE},{SOIL}\nplain,{TIRE},{SOIL}\n", encoding="utf-8")
    _, whole, _ = _same_as_one_pass(capsys, tmp_path, cases, (1, 3))
    labels = [row[0] for row in csv.reader(io.StringIO(whole.decode("utf-8")))][1:]
    assert labels == ["'=1+1", "'@SUM(A1)", "-5", "plain"]


def test_record_boundaries_respect_quotes(tmp_path):
    cases = tmp_path / "cases.csv"
    cases.write_bytes(AWKWARD.encode("utf-8"))
    parts = list(tables.csv_partitions(cases, 2))
    assert [(p.first_row, p.records) for p in parts] == [(1, 2), (3, 2), (5, 2), (7, 2)]
    assert parts[0].data.endswith(b"lines\",14.00-24-10PR-FG,volcanic-clay-w98.2,2600,1.2,1\r\n")
    assert b"".join(p.data for p in parts) == AWKWARD.encode("utf-8").split(b"\n", 1)[1]


def test_block_edges_do_not_cut_records(monkeypatch, tmp_path):
    # blocks of 7 bytes: quoted fields and records straddle every block boundary
    monkeypatch.setattr(tables, "PARTITION_BLOCK", 7)
    cases = tmp_path / "cases.csv"
    cases.write_bytes(AWKWARD.encode("utf-8"))
    parts = list(tables.csv_partitions(cases, 3))
    assert [(p.first_row, p.records) for p in parts] == [(1, 3), (4, 3), (7, 2)]
    assert b"".join(p.data for p in parts) == AWKWARD.encode("utf-8").split(b"\n", 1)[1]


# Old Mac (lone CR) and Windows (CRLF) line ends, with a quoted line break of either kind
# in a label, a blank line, a row too long, a row too short and a bad value.
def _line_ends(end, inside):
    return "".join(line + end for line in [
        "case,tire,soil,load [kgf]",
        f'"a label{inside}over two lines",{TIRE},{SOIL},2600',
        f"plain,{TIRE},{SOIL},2700",
        "",
        f"too many,{TIRE},{SOIL},2600,7",
        f"too few,{TIRE},{SOIL}",
        f"bad,{TIRE},{SOIL},-5",
        f"last,{TIRE},{SOIL},3000"])[:-len(end)]       # no line break at the end


LINE_ENDS = [pytest.param("\r", "\r", id="cr"), pytest.param("\r", "\n", id="cr-quoted-lf"),
             pytest.param("\r\n", "\r\n", id="crlf"),
             pytest.param("\r\n", "\r", id="crlf-quoted-cr")]


@pytest.mark.parametrize("end, inside", LINE_ENDS)
def test_cr_and_crlf_files_are_cut_into_parts_as_one_pass_reads_them(
        capsys, tmp_path, end, inside):
    cases = tmp_path / "cases.csv"
    cases.write_bytes(_line_ends(end, inside).encode("utf-8"))
    options = partitioned.Options(str(cases))
    summary = partitioned.predict_file(cases, tmp_path / "p.csv", options, rows=2)
    assert (summary.cases, summary.parts, summary.errors) == (6, 4, 3)  # 7 rows, 1 blank
    from terra.io import cases as c
    from terra.output import predict_output

    frame, _ = predict_output(c.read_cases(cases))
    tables.write_table(frame, tmp_path / "whole.csv")
    assert (tmp_path / "p.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    assert frame["case"].iloc[0] == f"a label{inside}over two lines"
    # through the command, in parts of 1 to 3 rows: the same bytes, messages and row numbers
    code, _, lines = _same_as_one_pass(capsys, tmp_path, cases, (1, 2, 3))
    assert code == 1
    assert [ln.split(":")[0] for ln in lines] == ["row 4", "row 5", "row 6"]


@pytest.mark.parametrize("end, inside", LINE_ENDS)
def test_cr_and_crlf_records_are_whole_at_every_block_edge(monkeypatch, tmp_path, end, inside):
    # blocks of 1 to 24 bytes: a CRLF, a quoted line break and the header's end fall on
    # every block boundary
    data = _line_ends(end, inside).encode("utf-8")
    cases = tmp_path / "cases.csv"
    cases.write_bytes(data)
    header, records = data[:data.index(end.encode()) + len(end)], data[data.index(end.encode())
                                                                        + len(end):]
    for block in range(1, 25):
        monkeypatch.setattr(tables, "PARTITION_BLOCK", block)
        parts = list(tables.csv_partitions(cases, 2))
        assert [(p.first_row, p.records) for p in parts] == [(1, 2), (3, 2), (5, 2), (7, 1)], \
            block
        assert all(p.header == header for p in parts), block
        assert b"".join(p.data for p in parts) == records, block
        assert parts[0].data.endswith(f"2700{end}".encode()), block


def test_parts_with_other_columns_are_computed_again_with_the_files(capsys, tmp_path):
    # a1 given with α = 1 and α = 0.8 in different rows: a column each; one row with a
    # cone index and no q; so each one-row part has a layout of its own
    cases = tmp_path / "cases.csv"
    cases.write_text(
        "case,tire,soil,deflection_offset [cm],deflection_exponent [-],"
        "deflection_coefficient [cm*(kgf/cm**2)**alpha/kgf],cone_index [kgf/cm**2]\n"
        f"a,{TIRE},{SOIL},0.1,1.0,0.001,\n"
        f"b,{TIRE},{SOIL},,,,\n"
        f"c,{TIRE},{SOIL},0.1,0.8,0.002,\n"
        f"d,{TIRE},sandy-loam-w6.9,,,,3.5\n")
    _same_as_one_pass(capsys, tmp_path, cases, (1, 2, 3))
    summary = partitioned.predict_file(cases, tmp_path / "p.csv",
                                       partitioned.Options(str(cases)), rows=1)
    assert (summary.cases, summary.parts, summary.recomputed) == (4, 4, 4)
    header = (tmp_path / "p.csv").read_text().splitlines()[0]
    assert "deflection_coefficient [m*Pa**0.8/N]" in header
    assert "deflection_coefficient [m*Pa/N]" in header


def _random_cases(path, n, seed=5):
    return random_cases_file(path, n, seed)


def test_uncertainty_and_models_are_the_same_in_parts(capsys, tmp_path):
    cases = _random_cases(tmp_path / "cases.csv", 40)
    _same_as_one_pass(capsys, tmp_path, cases, (7, 40), "--uncertainty", "64", "--seed", "11",
                      "--models", "all", "--units", "paper")


def test_xlsx_in_and_out(capsys, tmp_path):
    frame = pd.read_csv(_random_cases(tmp_path / "c.csv", 25))
    cases = tmp_path / "cases.xlsx"
    frame.to_excel(cases, index=False)
    _same_as_one_pass(capsys, tmp_path, cases, (4,), suffix=".xlsx")


def test_yaml_in(capsys, tmp_path):
    cases = tmp_path / "cases.yaml"
    cases.write_text("\n".join(f"- {{tire: {TIRE}, soil: {SOIL}, 'load [kgf]': {2000 + i}}}"
                               for i in range(9)) + "\n- {tire: nope, soil: " + SOIL + "}\n")
    _same_as_one_pass(capsys, tmp_path, cases, (2, 3))


def _counted(monkeypatch, module, name, calls):
    real = getattr(module, name)

    def counting(*args, **kwargs):
        calls.append(kwargs.get("data_only", name))
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, counting)


def _mixed_cases(path):
    """Cases in XLSX or YAML: a load as a formula with no saved value in XLSX (refused),
    and a1 with α = 1 and α = 0.8: a column each, so parts of 2 rows are computed again."""
    header = ["case", "tire", "soil", "load [kgf]", "deflection_offset [cm]",
              "deflection_exponent [-]", "deflection_coefficient [cm*(kgf/cm**2)**alpha/kgf]"]
    rows = [["a", TIRE, SOIL, 2600, 0.1, 1.0, 0.001], ["b", TIRE, SOIL, "=2000+600"],
            ["c", TIRE, SOIL, 2700], ["d", TIRE, SOIL, 2800, 0.1, 0.8, 0.002],
            ["e", TIRE, SOIL, 2900]]
    if path.suffix == ".xlsx":
        from openpyxl import Workbook

        book = Workbook()
        book.active.title = "cases"
        for row in [header] + rows:
            book.active.append(row)
        book.save(path)
    else:
        rows[1][3] = [2000, 600]                         # a list: refused
        path.write_text("\n".join("- {" + ", ".join(f"'{h}': {v!r}" for h, v in zip(header, r))
                                   + "}" for r in rows))
    return path


@pytest.mark.parametrize("suffix", [".xlsx", ".yaml"])
def test_xlsx_and_yaml_are_read_once_in_parts(capsys, monkeypatch, tmp_path, suffix):
    import openpyxl

    cases = _mixed_cases(tmp_path / f"cases{suffix}")
    whole = _predict(capsys, cases, tmp_path / "whole.csv")
    reads, books, summaries = [], [], []
    _counted(monkeypatch, tables, "read_xlsx" if suffix == ".xlsx" else "_read_yaml", reads)
    _counted(monkeypatch, openpyxl, "load_workbook", books)
    real = partitioned.predict_file
    monkeypatch.setattr(partitioned, "predict_file",
                        lambda *a, **k: summaries.append(real(*a, **k)) or summaries[-1])
    parts = _predict(capsys, cases, tmp_path / "parts.csv", "--partition-rows", "2")
    assert parts == whole and parts[0] == 1 and parts[2][0].startswith("row 2:")
    assert (summaries[0].parts, summaries[0].recomputed) == (3, 2)  # so cut again for those
    assert len(reads) == 1
    # the formula check opens the workbook once more, for the formulas (data_only=False)
    assert books == ([True, False] if suffix == ".xlsx" else [])


def test_many_refused_rows_each_go_to_their_own_part(capsys, tmp_path):
    # 600 rows, every second one a list where a row belongs: 300 refused by the reader
    cases = tmp_path / "cases.yaml"
    cases.write_text("".join(f"- [{i}, 2]\n" if i % 2 else
                             f"- {{tire: {TIRE}, soil: {SOIL}, 'load [kgf]': {2000 + i}}}\n"
                             for i in range(600)))
    raw = tables.read_table(cases)
    assert len(raw.errors) == 300
    parts = list(partitioned.partitions(cases, 7, raw))
    assert [p.rows[0] for p in parts] == list(range(1, 601, 7))
    for part in parts:
        assert list(part.errors) == [r for r in part.rows.tolist() if r % 2 == 0]
        assert all(part.errors[r] is raw.errors[r] for r in part.errors)
    code, _, lines = _same_as_one_pass(capsys, tmp_path, cases, (7, 200))
    assert code == 1 and len(lines) == 300 and lines[0].startswith("row 2:")


def test_a_header_only_file_is_refused_as_in_one_pass(tmp_path):
    cases = tmp_path / "cases.csv"
    cases.write_text("tire,soil\n\n\n")
    with pytest.raises(TableError) as one:
        tables.read_table(cases)
    with pytest.raises(TableError) as parts:
        partitioned.predict_file(cases, tmp_path / "out.csv", partitioned.Options(str(cases)),
                                 rows=1)
    assert str(parts.value) == str(one.value)
    assert not (tmp_path / "out.csv").exists()


def test_a_bad_header_is_refused_before_anything_is_computed(capsys, tmp_path):
    cases = tmp_path / "cases.csv"
    cases.write_text(f"tire,soil,lode [kgf]\n{TIRE},{SOIL},2600\n")
    assert main(["predict", str(cases), "-o", str(tmp_path / "o.csv"),
                 "--partition-rows", "10"]) == 2
    err = capsys.readouterr().err
    assert "unknown column 'lode'" in err and "did you mean 'load'" in err
    assert "Traceback" not in err


def test_bad_partition_rows(capsys, tmp_path):
    cases = _random_cases(tmp_path / "cases.csv", 3)
    assert main(["predict", str(cases), "-o", str(tmp_path / "o.csv"),
                 "--partition-rows", "0"]) == 2
    assert "--partition-rows = 0 is not allowed; allowed: a number of rows ≥ 1" in \
        capsys.readouterr().err


def test_parts_on_threads_are_written_in_file_order_whichever_finishes_first(
        monkeypatch, tmp_path):
    cases = random_cases_file(tmp_path / "cases.csv", 40, seed=5)
    options = partitioned.Options(str(cases))
    partitioned.predict_file(cases, tmp_path / "here.csv", options, rows=10)
    real, threads = partitioned.predict_part, []

    def first_part_last(part, *args):
        threads.append(threading.get_ident())
        if part.first_row == 1:
            time.sleep(0.5)             # the second part is done before the first
        return real(part, *args)

    monkeypatch.setattr(partitioned, "predict_part", first_part_last)
    with partitioned.on_threads() as (submit, in_flight):
        summary = partitioned.predict_file(cases, tmp_path / "threads.csv", options, submit,
                                           in_flight, rows=10)
    assert (summary.cases, summary.parts) == (40, 4)
    assert len(set(threads)) == 2
    assert (tmp_path / "threads.csv").read_bytes() == (tmp_path / "here.csv").read_bytes()


def test_a_large_csv_is_computed_in_parts_with_one_pass_bytes(monkeypatch, tmp_path):
    import terra.cli

    cases = random_cases_file(tmp_path / "cases.csv", 300, seed=8)
    assert main(["predict", str(cases), "-o", str(tmp_path / "whole.csv")]) == 0
    calls, real = [], partitioned.predict_file

    def spy(*args, **kwargs):
        calls.append(inspect.signature(real).bind(*args, **kwargs).arguments["rows"])
        return real(*args, **kwargs)

    monkeypatch.setattr(partitioned, "predict_file", spy)
    monkeypatch.setattr(terra.cli, "PARTS_FROM_BYTES", cases.stat().st_size)
    monkeypatch.setattr(partitioned, "PART_ROWS", 70)
    assert main(["predict", str(cases), "-o", str(tmp_path / "parts.csv")]) == 0
    assert calls == [70]
    assert (tmp_path / "parts.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()


@pytest.mark.slow
def test_memory_is_bounded_by_the_part_not_the_file(tmp_path):
    # 12,000 rows (tracemalloc slows every allocation: 60,000 took 60-80 s), both runs
    # warm: a first call's one-off allocations would count in the whole file's peak only
    small = _random_cases(tmp_path / "small.csv", 50)
    partitioned.predict_file(small, tmp_path / "small-out.csv", partitioned.Options(str(small)),
                             rows=50)
    cases = _random_cases(tmp_path / "cases.csv", 12_000)
    options = partitioned.Options(str(cases))
    whole = peak_memory(lambda: partitioned.predict_file(cases, tmp_path / "a.csv", options,
                                                         rows=12_000))
    parts = peak_memory(lambda: partitioned.predict_file(cases, tmp_path / "b.csv", options,
                                                         rows=600))
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    # allocations scale with the part: 20 times fewer rows at a time, well under a third
    assert parts < whole / 3, (parts, whole)


@pytest.mark.parametrize("position", ["first", "later"])
def test_a_row_with_an_extra_value_is_refused_wherever_it_is(tmp_path, position):
    # pandas only warns, and drops the value, when the first data row is the long one
    good, long = f"{TIRE},{SOIL},2600", f"{TIRE},{SOIL},2,600"
    rows = [long, good] if position == "first" else [good, long]
    cases = tmp_path / "cases.csv"
    cases.write_text("tire,soil,load [kgf]\n" + "\n".join(rows) + "\n")
    raw = tables.read_table(cases)
    row = 1 if position == "first" else 2
    assert list(raw.errors) == [row]
    assert str(raw.errors[row]).endswith(
        f"row {row}: 4 values in a row of 3 columns; allowed: 3 values, one per column "
        "(a decimal comma? write 1.5, not 1,5)")


# --- killed runs: their own temporary file removed on SIGTERM, stale ones by the next run


def _temps(folder, name="out.csv"):
    return sorted(p.name for p in folder.glob(f".{name}.*.tmp*"))


@pytest.mark.slow
def test_sigterm_mid_run_removes_its_temporary_file_and_keeps_the_output(tmp_path):
    # parts of 20 cases of 2,000 samples: a part about a tenth of a second, 60 of them
    cases = _random_cases(tmp_path / "cases.csv", 1_200)
    out = tmp_path / "out.csv"
    out.write_bytes(b"an earlier output\n")
    proc = start("import sys; from terra.cli import main; sys.exit(main(sys.argv[1:]))",
                 ["predict", cases, "-o", out, "--partition-rows", "20", "--uncertainty",
                  "2000", "--seed", "1"], cwd=tmp_path)
    try:
        # a first part is in the temporary file: the run is under way
        wait_until(lambda: any(p.stat().st_size for p in tmp_path.glob(".out.csv.*")),
                   120, "the run's temporary file to grow", proc)
        proc.send_signal(signal.SIGTERM)
        _, err = finish(proc, 60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(30)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert err.splitlines()[-1] == f"terra predict: terminated (SIGTERM); nothing written to {out}"
    assert "Traceback" not in err
    assert _temps(tmp_path) == [] and out.read_bytes() == b"an earlier output\n"


@pytest.mark.parametrize("parts", [(), ("--partition-rows", "2")])
def test_a_later_run_removes_the_stale_temporary_files_of_its_output_only(
        capsys, tmp_path, parts):
    from terra.files import host_tag

    cases = _random_cases(tmp_path / "cases.csv", 3)
    out = tmp_path / "out.csv"
    live = start("import sys; sys.stdin.read()")         # a run still writing
    try:
        def temp(name, pid, tag=host_tag()):
            path = tmp_path / f".{name}.{pid}.{tag}.0badf00d.tmp.csv"
            path.write_bytes(b"partial")
            return path

        dead = dead_pid()
        stale = [temp("out.csv", dead), tmp_path / ".out.csv.0badf00d.tmp.csv"]  # older name
        stale[1].write_bytes(b"partial")
        kept = [temp("out.csv", live.pid),                  # a live process's
                temp("out.csv", dead, "0123abcd"),         # another host's, recent
                temp("other.csv", dead),                   # another output's
                tmp_path / ".notes.0badf00d.tmp"]          # not terra's
        kept[-1].write_bytes(b"someone else's")
        assert main(["predict", str(cases), "-o", str(out), *parts]) == 0
        assert "3 cases: 3 computed" in capsys.readouterr().err
        assert not any(p.exists() for p in stale)
        assert all(p.read_bytes() in (b"partial", b"someone else's") for p in kept)
        assert len(pd.read_csv(out)) == 3
    finally:
        live.stdin.close()
        live.wait(30)
