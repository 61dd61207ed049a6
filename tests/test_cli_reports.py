"""``terra reports`` options on the command line: refused as argparse refuses, before any
work, with the option, the value and what is allowed. No report is built here."""

import pytest

from terra.cli import main


@pytest.mark.parametrize("value", ["0", "-3", "two", "1.5", ""])
def test_jobs_below_one_or_not_a_number_is_refused(value, tmp_path, capsys):
    out = tmp_path / "reports"
    with pytest.raises(SystemExit) as caught:
        main(["reports", "--jobs", value, "-o", str(out), "--no-pdf"])
    assert caught.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: terra reports")
    assert (f"terra reports: error: argument --jobs: {value!r} is not allowed; allowed: a "
            "whole number of parallel workers ≥ 1 (leave --jobs out for all cores)") in err
    assert "Traceback" not in err and not out.exists()


def test_jobs_one_or_more_is_taken():
    from terra.cli import build_parser

    args = build_parser().parse_args(["reports", "--jobs", "3"])
    assert args.jobs == 3
    assert build_parser().parse_args(["reports"]).jobs is None       # all cores
