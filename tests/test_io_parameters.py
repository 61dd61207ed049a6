"""terra.io.parameters: a run's samples, seed and slip range, by one set of rules.

The design notebook checks its parameters with :func:`check_report` in the cell after the
parameters cell; ``terra predict`` checks ``--uncertainty`` and ``--seed`` with the same
functions. Bad values are one line (a ParameterError, an InputError) naming the
parameter, the value as set and what is allowed.
"""

import json

import pytest

from terra.cli import main
from terra.io import parameters
from terra.io.errors import InputError, ParameterError
from terra.reports import design
from terra.resources import notebook

NOTEBOOK = notebook("design_report.ipynb")
TIRE, SOIL = "14.00-24-10PR-FG", "volcanic-clay-w98.2"


def notebook_cells():
    return json.loads(NOTEBOOK.read_text(encoding="utf-8"))["cells"]


def default_parameters():
    """The parameters cell of the design notebook, run: its defaults."""
    cell = next(c for c in notebook_cells() if "parameters" in c["metadata"].get("tags", []))
    values = {}
    exec("".join(cell["source"]), {}, values)                # plain assignments only
    return values


def test_the_notebooks_defaults_pass():
    values = default_parameters()
    parameters.check_report(values["slip_range"], values["uncertainty_samples"],
                            values["uncertainty_seed"])
    assert parameters.check_slip_range(["0 %", "100 %"]) == (0.0, 1.0)


@pytest.mark.parametrize("name, value, shown", [
    ("uncertainty_samples", 0, "0"), ("uncertainty_samples", -5, "-5"),
    ("uncertainty_samples", 2.5, "2.5"), ("uncertainty_samples", True, "True"),
    ("uncertainty_samples", "4000", "4000"), ("uncertainty_samples", None, "None"),
    ("uncertainty_seed", -1, "-1"), ("uncertainty_seed", 2**32, "4294967296"),
    ("uncertainty_seed", 1.5, "1.5"),
    ("slip_range", [0, 2], "[0, 2]"), ("slip_range", [1, 0], "[1, 0]"),
    ("slip_range", [0.5, 0.5], "[0.5, 0.5]"), ("slip_range", [0, "150 %"], "[0, '150 %']"),
    ("slip_range", "0-1", "0-1"), ("slip_range", [0], "[0]"), ("slip_range", 1.0, "1"),
    ("slip_range", [0, "fast"], "[0, 'fast']"),
])
def test_a_bad_notebook_parameter_is_one_line(name, value, shown):
    given = dict(slip_range=(0.0, 1.0), uncertainty_samples=4000, uncertainty_seed=1977)
    given[name] = value
    with pytest.raises(ParameterError) as caught:
        parameters.check_report(**given)
    err = caught.value
    allowed = {"uncertainty_samples": parameters.samples_allowed(),
               "uncertainty_seed": "an integer 0 to 4294967295",
               "slip_range": "[low, high] with 0 ≤ low < high ≤ 1"}[name]
    assert str(err) == f"{name} = {shown} is not allowed; allowed: {allowed}"
    assert isinstance(err, InputError) and err.column == name and "\n" not in str(err)
    assert err._render_traceback_() == [f"ParameterError: {err}"]


def test_the_cli_refuses_by_the_same_rule(tmp_path, capsys):
    src = tmp_path / "cases.csv"
    src.write_text(f"tire,soil\n{TIRE},{SOIL}\n", encoding="utf-8")
    out = tmp_path / "out.csv"
    for option, value, notebook_name in (("--uncertainty", 0, "uncertainty_samples"),
                                         ("--uncertainty", -3, "uncertainty_samples"),
                                         ("--seed", -1, "uncertainty_seed")):
        argv = ["predict", str(src), "-o", str(out), option, str(value)]
        assert main(argv + (["--uncertainty", "10"] if option == "--seed" else [])) == 2
        err = capsys.readouterr().err.strip()
        with pytest.raises(ParameterError) as caught:
            parameters.check_report(**{notebook_name: value})
        allowed = caught.value.allowed
        assert err.startswith(f"terra predict: error: {option} = {value} is not allowed; "
                              f"allowed: {allowed}"), err
        assert not out.exists()


def test_the_check_is_the_cell_after_the_parameters_cell():
    cells = notebook_cells()
    i = next(i for i, c in enumerate(cells) if "parameters" in c["metadata"].get("tags", []))
    lines = "".join(cells[i + 1]["source"]).splitlines()
    call = lines.index("check_report(slip_range, uncertainty_samples, uncertainty_seed)")
    assert call < next(n for n, line in enumerate(lines) if "build_case" in line)


def test_the_slip_plots_use_the_same_rule():
    d = design.design(design.build_case(tire=TIRE, soil=SOIL))
    with pytest.raises(ParameterError, match=r"slip_range = \[0, 2\] is not allowed"):
        design.slip_sweep(d, [0, 2])
    assert design.slip_sweep(d, ["10 %", 0.5]).index[[0, -1]].tolist() == [0.1, 0.5]


@pytest.mark.slow
def test_the_notebook_stops_at_its_second_cell(tmp_path):
    """Run by papermill as a build runs it: the error is the one line, in the cell after
    the parameters (and papermill's injected ones), before any figure is made."""
    import papermill

    out = tmp_path / "report.ipynb"
    with pytest.raises(papermill.PapermillExecutionError) as caught:
        papermill.execute_notebook(str(NOTEBOOK), str(out), kernel_name="python3",
                                   parameters={"uncertainty_samples": 0}, progress_bar=False)
    err = caught.value
    assert err.ename == "ParameterError"
    assert err.evalue == ("uncertainty_samples = 0 is not allowed; allowed: a number of "
                          "samples from 1 to 1,000,000 (e.g. 1000): a case's samples are "
                          "computed together, for exact percentiles")
    cells = [c for c in json.loads(out.read_text(encoding="utf-8"))["cells"]    # papermill's
             if "papermill-error-cell-tag" not in c["metadata"].get("tags", [])]  # banners out
    tags = [c["metadata"].get("tags", []) for c in cells]
    failed = next(i for i, c in enumerate(cells)
                  if any(o.get("output_type") == "error" for o in c.get("outputs", [])))
    assert failed == tags.index(["injected-parameters"]) + 1
    assert not any(o.get("output_type") == "display_data"
                   for c in cells[failed:] for o in c.get("outputs", []))
