"""Writes examples/site-synthetic.csv: a synthetic site, not a measured one.

A 25 × 17 grid at 25 m of volcanic clay with a wet valley along y = 200 + 80 sin(2πx/600);
at a distance d from it, w = 80 + 40 exp(−(d/60)²) % (within 76–123 %) and
CI = 4.4 − 3.0 exp(−(d/60)²) kgf/cm², each with uniform noise (docs/machine.md).
"""

from pathlib import Path

import numpy as np


def main(path=Path(__file__).with_name("site-synthetic.csv")):
    rng = np.random.default_rng(20261224)
    lines = ["x [m],y [m],soil_type,water_content [%],cone_index [kgf/cm**2],source"]
    for y in np.arange(0, 401, 25.0):
        for x in np.arange(0, 601, 25.0):
            d = abs(y - (200 + 80 * np.sin(2 * np.pi * x / 600)))
            valley = np.exp(-(d / 60) ** 2)
            w = np.clip(80 + 40 * valley + rng.uniform(-3, 3), 76, 123)
            ci = 4.4 - 3.0 * valley + rng.uniform(-0.2, 0.2)
            lines.append(f"{x:g},{y:g},volcanic clay,{w:.1f},{ci:.2f},"
                         "synthetic example: not measured")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
