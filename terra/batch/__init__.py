"""Generic report-building machinery: run parameterised notebooks, render, index.

Knows nothing of tire physics. Importing this package is cheap: papermill and nbconvert
are imported only inside the worker processes that execute and render notebooks.

Notebook side: ``display_summary`` and ``display_table`` (see ``terra.reporting.notebook``).
Batch side: ``Job``, ``build`` (``terra.reporting.batch``) and ``write_index``.
"""

from .batch import BuildResult, IndexSpec, Job, JobResult, build
from .index import write_index
from .notebook import SUMMARY_MIME, display_summary, display_table
from .render import pdf_available, pdf_missing_packages

__all__ = ["SUMMARY_MIME", "BuildResult", "IndexSpec", "Job", "JobResult", "build",
           "display_summary", "display_table", "pdf_available", "pdf_missing_packages",
           "write_index"]
