"""The fingerprint cache: whether a report in the folder is complete and current.

A job is *cached* (not run) when its manifest's fingerprint matches and all its outputs
exist. The fingerprint covers the notebook's bytes, the parameters, title and subtitle,
the caller's ``extra_fingerprint`` (data files, versions), the templates and this
package's code, and whether a PDF is built.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..files import atomic_write
from .jobs import KEY, Job, JobResult
from .render import HTML_TEMPLATE
from .worker import MANIFEST, read_manifest

FORMAT = 1  # bump to invalidate every cached report when the layout changes


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def static_fingerprint(template_dir: Path) -> str:
    """Hash of the templates and of this package's code (both shape every report)."""
    h = hashlib.sha256()
    roots = [Path(template_dir) / HTML_TEMPLATE, Path(__file__).parent]
    if not (roots[0] / "conf.json").is_file():
        raise FileNotFoundError(f"report template {roots[0]} not found; pass template_dir= "
                                "the folder holding terra_html/")
    for root in roots:
        for path in sorted(p for p in root.rglob("*") if p.is_file() and p.suffix != ".pyc"):
            h.update(str(path.relative_to(root.parent)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()


_NOTEBOOK_HASHES: dict[tuple[str, int, int], str] = {}


def _notebook_hash(path: Path) -> str:
    """sha256 of a notebook's bytes, memoised by (path, size, mtime) for big batches."""
    st = path.stat()
    memo = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    if memo not in _NOTEBOOK_HASHES:
        _NOTEBOOK_HASHES[memo] = _sha256(path.read_bytes())
    return _NOTEBOOK_HASHES[memo]


def fingerprint(job: Job, extra: str, static: str, pdf: bool, version: str) -> str:
    """sha256 identifying everything a report's content depends on."""
    try:
        params = json.dumps(job.parameters, sort_keys=True, separators=(",", ":"))
    except TypeError as exc:
        raise ValueError(f"job {job.key!r}: parameters must be JSON-serialisable "
                         f"(str, numbers, bool, None, lists, dicts): {exc}") from None
    doc = {"format": FORMAT, "notebook": _notebook_hash(Path(job.notebook)), "parameters": params,
           "title": job.title, "subtitle": job.subtitle, "extra": extra, "static": static,
           "pdf": pdf, "version": version, "page_budget": job.page_budget}
    return _sha256(json.dumps(doc, sort_keys=True).encode())


def _manifest_paths(job_dir: Path, manifest: dict) -> dict[str, Path] | None:
    """The report's files by kind, from its manifest; None unless all of them exist."""
    outputs = manifest.get("outputs")
    if not isinstance(outputs, dict):
        return None
    paths = {kind: job_dir / name for kind, name in outputs.items() if isinstance(name, str)
             and name}
    if not paths or not all(p.is_file() for p in paths.values()):
        return None
    return paths


def _summary(manifest: dict) -> dict:
    summary = manifest.get("summary")
    return summary if isinstance(summary, dict) else {}


def _count(manifest: dict, name: str) -> int | None:
    """A whole number of the manifest (``pages``, ``page_budget``), or None."""
    value = manifest.get(name)
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def cached_result(job: Job, job_dir: Path, fp: str) -> JobResult | None:
    """The job's JobResult if its report is complete and current, else None."""
    manifest = read_manifest(job_dir)
    if not manifest or manifest.get("fingerprint") != fp:
        return None
    paths = _manifest_paths(job_dir, manifest)
    if paths is None:
        return None
    if "title" not in manifest:  # written before titles were recorded: add them
        manifest.update(title=job.title, subtitle=job.subtitle)
        atomic_write(job_dir / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True))
    return JobResult(job.key, job.title, job.subtitle, "cached", "", paths.get("ipynb"),
                     paths.get("html"), paths.get("pdf"), _summary(manifest),
                     pages=_count(manifest, "pages"), page_budget=job.page_budget)


def other_reports(out_dir: Path, keys) -> list[JobResult]:
    """The complete reports in *out_dir* whose key is not in *keys*, sorted by key.

    A report is complete when its folder has a manifest naming it whose outputs all
    exist (see worker.write_manifest). Title and subtitle come from the manifest; one
    written before they were recorded shows the key.
    """
    others = []
    for job_dir in sorted(out_dir.iterdir(), key=lambda p: p.name):
        key = job_dir.name
        if key in keys or not KEY.match(key) or not job_dir.is_dir():
            continue
        manifest = read_manifest(job_dir)
        if not manifest or manifest.get("key") != key:
            continue
        paths = _manifest_paths(job_dir, manifest)
        if paths is None:
            continue
        others.append(JobResult(key, str(manifest.get("title") or key),
                                str(manifest.get("subtitle") or ""), "kept", "",
                                paths.get("ipynb"), paths.get("html"), paths.get("pdf"),
                                _summary(manifest), pages=_count(manifest, "pages"),
                                page_budget=_count(manifest, "page_budget")))
    return others
