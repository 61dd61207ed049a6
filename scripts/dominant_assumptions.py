"""Which declared assumption dominates the towed rut depth and rolling resistance, over
every Table 1 tire on every Table 2 soil (the largest Sobol total-order index per case).

    .venv/bin/python scripts/dominant_assumptions.py
"""

import collections

from terra.io import paper
from terra.reports.design import build_case, design, result_spread, sensitivity


def main():
    counts = {"sinkage": collections.Counter(), "rolling_resistance": collections.Counter()}
    between = 0
    for tire in paper.tire_ids():
        for soil in paper.soil_ids():
            d = design(build_case(tire=tire, soil=soil))
            indices = sensitivity(d)
            between += 0 < result_spread(d).probabilities["immobilised"][0] < 1
            for name, counter in counts.items():
                column = indices[name].dropna() if name in indices else None
                top = "(none varies)" if column is None or column.empty or column.max() <= 0 \
                    else column.idxmax()
                counter[top] += 1
    for name, counter in counts.items():
        print(f"{name}: " + ", ".join(f"{k} {v}" for k, v in counter.most_common()))
    print(f"cases with 0 < P(immobilised, towed) < 1: {between}")


if __name__ == "__main__":
    main()
