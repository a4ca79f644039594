#!/usr/bin/env python3
"""Cross-check of the far-field drift of generate.py against Capytaine's own implementation
(capytaine.post_pro.mean_drift_force.far_field_mean_drift_force, an independent code).

Usage: check_capytaine_drift.py [--work tools/hydro/work] [--condition standby] [--out FILE]
Prints, per frequency, kh and max |ours - Capytaine| / max |ours| over the headings for Fx, Fy, Mz.
In deep water (large kh) the two must agree (exactly for Mz and for the momentum form of Fx, Fy,
which is the form Capytaine uses; generate.py writes Maruo's form for Fx, Fy).  In finite depth they differ: generate.py's Kochin
normalisation is verified against the BEM damping and the optical theorem down to kh = 0.12
(checks.txt), see the report for the factor observed.
"""

import argparse
import os
import sys

import numpy as np
import xarray as xr

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import generate as g  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", default=os.path.join(HERE, "work"))
    ap.add_argument("--panel", type=float, default=2.7)
    ap.add_argument("--condition", default="standby")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    from capytaine.post_pro.mean_drift_force import far_field_mean_drift_force

    res = g.load_results(args.work, args.panel)
    lc = g.LOADING[args.condition]
    mm, _ = g.mass_matrix(lc)
    cc = g.hydrostatic_stiffness(lc)
    xi = g.raos(res, mm, cc)
    ours, ours_mom = g.drift_far_field(res, xi)
    th = res["theta"]
    dth = th[1] - th[0]
    # periodic extension so that every heading is strictly inside the theta range
    th_ext = np.concatenate([[th[0] - dth], th, [2 * np.pi]])

    def ext(a):
        return np.concatenate([a[..., -1:], a, a[..., :1]], axis=-1)

    beta = np.radians(res["headings_deg"])
    dofs = g.DOFS
    ds = xr.Dataset(
        {
            "kochin_diffraction": (("omega", "wave_direction", "theta"), ext(res["kochin_diff"])),
            "kochin_radiation": (("omega", "radiating_dof", "theta"), ext(res["kochin_rad"])),
            "wavenumber": (("omega",), res["wavenumber"]),
        },
        coords={"omega": res["omega"], "wave_direction": beta, "radiating_dof": dofs,
                "theta": th_ext, "water_depth": g.H, "rho": g.RHO, "g": g.G},
    )
    x = xr.DataArray(xi, dims=("omega", "wave_direction", "radiating_dof"),
                     coords={"omega": res["omega"], "wave_direction": beta, "radiating_dof": dofs})
    cap = far_field_mean_drift_force(x, ds)
    lines = [f"far-field drift, {args.condition}: generate.py vs capytaine far_field_mean_drift_force"
             " (max over headings of |ours - capytaine| / max|ours|; ratio = ours/capytaine at the"
             " heading of max|ours|)"]
    for iw, w in enumerate(res["omega"]):
        k = res["wavenumber"][iw]
        row = [f"w={w:.3f} kh={k * g.H:6.2f} tanh(kh)={np.tanh(k * g.H):.3f}"]
        for c, name in enumerate(("drift_force_surge", "drift_force_sway", "drift_force_yaw")):
            cv = np.real(np.array([cap[name].values[iw, ib, ib] for ib in range(len(beta))]))
            ov = ours[iw, :, c]
            scale = np.abs(ov).max()
            if scale == 0:
                continue
            ib = int(np.argmax(np.abs(ov)))
            row.append(f"{name.split('_')[-1]}: diff {np.abs(ov - cv).max() / scale:.3f} "
                       f"ratio {ov[ib] / cv[ib]:.3f}")
            if c < 2:  # the same with our full momentum form (Capytaine's form for Fx, Fy)
                om_ = ours_mom[iw, :, c]
                row.append(f"(momentum form: diff {np.abs(om_ - cv).max() / scale:.3f})")
        lines.append("  ".join(row))
    txt = "\n".join(lines)
    print(txt)
    if args.out:
        with open(args.out, "w") as f:
            f.write(txt + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
