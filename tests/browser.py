"""Test helper: open a page in headless Chromium at a given window size and read back the
``data-*`` attributes a probe script wrote on ``<html>``. The probe goes into a copy of
the page, never into the product page."""

import re
import subprocess
from pathlib import Path


def probe_attributes(chromium: str, page: Path, script: str, tmp_path: Path,
                     window: str = "1366,900") -> dict[str, str]:
    probe = tmp_path / f"{page.stem}-probe.html"
    probe.write_text(page.read_text(encoding="utf-8").replace("</body>", script + "</body>"),
                     encoding="utf-8")
    cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", f"--window-size={window}",
           "--virtual-time-budget=3000", "--dump-dom", probe.as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    return dict(re.findall(r'data-([\w-]+)="([^"]*)"', dom.split(">", 2)[1]))
