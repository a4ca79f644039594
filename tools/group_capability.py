#!/usr/bin/env python3
"""Static capability of a vessel's azimuth thrusters after each redundancy group's loss.

Usage: tools/group_capability.py [VESSEL.toml] [--lcg M]

For each heading of the force (0 = surge, 90 = sway) and each group, the largest pure force (zero
yaw moment) the thrusters left can give, each within its rating at any azimuth. Bisection on the
force; feasibility by alternating projections between the affine set {B f = τ} and the product of
the thrust discs (both convex, so the projections meet when the intersection is not empty). A
check independent of the controller's allocation; it ignores thrust-rate and azimuth-rate limits
and the load's own yaw moment. Python 3.11 standard library only.
"""

import argparse
import math
import tomllib


def inv3(m):
    (a, b, c), (d, e, f), (g, h, i) = m
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return [
        [(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det],
        [(f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det],
        [(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det],
    ]


def feasible(thr, tau, iterations=4000, tol_n=1.0):
    """Whether the thrusters thr [(x, y, max)] (about the CoG) can give tau = (X, Y, N)."""
    cols = []
    for x, y, _ in thr:
        cols += [(1.0, 0.0, -y), (0.0, 1.0, x)]
    n = len(cols)
    a = [[c[r] for c in cols] for r in range(3)]
    aat_inv = inv3([[sum(a[r][j] * a[s][j] for j in range(n)) for s in range(3)] for r in range(3)])
    f = [0.0] * n
    for _ in range(iterations):
        res = [sum(a[q][j] * f[j] for j in range(n)) - tau[q] for q in range(3)]
        lam = [sum(aat_inv[q][s] * res[s] for s in range(3)) for q in range(3)]
        f = [f[j] - sum(a[q][j] * lam[q] for q in range(3)) for j in range(n)]
        g = f[:]
        for i, (_, _, tmax) in enumerate(thr):
            r = math.hypot(g[2 * i], g[2 * i + 1])
            if r > tmax:
                g[2 * i] *= tmax / r
                g[2 * i + 1] *= tmax / r
        if max(abs(g[j] - f[j]) for j in range(n)) < tol_n:
            return True
        f = g
    return False


def capability(thr, heading_deg):
    lo, hi = 0.0, sum(t[2] for t in thr)
    th = math.radians(heading_deg)
    for _ in range(22):
        mid = 0.5 * (lo + hi)
        if feasible(thr, (mid * math.cos(th), mid * math.sin(th), 0.0)):
            lo = mid
        else:
            hi = mid
    return lo


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("vessel", nargs="?", default="vessels/tu-barge.toml")
    p.add_argument("--lcg", type=float, default=86.422, help="CoG from the stern (m)")
    a = p.parse_args()
    with open(a.vessel, "rb") as f:
        v = tomllib.load(f)
    thr = [(t["x_from_stern_m"] - a.lcg, t["y_m"], t["max_thrust_n"]) for t in v["thruster"]]
    cases = [("intact", [])] + [(g["name"], [k - 1 for k in g["thrusters"]]) for g in v["group"]]
    print("| force heading | " + " | ".join(
        ("intact" if n == "intact" else f"group {n} lost") for n, _ in cases) + " |")
    print("|---" * (len(cases) + 1) + "|")
    for hd in (0, 30, 60, 90):
        row = []
        for _, lost in cases:
            left = [t for k, t in enumerate(thr) if k not in lost]
            row.append(f"{capability(left, hd) / 1e6:.2f} MN")
        print(f"| {hd}° | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
