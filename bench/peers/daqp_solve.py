"""DAQP on the benchmark's QPs: python3 daqp_solve.py DIR.

Reads DIR/qp_CASE.txt for every case of DIR/cases.txt (written by `cargo run --release -p
mpcgen-bench --bin peers`) and flies
each closed loop as DAQP's embedded interface is meant to be used: `Model.setup` once per loop
(H and C do not change), then `update` of f and the bounds and `solve` for every QP, from
DAQP's default cold start. Best of three rounds per QP, it writes DIR/daqp_internal_CASE.txt
(DAQP's own solve_time, which leaves out the work done in update), each line the time in
microseconds and the first input. daqp_solve.c times update and solve together, in C: from
Python their wall time is mostly the calls' overhead.
"""

import sys
from pathlib import Path

import numpy as np
import daqp

ROUNDS = 3
# DAQP takes a large finite number for a missing bound.
FREE = 1e30


def read(path):
    rows = [np.array(line.split(), dtype=float) for line in path.read_text().splitlines()]
    n, m, qps, nu, identity, steps = (int(v) for v in rows[0])
    h = np.vstack(rows[1 : 1 + n])
    c = np.vstack(rows[1 + n : 1 + n + m])
    at = 1 + n + m
    problems = []
    for k in range(qps):
        q, lo, hi, offset, _exact = rows[at + 5 * k : at + 5 * k + 5]
        problems.append((q, lo, hi, offset))
    return n, nu, bool(identity), steps, h, c, problems


def cases(out):
    """The case names of DIR/cases.txt, in order."""
    return [line.split("\t")[0] for line in (out / "cases.txt").read_text().splitlines()]


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "bench/peers/out")
    for case in cases(out):
        n, nu, identity, steps, h, c, problems = read(out / f"qp_{case}.txt")
        # DAQP minimises x'Hx/2 + f'x: the QP's H is doubled. With the input rows of C the
        # identity, they are DAQP's simple bounds (its first len(bupper) - rows entries).
        a = np.ascontiguousarray(c[n:] if identity else c)
        h2 = 2.0 * h
        bounds = [(np.clip(lo, -FREE, FREE), np.clip(hi, -FREE, FREE)) for _, lo, hi, _ in problems]
        # The first input from the decision variable (u_0 = v_0 - K x0 where prestabilised).
        first_rows = c[:nu]
        internal = np.full(len(problems), np.inf)
        first = np.full((len(problems), nu), np.nan)
        for _ in range(ROUNDS):
            for start in range(0, len(problems), steps):
                model = daqp.Model()
                q0 = problems[start][0]
                lo0, hi0 = bounds[start]
                model.setup(h2, q0, a, hi0, lo0)
                for k in range(start, min(start + steps, len(problems))):
                    lo, hi = bounds[k]
                    model.update(f=problems[k][0], bupper=hi, blower=lo)
                    x, _, flag, info = model.solve()
                    internal[k] = min(internal[k], info["solve_time"] * 1e6)
                    first[k] = first_rows @ x + problems[k][3] if flag >= 1 else np.nan
        lines = [" ".join(f"{v:e}" for v in [t, *u]) for t, u in zip(internal, first)]
        (out / f"daqp_internal_{case}.txt").write_text("\n".join(lines) + "\n")
        print(f"DAQP, {case}: {len(problems)} QPs", file=sys.stderr)


if __name__ == "__main__":
    main()
