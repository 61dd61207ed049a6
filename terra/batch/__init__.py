"""Generic report-building machinery: run parameterised notebooks, render, index.

Knows nothing of tire physics and imports nothing of terra but ``terra.files``,
``terra.resources`` and ``terra.cluster``. Importing it is cheap: papermill and nbconvert
are imported only in the worker processes that execute and render notebooks.

Notebook side: ``display_summary`` and ``display_table`` (``terra.batch.notebook``).
Batch side: ``Job`` and ``build`` (``terra.batch.run``), ``write_index`` and its
``IndexSpec`` and ``MatrixSpec`` (``terra.batch.index``).
"""

from .index import Category, Column, Figure, IndexSpec, MatrixSpec, write_index
from .jobs import BuildResult, Job, JobResult
from .lock import FolderBusy
from .notebook import SUMMARY_MIME, display_summary, display_table
from .render import pdf_available, pdf_missing_packages
from .run import build

__all__ = ["SUMMARY_MIME", "BuildResult", "Category", "Column", "Figure", "FolderBusy",
           "IndexSpec", "Job", "JobResult", "MatrixSpec", "build", "display_summary",
           "display_table", "pdf_available", "pdf_missing_packages", "write_index"]
