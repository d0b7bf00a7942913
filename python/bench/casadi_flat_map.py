"""The XYnR flat map in CasADi, code-generated to C and compiled, for `xynr bench --casadi DIR`.

Not part of CI: it needs `pip install casadi` and a C compiler. For each n it builds the flat map
the way a symbolic tool does, by differentiating expressions in time (the total derivative
D f = (df/dc) c' over the CP_n jet c, CasADi's `jtimes`), with the LRAP recursion of
docs/ALGORITHM.md ("Flat map"; Eq. 20: A_i = A_n + sum_{j>i} (lambda_ij - l_j) e_j'',
zeta_i = sigma_i |A_i|, e_i = A_i / zeta_i), lets CasADi eliminate common subexpressions, emits
C with `Function.generate` and compiles it with `cc -O3 -shared -fPIC` (gcc -O3 was the setting
of the reference figures in docs/math.md) into DIR/libcasadi_flat_map_nN.so.

The CasADi function `flat_map_nN` has xynr's inputs and a subset of its outputs, so the
comparison favours CasADi:

    inputs:  p = [l_1..l_n, lambda (row-major n x n), g0], sigma (n), cx, cy (2n+3 each)
    outputs: q (n+2), qd (n+2), a = (xdd0, ydd0 + g0), thdd (n), lrap (n)

(xynr's flat map also returns zeta_n^(0..2n) and xi_n^(0..2n)).

    python3 python/bench/casadi_flat_map.py --out target/casadi --n 1 2 3 4 5 6
    cargo run --release -p runtime -- bench --casadi target/casadi
"""

from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys
import time

import casadi as ca


def flat_map(n: int) -> ca.Function:
    """CasADi's flat map for n passive links (see the module docstring for its inputs and outputs)."""
    k1 = 2 * n + 3
    p = ca.SX.sym("p", n + n * n + 1)
    sigma = ca.SX.sym("sigma", n)
    cx = ca.SX.sym("cx", k1)
    cy = ca.SX.sym("cy", k1)
    l = [p[i] for i in range(n)]
    lam = [[p[n + i * n + j] for j in range(n)] for i in range(n)]
    g0 = p[n + n * n]
    c = ca.vertcat(cx, cy)
    # c' : each derivative's derivative is the next one; the top order's is not needed (no
    # output reaches it: the base acceleration is the highest, order 2n+2)
    zero = ca.SX.zeros(1)
    dc = ca.vertcat(cx[1:], zero, cy[1:], zero)

    def d(f):
        """The total time derivative of f."""
        return ca.jtimes(f, c, dc)

    an = ca.vertcat(cx[2], cy[2] + g0)
    e = [None] * n
    zeta = [None] * n
    ai = an
    for i in range(n - 1, -1, -1):
        z = sigma[i] * ca.sqrt(ca.dot(ai, ai))
        zeta[i] = z
        e[i] = ai / z
        if i == 0:
            break
        ai = an
        for j in range(i, n):
            ai = ai + (lam[i - 1][j] - l[j]) * d(d(e[j]))
    x0 = cx[0] - sum(l[i] * e[i][0] for i in range(n))
    y0 = cy[0] - sum(l[i] * e[i][1] for i in range(n))
    dx0, dy0 = d(x0), d(y0)
    theta = [ca.atan2(e[i][1], e[i][0]) for i in range(n)]
    de = [d(e[i]) for i in range(n)]
    dtheta = [e[i][0] * de[i][1] - e[i][1] * de[i][0] for i in range(n)]
    dde = [d(de[i]) for i in range(n)]
    ddtheta = [e[i][0] * dde[i][1] - e[i][1] * dde[i][0] for i in range(n)]
    q = ca.vertcat(x0, y0, *theta)
    qd = ca.vertcat(dx0, dy0, *dtheta)
    a = ca.vertcat(d(dx0), d(dy0) + g0)
    return ca.Function(
        f"flat_map_n{n}",
        [p, sigma, cx, cy],
        [q, qd, a, ca.vertcat(*ddtheta), ca.vertcat(*zeta)],
        ["p", "sigma", "cx", "cy"],
        ["q", "qd", "a", "thdd", "lrap"],
        {"cse": True},
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=pathlib.Path, help="directory for the .c and .so files")
    ap.add_argument("--n", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6])
    ap.add_argument("--cc", default="cc")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for n in args.n:
        t = time.perf_counter()
        f = flat_map(n)
        name = f"flat_map_n{n}"
        src = args.out / f"casadi_{name}.c"
        f.generate(str(src.name), {"with_header": False})
        pathlib.Path(src.name).replace(src)
        lib = args.out / f"libcasadi_{name}.so"
        subprocess.run([args.cc, "-O3", "-shared", "-fPIC", "-o", str(lib), str(src), "-lm"], check=True)
        print(f"casadi n = {n}: {f.n_instructions()} instructions, {time.perf_counter() - t:.1f} s -> {lib}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
