#!/usr/bin/env python3
"""Mesh-convergence check: re-solve a few frequencies with finer panels and compare.

Usage: check_convergence.py [--panel-fine 2.0] [--omegas 0.5,0.75,1.05,1.5]
                            [--work tools/hydro/work] [--work-fine tools/hydro/work_fine]
The coarse results (default 2.7 m panels) must already be in --work (run generate.py first).
Prints, per frequency, the relative differences of the diagonal A, B, of |X| at
beta = 0, 90, 180 deg and of the standby mean drift (Fx at 180, Fy at 90, Mz at 135 deg).
"""

import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import generate as g  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--panel", type=float, default=2.7)
    ap.add_argument("--panel-fine", type=float, default=2.0)
    ap.add_argument("--omegas", default="0.5,0.75,1.05,1.5")
    ap.add_argument("--work", default=os.path.join(HERE, "work"))
    ap.add_argument("--work-fine", default=os.path.join(HERE, "work_fine"))
    ap.add_argument("--out", default=None, help="also write the table to this file")
    args = ap.parse_args(argv)
    om = [round(float(x), 4) for x in args.omegas.split(",")]
    g.run_chunks(om, args.work_fine, args.panel_fine, chunk=1, threads=1)
    rc = g.load_results(args.work, args.panel)
    rf = g.load_results(args.work_fine, args.panel_fine)
    lc = g.LOADING["standby"]
    mm, _ = g.mass_matrix(lc)
    cc = g.hydrostatic_stiffness(lc)
    dc, _ = g.drift_far_field(rc, g.raos(rc, mm, cc))
    df, _ = g.drift_far_field(rf, g.raos(rf, mm, cc))
    hd = list(rc["headings_deg"])
    lines = [f"panel {args.panel} m ({rc['nb_faces']} hull panels) vs {args.panel_fine} m "
             f"({rf['nb_faces']} hull panels): relative difference coarse/fine - 1"]

    def rel(a, b):
        return a / b - 1.0 if abs(b) > 0 else float("nan")

    ai_c, ai_f = np.diag(rc["a_inf"]), np.diag(rf["a_inf"])
    lines.append("A_inf diag: " + " ".join(f"{rel(a, b):+.3f}" for a, b in zip(ai_c, ai_f)))
    for w in om:
        ic = int(np.argmin(np.abs(rc["omega"] - w)))
        jf = int(np.argmin(np.abs(rf["omega"] - w)))
        if abs(rc["omega"][ic] - w) > 1e-6:
            lines.append(f"w={w}: not in the coarse results")
            continue
        da = [rel(rc["added_mass"][ic, j, j], rf["added_mass"][jf, j, j]) for j in range(6)]
        db = [rel(rc["damping"][ic, j, j], rf["damping"][jf, j, j]) for j in range(6)]
        xc = np.abs(rc["fk"][ic] + rc["diff"][ic])
        xf = np.abs(rf["fk"][jf] + rf["diff"][jf])
        dx = []
        for b, j in ((0.0, 0), (0.0, 2), (90.0, 1), (90.0, 3), (180.0, 4)):
            ib = hd.index(b)
            dx.append(f"X{j + 1}@{b:.0f}:{rel(xc[ib, j], xf[ib, j]):+.3f}")
        dd = []
        for b, c, lab in ((180.0, 0, "Fx@180"), (90.0, 1, "Fy@90"), (135.0, 2, "Mz@135")):
            ib = hd.index(b)
            dd.append(f"{lab}:{rel(dc[ic, ib, c], df[jf, ib, c]):+.3f}")
        lines.append(f"w={w:.3f} A: " + " ".join(f"{v:+.3f}" for v in da)
                     + " | B: " + " ".join(f"{v:+.3f}" for v in db))
        lines.append("          " + " ".join(dx) + " | drift " + " ".join(dd))
    txt = "\n".join(lines)
    print(txt)
    if args.out:
        with open(args.out, "w") as f:
            f.write(txt + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
