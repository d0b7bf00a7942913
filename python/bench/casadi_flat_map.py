"""The XYnR flat map in CasADi, code-generated to C and compiled, for `xynr bench --casadi DIR`.

Not part of CI: it needs `pip install casadi` and a C compiler. For each n it builds the flat map
with the LRAP recursion of docs/ALGORITHM.md ("Flat map"; Eq. 20: A_i = A_n + sum_{j>i}
(lambda_ij - l_j) e_j'', zeta_i = sigma_i |A_i|, e_i = A_i / zeta_i), lets CasADi eliminate common
subexpressions, emits C with `Function.generate` and compiles it with `cc -O3 -shared -fPIC`
(gcc -O3 was the setting of the reference figures in docs/math.md), in one of four
formulations:

    jtimes   (DIR/libcasadi_flat_map_nN.so) the way a symbolic tool differentiates: the total
             time derivative D f = (df/dc) c' over the CP_n jet c (CasADi's forward-mode
             `jtimes`), applied twice per link and nested through the recursion, with CasADi's
             `cse` after each application. Each nesting multiplies the expression by about 4:
             45,870 instructions at n = 5, 187,921 at n = 6 (built in 4 min; gcc -O3 then needs
             far longer than the n = 5's 1.5 min).
    leibniz  (DIR/libcasadi_leibniz_flat_map_nN.so) the derivatives of r = |A| and e = A / r
             written out by hand as Leibniz recurrences (from r^2 = A.A and e r = A), the
             Taylor-mode arithmetic xynr's own generator does: polynomial in n (3,256
             instructions at n = 6), and the harder opponent.
    folded   (DIR/libcasadi_folded_flat_map_nN.so) jtimes as above, but with one robot's
             l, lambda and g0 written as numbers, as a CasADi user with one robot writes them, so
             that CasADi folds them into the code. The numbers are read from
             ROBOTS/bench-nN.toml (`--robots`, default codegen/robots: the robot `xynr bench`
             times for that n, in the format of `codegen --bake`; a runtime test keeps the files
             equal to the bench's robots). The function has no p input.
    folded_leibniz (DIR/libcasadi_folded_leibniz_flat_map_nN.so) leibniz with the same numbers
             folded in: the Taylor-mode recurrences and the robot's constants, the strongest
             CasADi build of the four.

The CasADi function `flat_map_nN` has xynr's inputs and a subset of its outputs, so the
comparison favours CasADi:

    inputs:  p = [l_1..l_n, lambda (row-major n x n), g0] (not for the folded ones), sigma (n),
             cx, cy (2n+3 each)
    outputs: q (n+2), qd (n+2), a = (xdd0, ydd0 + g0), thdd (n), lrap (n)

(xynr's flat map also returns zeta_n^(0..2n) and xi_n^(0..2n)). `xynr bench` checks each
against xynr's map on every benchmark jet before timing them.

    python3 python/bench/casadi_flat_map.py --out target/casadi --n 1 2 3 4 5 6 --formulation leibniz
    python3 python/bench/casadi_flat_map.py --out target/casadi --n 2 3 4 5 --formulation folded folded_leibniz
    cargo run --release -p runtime -- bench --casadi target/casadi
"""

from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys
import time
import tomllib
from math import comb

import casadi as ca

FORMULATIONS = {
    "jtimes": "casadi_flat_map",
    "leibniz": "casadi_leibniz_flat_map",
    "folded": "casadi_folded_flat_map",
    "folded_leibniz": "casadi_folded_leibniz_flat_map",
}

#: codegen/robots of this checkout: the bench's robots, one file per n
ROBOTS = pathlib.Path(__file__).resolve().parents[2] / "codegen" / "robots"


def robot_numbers(path: pathlib.Path, n: int):
    """l (n), lambda (n x n) and g0 from a `codegen --bake` file, checked for n links."""
    if not path.is_file():
        raise SystemExit(f"{path} not found: the folded formulations need the robot's numbers (--robots DIR with bench-n{n}.toml)")
    with path.open("rb") as f:
        r = tomllib.load(f)
    l, lam, g0 = r.get("l"), r.get("lambda"), r.get("g0")
    if not (isinstance(l, list) and len(l) == n):
        raise SystemExit(f"{path}: l must hold {n} numbers")
    if not (isinstance(lam, list) and len(lam) == n and all(isinstance(row, list) and len(row) == n for row in lam)):
        raise SystemExit(f"{path}: lambda must be an {n} x {n} table")
    if not isinstance(g0, (int, float)):
        raise SystemExit(f"{path}: g0 must be a number")
    return [float(v) for v in l], [[float(v) for v in row] for row in lam], float(g0)


def symbols(n: int, numbers=None):
    """The inputs (see the module docstring) and the parameters: read from p, or with
    `numbers` = (l, lambda, g0) those numbers themselves and no p (None)."""
    k1 = 2 * n + 3
    sigma = ca.SX.sym("sigma", n)
    cx = ca.SX.sym("cx", k1)
    cy = ca.SX.sym("cy", k1)
    if numbers is not None:
        l, lam, g0 = numbers
        return None, sigma, cx, cy, l, lam, g0
    p = ca.SX.sym("p", n + n * n + 1)
    l = [p[i] for i in range(n)]
    lam = [[p[n + i * n + j] for j in range(n)] for i in range(n)]
    g0 = p[n + n * n]
    return p, sigma, cx, cy, l, lam, g0


def function(n: int, inputs, e0, e1, e2, zeta) -> ca.Function:
    """The CasADi Function from e_i and its first two time derivatives (2-vectors) and zeta_i."""
    p, sigma, cx, cy, l, lam, g0 = inputs
    x0 = cx[0] - sum(l[i] * e0[i][0] for i in range(n))
    y0 = cy[0] - sum(l[i] * e0[i][1] for i in range(n))
    dx0 = cx[1] - sum(l[i] * e1[i][0] for i in range(n))
    dy0 = cy[1] - sum(l[i] * e1[i][1] for i in range(n))
    ddx0 = cx[2] - sum(l[i] * e2[i][0] for i in range(n))
    ddy0 = cy[2] - sum(l[i] * e2[i][1] for i in range(n))
    theta = [ca.atan2(e0[i][1], e0[i][0]) for i in range(n)]
    dtheta = [e0[i][0] * e1[i][1] - e0[i][1] * e1[i][0] for i in range(n)]
    ddtheta = [e0[i][0] * e2[i][1] - e0[i][1] * e2[i][0] for i in range(n)]
    args, names = ([sigma, cx, cy], ["sigma", "cx", "cy"]) if p is None else ([p, sigma, cx, cy], ["p", "sigma", "cx", "cy"])
    return ca.Function(
        f"flat_map_n{n}",
        args,
        [
            ca.vertcat(x0, y0, *theta),
            ca.vertcat(dx0, dy0, *dtheta),
            ca.vertcat(ddx0, ddy0 + g0),
            ca.vertcat(*ddtheta),
            ca.vertcat(*zeta),
        ],
        names,
        ["q", "qd", "a", "thdd", "lrap"],
        {"cse": True},
    )


def flat_map_jtimes(n: int, numbers=None) -> ca.Function:
    """Time derivatives by nested forward-mode differentiation along the jet; with `numbers` =
    (l, lambda, g0) those are constants CasADi folds (the folded formulation)."""
    inputs = symbols(n, numbers)
    p, sigma, cx, cy, l, lam, g0 = inputs
    c = ca.vertcat(cx, cy)
    # c' : each derivative's derivative is the next one; the top order's is not needed (no
    # output reaches it: the base acceleration is the highest, order 2n+2)
    zero = ca.SX.zeros(1)
    dc = ca.vertcat(cx[1:], zero, cy[1:], zero)

    def d(f):
        """The total time derivative of f, its common subexpressions merged at once."""
        return ca.cse(ca.jtimes(f, c, dc))

    an = ca.vertcat(cx[2], cy[2] + g0)
    e0, e1, e2, zeta = [None] * n, [None] * n, [None] * n, [None] * n
    ai = an
    for i in range(n - 1, -1, -1):
        zeta[i] = sigma[i] * ca.sqrt(ca.dot(ai, ai))
        e0[i] = ai / zeta[i]
        e1[i] = d(e0[i])
        e2[i] = d(e1[i])
        if i == 0:
            break
        ai = an
        for j in range(i, n):
            ai = ai + (lam[i - 1][j] - l[j]) * e2[j]
        ai = ca.cse(ai)
    return function(n, inputs, e0, e1, e2, zeta)


def normalise(a):
    """r = |A| and the derivatives 0..K of e = A / r from A's (a[k] = A^(k)), by the Leibniz
    rule: (r^2)^(k) = sum_j C(k,j) A^(j).A^(k-j) = sum_j C(k,j) r^(j) r^(k-j) gives r^(k), and
    A^(k) = sum_j C(k,j) e^(j) r^(k-j) gives e^(k)."""
    big_k = len(a) - 1
    s = [sum(comb(k, j) * ca.dot(a[j], a[k - j]) for j in range(k + 1)) for k in range(big_k + 1)]
    r = [ca.sqrt(s[0])]
    for k in range(1, big_k + 1):
        r.append((s[k] - sum(comb(k, j) * r[j] * r[k - j] for j in range(1, k))) / (2 * r[0]))
    e = []
    for k in range(big_k + 1):
        e.append((a[k] - sum((comb(k, j) * r[k - j]) * e[j] for j in range(k))) / r[0])
    return r[0], e


def flat_map_leibniz(n: int, numbers=None) -> ca.Function:
    """Time derivatives by the Leibniz recurrences of |A| and A / |A| (Taylor-mode by hand); with
    `numbers` = (l, lambda, g0) those are constants CasADi folds (folded_leibniz)."""
    inputs = symbols(n, numbers)
    p, sigma, cx, cy, l, lam, g0 = inputs
    # A_n^(k) = CP_n^(k+2) + (0, g0) at k = 0, for k = 0..2n
    an = [ca.vertcat(cx[k + 2], cy[k + 2] + (g0 if k == 0 else 0)) for k in range(2 * n + 1)]
    e = [None] * n
    zeta = [None] * n
    a = an
    for i in range(n - 1, -1, -1):
        # the orders of e_i that A_{i-1} needs (the outputs need 0..2)
        r, ei = normalise(a[: 2 * i + 3])
        zeta[i] = sigma[i] * r
        e[i] = [sigma[i] * v for v in ei]
        if i == 0:
            break
        a = [an[k] + sum((lam[i - 1][j] - l[j]) * e[j][k + 2] for j in range(i, n)) for k in range(2 * i + 1)]
    return function(n, inputs, [v[0] for v in e], [v[1] for v in e], [v[2] for v in e], zeta)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=pathlib.Path, help="directory for the .c and .so files")
    ap.add_argument("--n", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6])
    ap.add_argument(
        "--formulation", choices=sorted(FORMULATIONS), nargs="+", default=["jtimes", "leibniz"],
        help="how the map is formed (jtimes and leibniz by default; the folded ones read --robots' files)",
    )
    ap.add_argument(
        "--robots", type=pathlib.Path, default=ROBOTS,
        help="folded: the directory of bench-nN.toml (l, lambda, g0; default %(default)s)",
    )
    ap.add_argument("--cc", default="cc")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    build = {
        "jtimes": flat_map_jtimes,
        "leibniz": flat_map_leibniz,
        "folded": lambda n: flat_map_jtimes(n, robot_numbers(args.robots / f"bench-n{n}.toml", n)),
        "folded_leibniz": lambda n: flat_map_leibniz(n, robot_numbers(args.robots / f"bench-n{n}.toml", n)),
    }
    for form in args.formulation:
        for n in args.n:
            t = time.perf_counter()
            f = build[form](n)
            stem = f"{FORMULATIONS[form]}_n{n}"
            src = args.out / f"{stem}.c"
            f.generate(src.name, {"with_header": False})
            pathlib.Path(src.name).replace(src)
            built = time.perf_counter() - t
            # compiled under a temporary name: a failed or interrupted compile keeps the old library
            lib = args.out / f"lib{stem}.so"
            tmp = args.out / f".lib{stem}.so.tmp"
            subprocess.run([args.cc, "-O3", "-shared", "-fPIC", "-o", str(tmp), str(src), "-lm"], check=True)
            tmp.replace(lib)
            print(
                f"casadi {form} n = {n}: {f.n_instructions()} instructions, built in {built:.1f} s, "
                f"compiled in {time.perf_counter() - t - built:.1f} s -> {lib}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
