"""Solve the radiation and diffraction problems of the T-U barge for a chunk of frequencies.

Run by generate.py, one fresh process per chunk (Capytaine's memory grows with every frequency
solved on mirrored meshes, so each chunk starts clean).  Writes one .npz with, per frequency:
added mass and damping (6x6, about the body origin), Froude-Krylov and diffraction forces per
heading, Kochin functions of every radiation and diffraction problem (for the far-field drift),
and the free-surface elevation at a few points inside the stern slot (to locate its resonances).

All complex quantities are stored in Capytaine's convention (time factor exp(-i omega t));
generate.py converts to WAMIT's exp(+i omega t) when writing the files.

Usage: solve_chunk.py --omegas W1,W2,... --panel 2.7 --out chunk.npz [--infinite]
  --infinite: one radiation-only run at omega = infinity WITHOUT the lid (A_inf).
"""

import argparse
import sys
import time

import numpy as np

import tu_hull

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
#: Headings [deg]: direction of propagation relative to body x (WAMIT/Capytaine), 0..345 step 15.
HEADINGS_DEG = np.arange(0.0, 360.0, 15.0)
#: Number of Kochin-function angles on [0, 2 pi) (uniform, periodic; includes every heading).
N_THETA = 720
#: Points (x_s from stern [m], y [m]) on the free surface inside the stern slot where the
#: elevation is recorded: slot centre, and off-centre points for the antisymmetric modes.
SLOT_POINTS_XS_Y = [(15.0, 0.0), (15.0, 12.0), (25.0, 0.0), (5.0, 12.0)]


#: Number of seeded Prony decompositions averaged for A_inf (see main, --infinite).
N_PRONY_SEEDS = 8


def _a_inf(solver, body, common):
    import capytaine as cpt
    pbs = [cpt.RadiationProblem(body=body, radiating_dof=d, omega=np.inf, **common) for d in DOFS]
    res = solver.solve_all(pbs, keep_details=False, progress_bar=False)
    a = np.full((6, 6), np.nan)
    for r in res:
        if getattr(r, "exception", None) is not None:
            raise RuntimeError(f"A_inf problem failed: {r.exception}")
        j = DOFS.index(r.radiating_dof)
        for i, d in enumerate(DOFS):
            a[i, j] = r.added_mass[d]
    return a


def make_body(panel_m, with_lid):
    import capytaine as cpt
    hull, lid = tu_hull.capytaine_meshes(panel_m)
    return cpt.FloatingBody(
        mesh=hull,
        lid_mesh=lid if with_lid else None,
        dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
        name="tu_barge",
    )


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--omegas", default="")
    ap.add_argument("--panel", type=float, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--infinite", action="store_true")
    args = ap.parse_args(argv)

    import capytaine as cpt
    from capytaine.post_pro.kochin import compute_kochin

    t0 = time.time()
    common = dict(water_depth=tu_hull.WATER_DEPTH_M, rho=tu_hull.RHO_KG_M3, g=tu_hull.G_MPS2)
    if args.infinite:
        # A_inf: no lid (the lid is only there to remove irregular frequencies; at infinite
        # frequency the interior problem has none).  The Fortran Prony decomposition does not
        # support infinite frequency; the default (Python) one uses the asymptotic form for large
        # kh, but Capytaine 3.0.0 randomises its fitting interval (unseeded RNG in
        # capytaine.tools.prony_decomposition), which moves A_inf by up to ~1.5 % (heave) from
        # run to run.  So: N_PRONY_SEEDS seeded decompositions, A_inf = their mean (deterministic),
        # spread recorded.  Also the infinite-depth A_inf for comparison (bottom effect).
        import capytaine.tools.prony_decomposition as prony
        body = make_body(args.panel, with_lid=False)
        samples = []
        for seed in range(N_PRONY_SEEDS):
            prony.RNG = np.random.default_rng(seed)
            solver = cpt.BEMSolver(green_function=cpt.Delhommeau())
            samples.append(_a_inf(solver, body, common))
        deep = dict(common, water_depth=np.inf)
        a_deep = _a_inf(cpt.BEMSolver(green_function=cpt.Delhommeau()), body, deep)
        samples = np.array(samples)
        a = samples.mean(axis=0)
        if not np.all(np.isfinite(samples)) or not np.all(np.isfinite(a_deep)):
            raise RuntimeError("A_inf solve failed (non-finite added mass)")
        np.savez(args.out, a_inf=a, a_inf_samples=samples, a_inf_deep=a_deep, panel_m=args.panel,
                 nb_faces=body.mesh.nb_faces, seconds=time.time() - t0)
        print(f"A_inf done in {time.time() - t0:.1f} s", flush=True)
        return 0

    omegas = np.array([float(w) for w in args.omegas.split(",") if w])
    body = make_body(args.panel, with_lid=True)
    # Finite-depth Green function with the Fortran Prony decomposition: the default (Python)
    # decomposition fails at kh < 0.1 (omega = 0.05 rad/s here).
    solver = cpt.BEMSolver(green_function=cpt.Delhommeau(finite_depth_prony_decomposition_method="fortran"))
    theta = 2 * np.pi * np.arange(N_THETA) / N_THETA
    nb = len(HEADINGS_DEG)
    nw = len(omegas)
    out = dict(
        omega=omegas, wavenumber=np.zeros(nw), added_mass=np.zeros((nw, 6, 6)),
        damping=np.zeros((nw, 6, 6)), fk=np.zeros((nw, nb, 6), complex),
        diff=np.zeros((nw, nb, 6), complex), kochin_rad=np.zeros((nw, 6, N_THETA), complex),
        kochin_diff=np.zeros((nw, nb, N_THETA), complex),
        slot_eta_rad=np.zeros((nw, 6, len(SLOT_POINTS_XS_Y)), complex),
        slot_eta_diff=np.zeros((nw, nb, len(SLOT_POINTS_XS_Y)), complex),
        slot_eta_inc=np.zeros((nw, nb, len(SLOT_POINTS_XS_Y)), complex),
    )
    slot_pts = np.array([(xs - tu_hull.ORIGIN_FROM_STERN_M, y) for xs, y in SLOT_POINTS_XS_Y])
    from capytaine.bem.airy_waves import airy_waves_free_surface_elevation, froude_krylov_force
    for iw, w in enumerate(omegas):
        tw = time.time()
        rad = [cpt.RadiationProblem(body=body, radiating_dof=d, omega=w, **common) for d in DOFS]
        dif = [cpt.DiffractionProblem(body=body, wave_direction=np.radians(b), omega=w, **common)
               for b in HEADINGS_DEG]
        res = solver.solve_all(rad + dif, keep_details=True, progress_bar=False)
        for p, r in zip(rad + dif, res):
            # solve_all returns FailedLinearPotentialFlowResult (NaN forces) instead of raising
            bad = getattr(r, "exception", None)
            if bad is not None or not np.all(np.isfinite(list(r.forces.values()))):
                raise RuntimeError(f"BEM problem failed at omega={w} rad/s ({p}): {bad}")
        out["wavenumber"][iw] = res[0].wavenumber
        for r in res[:6]:
            j = DOFS.index(r.radiating_dof)
            for i, d in enumerate(DOFS):
                out["added_mass"][iw, i, j] = r.added_mass[d]
                out["damping"][iw, i, j] = r.radiation_damping[d]
            out["kochin_rad"][iw, j] = compute_kochin(r, theta)
            out["slot_eta_rad"][iw, j] = solver.compute_free_surface_elevation(slot_pts, r)
        for ib, (p, r) in enumerate(zip(dif, res[6:])):
            fk = froude_krylov_force(p)
            for i, d in enumerate(DOFS):
                out["diff"][iw, ib, i] = r.forces[d]
                out["fk"][iw, ib, i] = fk[d]
            out["kochin_diff"][iw, ib] = compute_kochin(r, theta)
            out["slot_eta_diff"][iw, ib] = solver.compute_free_surface_elevation(slot_pts, r)
            out["slot_eta_inc"][iw, ib] = airy_waves_free_surface_elevation(slot_pts, p)
        print(f"omega={w:.4f} rad/s solved in {time.time() - tw:.1f} s", flush=True)
        del res, rad, dif
    np.savez(args.out, theta=theta, headings_deg=HEADINGS_DEG, panel_m=args.panel,
             nb_faces=body.mesh.nb_faces, nb_lid_faces=body.lid_mesh.nb_faces,
             seconds=time.time() - t0, slot_points_xs_y=np.array(SLOT_POINTS_XS_Y), **out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
