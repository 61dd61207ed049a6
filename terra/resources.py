"""Files terra ships inside the package: notebooks, report templates, data.

Found through :mod:`importlib.resources`, so an installed wheel works as a checkout does
(in a checkout the editable install maps ``terra.notebooks`` and ``terra.templates`` to
the repository's top-level ``notebooks/`` and ``templates/``).

>>> notebook("design_report.ipynb").name
'design_report.ipynb'
>>> (templates_dir() / "terra_html" / "conf.json").is_file()
True
"""

from importlib import resources
from pathlib import Path


def _folder(package):
    return Path(str(resources.files(package)))


def notebook(name):
    """Path of a bundled notebook, e.g. ``design_report.ipynb``."""
    path = _folder("terra.notebooks") / name
    if not path.is_file():
        raise FileNotFoundError(f"notebook {name!r} is not bundled with terra (looked in "
                                f"{path.parent})")
    return path


def templates_dir():
    """The folder holding the nbconvert template ``terra_html``."""
    return _folder("terra.templates")


def data_file(name):
    """Path of a bundled data file in ``terra/data``."""
    return _folder("terra.data") / name
