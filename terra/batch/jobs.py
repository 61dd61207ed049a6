"""What a build is given and what it returns: ``Job``, ``JobResult`` and ``BuildResult``.

>>> import tempfile
>>> job = Job("tire-a_soil-1", Path("design_report.ipynb"), {"load_kgf": 2600},
...           "Tire A on soil 1")
>>> job.key, job.parameters["load_kgf"], job.subtitle
('tire-a_soil-1', 2600, '')
>>> with tempfile.TemporaryDirectory() as tmp:
...     result = BuildResult(Path(tmp), [JobResult("a", "A", "", "built"),
...                                      JobResult("b", "B", "", "failed", "ValueError: x")],
...                          pdf=False)
...     print(result.summary_line(), result.ok)
2 reports: 1 built, 0 cached, 1 failed False
>>> big = JobResult("c", "C", "", "built", pages=6, page_budget=5)
>>> BuildResult(Path("nowhere"), [big], pdf=True).summary_line()
'1 reports: 1 built, 0 cached, 0 failed; 1 PDF over its page budget: c (6 pages > 5)'
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

#: What a job key may be: it names the report's folder and files.
KEY = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
#: The longest key: its longest file name, a temporary sibling of ``<key>.ipynb``
#: (``terra.files.temp_sibling``, 43 characters more), stays within the 255 bytes a file
#: name may have.
KEY_MAX = 200
#: A longer text's key: this many characters of its slug, "-" and this many hex digits
#: of the text's sha256.
KEY_PREFIX, KEY_HASH = 64, 12


def key_for(text: str) -> str:
    """A job key for any *text*: its slug, or, past ``KEY_MAX`` characters, a readable
    prefix of the slug and a short hash of the whole text (so two long texts that differ
    anywhere get two keys, and the same text always the same one).

    >>> key_for("007-wet run (2 kgf/cm²)")
    '007-wet-run-2-kgf-cm'
    >>> long = key_for("001-" + "x" * 300)
    >>> len(long), long[:8], long[-13:-12], long == key_for("001-" + "x" * 300)
    (77, '001-xxxx', '-', True)
    """
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", str(text)).strip("-") or "case"
    if len(slug) <= KEY_MAX:
        return slug
    digest = hashlib.sha256(str(text).encode("utf-8", "surrogatepass")).hexdigest()
    return f"{slug[:KEY_PREFIX].rstrip('-._')}-{digest[:KEY_HASH]}"


@dataclass(frozen=True)
class Job:
    """One report to build: a notebook run with *parameters*.

    Parameters
    ----------
    key : str
        Unique name; also the report's folder and file names (letters, digits, ``._-``).
    notebook : Path
        The parameterised notebook (a cell tagged ``parameters``).
    parameters : dict
        Injected by papermill; must be JSON-serialisable (they are fingerprinted).
    title, subtitle : str
        Shown in the report's title block and in the index.
    cost : float
        Relative running time, for scheduling only: the costliest jobs start first, so
        that a long one does not run alone at the end of a build.
    page_budget : int, optional
        Most pages its PDF may have: one over it is printed again, tighter
        (``terra.batch.render.PRINT_FIT``), and one still over it is named in the build's
        last line and in the index. None: no budget.
    """

    key: str
    notebook: Path
    parameters: dict
    title: str
    subtitle: str = ""
    cost: float = 1.0
    page_budget: int | None = None


@dataclass
class JobResult:
    """The state of one report after a build."""

    key: str
    title: str
    subtitle: str
    status: str  # "built", "cached" or "failed"; "kept": another build's report (see build)
    reason: str = ""  # one line, for failed jobs
    ipynb: Path | None = None
    html: Path | None = None
    pdf: Path | None = None
    summary: dict = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)  # stage -> seconds (built jobs)
    pages: int | None = None  # of its PDF; None without one (or not counted)
    page_budget: int | None = None

    @property
    def over_budget(self) -> bool:
        """True when its PDF has more pages than its job's ``page_budget``."""
        return bool(self.pages and self.page_budget and self.pages > self.page_budget)


@dataclass
class BuildResult:
    """Outcome of ``build``: one ``JobResult`` per job, in the order given.

    ``others`` are the complete reports already in the folder that are not jobs of this
    build (status "kept"); they are listed in the index and summary tables but do not
    count towards ``ok``.
    """

    out_dir: Path
    jobs: list[JobResult]
    pdf: bool  # whether PDFs were built (False when requested but unavailable)
    seconds: float = 0.0
    others: list[JobResult] = field(default_factory=list)

    @property
    def all_reports(self) -> list[JobResult]:
        """This build's jobs, then the other reports in the folder: the index's rows."""
        return [*self.jobs, *self.others]

    def by_status(self, status: str) -> list[JobResult]:
        return [j for j in self.jobs if j.status == status]

    @property
    def failed(self) -> list[JobResult]:
        return self.by_status("failed")

    @property
    def ok(self) -> bool:
        """True when no job failed (the CLI exits non-zero otherwise)."""
        return not self.failed

    @property
    def over_budget(self) -> list[JobResult]:
        """This build's jobs whose PDF has more pages than their page budget."""
        return [j for j in self.jobs if j.over_budget]

    def summary_line(self) -> str:
        counts = ", ".join(f"{len(self.by_status(s))} {s}" for s in ("built", "cached", "failed"))
        index = self.out_dir / "index.html"
        where = f" (see {index})" if index.exists() else ""
        n = len(self.others)
        kept = f"; {n} other report{'s' * (n != 1)} kept in the folder" if n else ""
        return f"{len(self.jobs)} reports: {counts}{kept}{over_budget(self.over_budget)}{where}"


#: How many PDFs over their budget the last line names (the index names them all).
NAMED_OVER_BUDGET = 10


def over_budget(jobs: Sequence[JobResult]) -> str:
    """"; 2 PDFs over their page budget: a (6 pages > 5), b (7 pages > 5)", or ""."""
    if not jobs:
        return ""
    named = ", ".join(f"{j.key} ({j.pages} pages > {j.page_budget})"
                      for j in jobs[:NAMED_OVER_BUDGET])
    more = len(jobs) - NAMED_OVER_BUDGET
    named += f" and {more} more" if more > 0 else ""
    return f"; {len(jobs)} {over_budget_words(len(jobs))}: {named}"


def over_budget_words(n: int) -> str:
    """What follows the count *n*: "PDF over its page budget" or "PDFs over their …"."""
    return "PDF over its page budget" if n == 1 else "PDFs over their page budget"


def check_jobs(jobs: Sequence[Job]) -> None:
    """Refuse a bad key, a key given twice or a missing notebook, before anything runs."""
    seen: set[str] = set()
    for job in jobs:
        if not KEY.match(job.key):
            raise ValueError(f"job key {job.key!r} must be letters, digits, '.', '_' or '-' "
                             "(it names the report's folder and files)")
        if len(job.key) > KEY_MAX:
            raise ValueError(f"job key {job.key[:40]!r}… has {len(job.key)} characters; "
                             f"allowed: at most {KEY_MAX} (it names the report's folder and "
                             "files; key_for makes one from any text)")
        if job.key in seen:
            raise ValueError(f"job key {job.key!r} appears twice; keys must be unique")
        seen.add(job.key)
        budget = job.page_budget
        if budget is not None and (isinstance(budget, bool) or not isinstance(budget, int)
                                   or budget < 1):
            raise ValueError(f"job {job.key!r}: page_budget = {budget!r} is not allowed; "
                             "allowed: a whole number of pages ≥ 1, or None for no budget")
        if not Path(job.notebook).is_file():
            raise FileNotFoundError(f"job {job.key!r}: notebook {job.notebook} does not exist")
