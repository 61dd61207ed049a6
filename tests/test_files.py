"""Tests of terra.files' output checks: an output that is an input, or cannot be written.

Tests may run as root, whom permissions do not stop: a folder that may not be written is
simulated by replacing ``os.access`` (what the check asks) for that folder only, and a
read-only file system by ``os.statvfs``; errors at write time are raised in the
``atomic_file`` block as the operating system raises them.
"""

import errno
import os
from pathlib import Path

import pytest

from terra import files
from terra.files import OutputError, atomic_file, check_output, refuse_inputs


def test_same_file_by_any_path(tmp_path):
    cases = tmp_path / "cases.csv"
    cases.write_text("x")
    (tmp_path / "sub").mkdir()
    os.symlink(cases, tmp_path / "link.csv")
    os.link(cases, tmp_path / "hard.csv")
    for other in ("cases.csv", "link.csv", "hard.csv", "sub/../cases.csv"):
        with pytest.raises(OutputError, match="would overwrite the cases file"):
            refuse_inputs([tmp_path / other], [("cases file", cases)])
    refuse_inputs([tmp_path / "results.csv"], [("cases file", cases), ("overrides", None)])


def _no_access_to(monkeypatch, folder):
    real = os.access
    monkeypatch.setattr(files.os, "access",
                        lambda p, mode, **k: False if Path(p) == folder else real(p, mode, **k))


def test_folder_that_may_not_be_written(tmp_path, monkeypatch):
    folder = tmp_path / "locked"
    folder.mkdir()
    _no_access_to(monkeypatch, folder)
    with pytest.raises(OutputError) as caught:
        check_output(folder / "new" / "results.csv")       # the nearest existing folder
    assert str(caught.value) == (f"{folder}/new/results.csv: permission denied: cannot write "
                                 f"in the folder '{folder}'; allowed: an output in a folder "
                                 "you may write to")


def test_read_only_file_system(tmp_path, monkeypatch):
    _no_access_to(monkeypatch, tmp_path)
    real = os.statvfs

    class ReadOnly:
        f_flag = os.ST_RDONLY

    monkeypatch.setattr(files.os, "statvfs",
                        lambda p: ReadOnly() if Path(p) == tmp_path else real(p))
    with pytest.raises(OutputError, match="is on a read-only file system") as caught:
        check_output(tmp_path / "results.csv")
    assert caught.value.errno == errno.EROFS


def test_folder_where_a_file_is_meant_and_the_reverse(tmp_path):
    (tmp_path / "results.csv").mkdir()
    (tmp_path / "afile").write_text("x")
    with pytest.raises(OutputError, match="results.csv: is a folder, not a file"):
        check_output(tmp_path / "results.csv")
    with pytest.raises(OutputError, match="afile: is a file, not a folder"):
        check_output(tmp_path / "afile", folder=True)
    for output in ("afile/results.csv", "afile/deeper/results.csv"):
        with pytest.raises(OutputError, match=f"'{tmp_path}/afile' is a file, not a folder"):
            check_output(tmp_path / output)
    with pytest.raises(OutputError, match="is a file, not a folder"):
        check_output(tmp_path / "afile" / "reports", folder=True)
    assert check_output(tmp_path / "new" / "results.csv") == tmp_path / "new" / "results.csv"


@pytest.mark.parametrize("code, problem", [
    (errno.ENOSPC, "no space left on the device; nothing was written"),
    (errno.EDQUOT, "no space left on the device; nothing was written"),
    (errno.EACCES, "permission denied: cannot write in the folder '{folder}'"),
    (errno.EROFS, "the folder '{folder}' is on a read-only file system"),
    (errno.EISDIR, "is a folder, not a file"),
    (errno.ENAMETOOLONG, "the file name is too long")])
def test_a_write_that_fails_names_the_output_not_the_temporary_file(tmp_path, code, problem):
    out = tmp_path / "results.csv"
    out.write_text("before")
    with pytest.raises(OutputError) as caught:
        with atomic_file(out) as tmp:
            tmp.write_text("partial")
            raise OSError(code, os.strerror(code), str(tmp))     # as open() or write() raise
    text = str(caught.value)
    assert text.startswith(f"{out}: {problem.format(folder=tmp_path)}"), text
    assert ".tmp" not in text and caught.value.errno in (code, errno.ENOSPC)
    assert out.read_text() == "before" and os.listdir(tmp_path) == ["results.csv"]


def test_other_errors_inside_a_write_are_left_as_they_are(tmp_path):
    """An input that cannot be read, or a lost connection, is not the output's problem."""
    for err in (PermissionError(errno.EACCES, "Permission denied", str(tmp_path / "in.csv")),
                ConnectionRefusedError(errno.ECONNREFUSED, "Connection refused")):
        with pytest.raises(type(err)) as caught:
            with atomic_file(tmp_path / "out.csv"):
                raise err
        assert caught.value is err
