"""The table of mpcgen against DAQP and qpOASES on the same QPs: python3 compare.py DIR RESULTS.

Reads, for every case of DIR/cases.txt, DIR/{mpcgen,daqp_c,daqp_internal,qpoases}_CASE.txt (and the turns
run.sh kept, DIR/*_CASE.txt.turnK: each QP's best time over them counts) and the exact first
inputs in DIR/qp_CASE.txt, and writes RESULTS/peers.md and RESULTS/peers.csv: per case and
solver the median, p95 and max
time per QP, the worst first-input error, the share of QPs whose first input is within 1e-6 of
the exact one, and mpcgen's time ratios to DAQP's: to its update and solve timed in C, what a
controller pays per QP, and to its own solve_time, which leaves out the update.
"""

import csv
import sys
from pathlib import Path

import numpy as np

SOLVERS = ("mpcgen", "mpcgen_nopolish", "daqp_c", "daqp_internal", "qpoases")
NAMES = {
    "mpcgen": "mpcgen a-ADMM (defaults: warm, polish)",
    "mpcgen_nopolish": "mpcgen a-ADMM (warm, polish off)",
    "daqp_c": "DAQP in C (update + solve)",
    "daqp_internal": "DAQP (its solve_time)",
    "qpoases": "qpOASES (hotstart)",
}


def exact_inputs(path):
    lines = path.read_text().splitlines()
    n, m, qps, nu, _identity, _steps = (int(v) for v in lines[0].split())
    at = 1 + n + m
    return np.array([[float(v) for v in lines[at + 5 * k + 4].split()] for k in range(qps)])


def read_rows(path):
    return np.array([[float(v) for v in line.split()] for line in path.read_text().splitlines()])


def results(path):
    """Per QP the best time over the turns run.sh kept beside `path` (PATH.turnK), and the
    first inputs (the same in every turn)."""
    rows = read_rows(path)
    micros = rows[:, 0]
    for turn in sorted(path.parent.glob(path.name + ".turn*")):
        micros = np.minimum(micros, read_rows(turn)[:, 0])
    return micros, rows[:, 1:]


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "bench/peers/out")
    dest = Path(sys.argv[2] if len(sys.argv) > 2 else "bench/results")
    table, lines = [], []
    for line in (out / "cases.txt").read_text().splitlines():
        case, label = line.split("\t")
        exact = exact_inputs(out / f"qp_{case}.txt")
        stats = {}
        for solver in SOLVERS:
            path = out / f"{solver}_{case}.txt"
            if not path.exists():
                continue
            micros, inputs = results(path)
            error = np.abs(inputs - exact).max(axis=1)
            error[np.isnan(error)] = np.inf
            stats[solver] = (
                np.median(micros),
                np.percentile(micros, 95, method="inverted_cdf"),
                micros.max(),
                error.max(),
                np.mean(error <= 1e-6),
            )
        for solver, (median, p95, worst, error, exact_share) in stats.items():
            # Median / p95 / max over DAQP's: its update + solve in C, then its solve_time
            # alone (the stricter: mpcgen's times include forming q and the bounds).
            ratios = []
            for yardstick in ("daqp_c", "daqp_internal"):
                d = stats.get(yardstick)
                ratios.append(
                    " / ".join(f"{a / b:.2f}" for a, b in zip((median, p95, worst), d[:3]))
                    if d and solver.startswith("mpcgen")
                    else ""
                )
            table.append([label, NAMES[solver], f"{median:.2f}", f"{p95:.2f}", f"{worst:.2f}",
                          f"{error:.1e}", f"{100 * exact_share:.1f}", *ratios])
    header = ["problem", "solver", "median µs", "p95 µs", "max µs", "worst |u0 - u0*|",
              "% within 1e-6", "÷ DAQP in C: median / p95 / max",
              "÷ DAQP solve_time: median / p95 / max"]
    with open(dest / "peers.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(table)
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "---|" * len(header))
    for row in table:
        lines.append("| " + " | ".join(str(v) for v in row) + " |")
    (dest / "peers.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
