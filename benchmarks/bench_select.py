"""``terra select`` on the bundled dumper: 13 Table 1 tires × 8 Table 2 soils × its 20
pressures, without and with ``--uncertainty 500``.

Run from the repository root::

    .venv/bin/python benchmarks/bench_select.py [--samples 500] [--seed 1977]

Each run is the real command, ``.venv/bin/terra select examples/dumper.yaml --soils all
-o OUT.csv``, as a subprocess (interpreter start-up and imports included), into a
temporary folder removed at the end. It prints each run's wall time against its target
(30 s without uncertainty, 120 s with it) with PASS/MISS, and the recommendation the
command printed; then the run without uncertainty again with the bundled synthetic site
(``--site``), as a ratio to it.
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TERRA = Path(sys.executable).with_name("terra")
TARGETS = {False: 30.0, True: 120.0}


def run(out, extra):
    start = time.perf_counter()
    done = subprocess.run([str(TERRA), "select", str(ROOT / "examples" / "dumper.yaml"),
                           "--soils", "all", "-o", str(out), *extra],
                          capture_output=True, text=True, check=False)
    return time.perf_counter() - start, done


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--seed", type=int, default=1977)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for uncertain in (False, True):
            extra = ["--uncertainty", str(args.samples), "--seed", str(args.seed)] \
                if uncertain else []
            seconds, done = run(Path(tmp) / "select.csv", extra)
            target = TARGETS[uncertain]
            label = f"--uncertainty {args.samples}" if uncertain else "no uncertainty"
            print(f"terra select, dumper, 13 × 8 × 20, {label}: {seconds:.1f} s "
                  f"(target ≤ {target:g} s: {'PASS' if seconds <= target else 'MISS'}; "
                  f"exit {done.returncode})")
            for line in done.stderr.strip().splitlines():
                print("    " + line)
            if not uncertain:
                plain = seconds
                site = ["--site", str(ROOT / "examples" / "site-synthetic.csv")]
                seconds, done = run(Path(tmp) / "select.csv", site)
                print(f"  the same with --site examples/site-synthetic.csv (425 points): "
                      f"{seconds:.1f} s, {seconds / plain:.2f}× (exit {done.returncode})")
                print("    " + done.stderr.strip().splitlines()[-1])


if __name__ == "__main__":
    main()
