"""Read and write overrides files: values that replace bundled estimates, per tire or soil.

Written by ``terra calibrate`` (:func:`write_overrides`), read by ``terra reports
--overrides`` (:func:`load_overrides`); the format and its precedence are in
docs/measured-data.md.

>>> data = {"all": {"k": 1.4}, "soil": {"sandy-loam-w6.9": {"shear_modulus": "2 cm"}}}
>>> check_overrides(data)
>>> [(scope, ident, {n: round(v, 4) for n, v in values.items()})
...  for scope, ident, values in override_values(data)]
[('all', '', {'k': 1.4}), ('soil', 'sandy-loam-w6.9', {'shear_modulus': 0.02})]
"""

import hashlib
from pathlib import Path

import yaml

from .. import __version__
from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE
from ..files import atomic_write
from . import paper
from .errors import InputError, echo
from .schema import INPUTS
from .values import to_si
from .yamlfile import load_yaml

SECTIONS = ("all", "soil", "tire", "eq31")
#: The suffixes of an overrides file (it is YAML).
SUFFIXES = (".yaml", ".yml")
#: Inputs an overrides file may set (not the operating point of a case).
OVERRIDABLE = tuple(n for n in INPUTS if n not in ("slip", "load", "inflation_pressure"))


class OverridesError(InputError):
    """An overrides file or mapping that cannot be used; names the entry at fault."""


def load_overrides(path):
    """Read and check an overrides YAML file; returns the mapping."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise OverridesError(".yaml or .yml", path=str(path),
                             problem=f"an overrides file is YAML, not {path.suffix or 'no suffix'}")
    if not path.is_file():
        raise OverridesError("an existing overrides file", path=str(path),
                             problem="no such file")
    try:
        data = load_yaml(path.read_text(encoding="utf-8")) or {}
    except InputError as err:
        raise OverridesError(err.allowed, path=str(path), column=err.column,
                             problem=err.problem) from None
    except (yaml.YAMLError, UnicodeDecodeError):
        raise OverridesError("a YAML mapping with sections " + ", ".join(SECTIONS),
                             path=str(path), problem="not valid YAML") from None
    try:
        check_overrides(data)
    except InputError as err:
        raise err.at(path=str(path)) from None
    return data


def check_overrides(data):
    """Raise :class:`OverridesError` naming the first bad entry of an overrides mapping."""
    list(override_values(data))
    if data.get("eq31") is not None:
        eq31_coefficients(data["eq31"])


def override_values(data):
    """Yield ``(scope, id, {input: SI value})`` for ``all`` then each tire and soil entry."""
    if not isinstance(data, dict):
        raise OverridesError("a mapping with sections " + ", ".join(SECTIONS),
                             column="overrides", value=data)
    for section in data:
        if section not in SECTIONS:
            raise OverridesError(", ".join(SECTIONS), column="section", value=section)
    yield "all", "", _entry("all", data.get("all") or {})
    known = {"soil": paper.soil_ids(), "tire": paper.tire_ids()}
    for scope in ("tire", "soil"):
        section = data.get(scope) or {}
        if not isinstance(section, dict):
            raise OverridesError(f"a mapping of {scope} id to values", column=scope,
                                 value=section)
        for ident, entry in section.items():
            if str(ident) not in known[scope]:
                raise OverridesError("a bundled id: " + ", ".join(known[scope]),
                                     column=scope, value=str(ident))
            yield scope, str(ident), _entry(f"{scope}.{ident}", entry)


def _entry(where, entry):
    if not isinstance(entry, dict):
        raise OverridesError("a mapping of input name to value", column=where, value=entry)
    alpha = 1.0
    if "deflection_exponent" in entry:
        alpha = to_si("deflection_exponent", entry["deflection_exponent"],
                      column=f"{where}.deflection_exponent")
    elif "deflection_coefficient" in entry:
        raise OverridesError("deflection_exponent beside it (a1's unit carries α)",
                             column=f"{where}.deflection_coefficient",
                             problem="deflection_coefficient without deflection_exponent")
    out = {}
    for name, value in entry.items():
        if name not in OVERRIDABLE:
            raise OverridesError(", ".join(OVERRIDABLE), column=f"{where}.{name}",
                                 problem=f"{echo(name)!r} is not an input an override may set")
        out[name] = to_si(name, value, alpha=alpha, column=f"{where}.{name}")
    return out


def eq31_coefficients(eq31):
    """(slope [-], intercept [Pa]) of eq. 31 from an ``eq31`` entry."""
    if not isinstance(eq31, dict) or set(eq31) - {"slope", "intercept"}:
        raise OverridesError("a mapping with 'slope' and 'intercept'", column="eq31",
                             value=eq31)
    slope = to_si("k", eq31.get("slope", PAPER_SLOPE), column="eq31.slope")
    intercept = to_si("q", eq31.get("intercept", f"{PAPER_INTERCEPT_KGF_CM2} kgf/cm**2"),
                      column="eq31.intercept")
    return slope, intercept


def flat_overrides(data, tire=None, soil=None):
    """The overrides that apply to one tire and soil, as {input: text with unit}.

    For a notebook's ``overrides`` parameter: ``all``, then the tire's, then the soil's.
    """
    if not data:
        return {}
    out = dict(data.get("all") or {})
    if tire:
        out.update((data.get("tire") or {}).get(tire) or {})
    if soil:
        out.update((data.get("soil") or {}).get(soil) or {})
    return {n: (v if isinstance(v, str) else float(v)) for n, v in out.items()}


def describe_overrides(path):
    """One line naming an overrides file and its header comments, for reports."""
    path = Path(path)
    header = [line[1:].strip() for line in path.read_text(encoding="utf-8").splitlines()
              if line.startswith("#")]
    return f"{path.name}: " + "; ".join(header[1:]) if header else path.name


def check_output(path):
    """``path`` as a Path; raises :class:`OverridesError` unless it ends .yaml or .yml."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise OverridesError(".yaml or .yml", column="output", path=str(path),
                             problem=f"an overrides file is YAML, not "
                                     f"{path.suffix or 'a file without suffix'}")
    return path


def write_overrides(result, path):
    """Write the determined constants of a calibration as an overrides YAML file.

    ``result`` is a :class:`terra.analysis.calibration.CalibrationResult`. The header
    comments name the measured data (path and sha256), the date and the terra version;
    constants that were not determined are listed as comments, not written.
    """
    path = check_output(path)
    lines = ["# terra calibration overrides"]
    for label, data_path in (("measured data", result.measured_path),
                             ("load-deflection data", result.deflection_path)):
        if data_path:
            lines.append(f"# {label}: {data_path} (sha256 {_sha256(data_path)[:16]})")
    for source in result.sources:
        lines.append(f"# source: {_one_line(source)}")
    lines.append(f"# written: {result.date} by terra {__version__}")
    for p in result.parameters:
        if not p.determined:
            lines.append(f"# not determined, not written: {p.constant} ({_one_line(p.key)}): "
                         f"{p.reason}")
        elif not p.by_id:
            lines.append(f"# not written (given by values, no id): {p.constant} "
                         f"({_one_line(p.key)}) = {p.value:.6g} {p.unit}")
    body = yaml.safe_dump(result.overrides(), sort_keys=False, allow_unicode=True)
    text = "\n".join(lines) + "\n" + (body if body.strip() != "{}" else "{}\n")
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, text)
    return path


def _one_line(text):
    """Text for a YAML comment: a line break would end the comment."""
    return " ".join(str(text).split())


def _sha256(path):
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "unavailable"
