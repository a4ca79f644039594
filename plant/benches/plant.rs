//! Plant benchmarks (criterion, release):
//!
//! - `plant_step/full_h0.05`: one step of the full plant at h = 0.05 s (6 DOF, every fitted
//!   radiation block, first- and second-order waves with 120 components, wind, current,
//!   thrusters). Real-time factor = 0.05 s / (time per step).
//! - `plant_step/tu_barge_h0.05`: the plant as the harness assembles it (`hil-harness/src/dp.rs`,
//!   `plant_config`): the shipped T-U barge database, standby loading, radiation fitted to
//!   1.5 rad/s, 200 JONSWAP components up to 1.85 rad/s with slow drift, 15 m/s wind and 1 m/s
//!   current at 135°, six thrusters.
//! - `plant_step/full_h0.05_qtf_{newman_form,synthetic}`: the full plant with a full QTF in
//!   the tanker's database instead of Newman's approximation: of Newman's form `½(D_j + D_k)`
//!   (rank ≤ 2 per DOF), and the complex non-separable QTF of `tests/qtf.rs` (ranks printed);
//!   ratio against `plant_step/full_h0.05` of the same run.
//! - `..._exact_stages`: the same plants with [`plant::sim::WaveStages::Exact`] (wave loads
//!   evaluated at all three RK4 stage times instead of extrapolated), in the same run.
//! - `plant_step/tu_barge_h0.05_gusts`: the T-U barge plant with NPD wind gusts (100
//!   components, [`plant::env::wind`]), in the same run: its ratio to `tu_barge_h0.05` is the cost
//!   of the gusts.
//! - `radiation/{state_space,convolution}/h{0.05,0.001}`: the radiation force for one step, by
//!   the state-space model (one RK4 step of its states, four evaluations) and by the
//!   convolution reference (100 s memory), on the same couplings. Speed-up = ratio of times.
//!
//! Run: `cargo bench -p plant --bench plant`.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use plant::env::waves::SeaState;
use plant::hydro::radiation::{FitOptions, KernelData, RadiationConvolution, fit_all};
use plant::hydro::wamit::{self, ImportOptions};
use plant::loads::ThrusterSpec;
use plant::{Actuation, FlowConfig, Plant, PlantConfig, Waves};
use std::hint::black_box;
use std::path::Path;

fn tanker() -> plant::HydroDatabase {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tanker/tanker");
    wamit::import(&p, &ImportOptions::default()).unwrap()
}

fn bench_plant(c: &mut Criterion) {
    let db = tanker();
    let beta = 135f64.to_radians();
    let mut cfg = PlantConfig::calm(db.loading_conditions[0].clone());
    cfg.fit = FitOptions { omega_max_rad_s: Some(2.8), ..plant::sim::PLANT_FIT };
    cfg.waves = Waves::Irregular(SeaState::jonswap(2.0, 8.0, 1.4, beta, 120, 1));
    cfg.wind = FlowConfig::tu_barge_wind(15.0, beta, 123.0 + 33.4, 123.0, 8.56).unwrap();
    cfg.current = FlowConfig::tu_barge_current(1.0, beta, 123.0, 8.56);
    cfg.actuation = Actuation::Thrusters(ThrusterSpec::default_layout(123.0));
    let mut p = Plant::new(&db, &cfg).unwrap();
    p.set_thruster_commands(&[(100e3, 0.3); 6]).unwrap();
    eprintln!(
        "full plant: {} radiation states, {} wave components",
        p.radiation_fit().n_states(),
        120
    );
    c.bench_function("plant_step/full_h0.05", |b| b.iter(|| black_box(&mut p).step()));
    let mut cfg_exact = cfg.clone();
    cfg_exact.wave_stages = plant::sim::WaveStages::Exact;
    let mut q = Plant::new(&db, &cfg_exact).unwrap();
    q.set_thruster_commands(&[(100e3, 0.3); 6]).unwrap();
    c.bench_function("plant_step/full_h0.05_exact_stages", |b| b.iter(|| black_box(&mut q).step()));
    // the same plant with a full QTF in the database: of Newman's form (rank ≤ 2), and the
    // complex, non-separable synthetic QTF of tests/qtf.rs (higher rank)
    let md = db.loading_conditions[0].mean_drift.clone().unwrap();
    for (name, qtf) in [
        ("qtf_newman_form", plant::hydro::database::Qtf::newman(&md)),
        ("qtf_synthetic", synthetic(&md)),
    ] {
        let mut db_q = db.clone();
        db_q.qtf = Some(qtf);
        let t0 = std::time::Instant::now();
        let mut r = Plant::new(&db_q, &cfg).unwrap();
        let built = t0.elapsed();
        let t0 = std::time::Instant::now();
        let _newman = Plant::new(&db, &cfg).unwrap();
        let built_newman = t0.elapsed();
        r.set_thruster_commands(&[(100e3, 0.3); 6]).unwrap();
        let ranks = r.wave_field().unwrap().qtf_ranks().unwrap();
        // the relative heading stays near 135°, between the database's 130° and 140°
        eprintln!(
            "{name}: ranks at 130° {:?}, at 140° {:?} (surge..yaw); Plant::new {built:.2?} (without the QTF {built_newman:.2?})",
            ranks[13], ranks[14]
        );
        c.bench_function(&format!("plant_step/full_h0.05_{name}"), |b| {
            b.iter(|| black_box(&mut r).step())
        });
    }
}

/// The complex, non-separable QTF of `tests/qtf.rs` on the mean drift grid:
/// `T_jk = [½(D_j + D_k) e^{−(Δ/0.4)²} + 0.3 i (D_j − D_k)] e^{2iΔ}`, `Δ = ω_j − ω_k`.
fn synthetic(md: &plant::hydro::database::MeanDrift) -> plant::hydro::database::Qtf {
    use nalgebra::Complex;
    let w = &md.omega_rad_s;
    let values = (0..md.headings_rad.len())
        .map(|h| {
            (0..w.len())
                .map(|j| {
                    (0..w.len())
                        .map(|k| {
                            core::array::from_fn(|d| {
                                let (dj, dk) = (md.coefficients[j][h][d], md.coefficients[k][h][d]);
                                let dw = w[j] - w[k];
                                let t = (Complex::new(
                                    0.5 * (dj + dk) * (-(dw / 0.4).powi(2)).exp(),
                                    0.3 * (dj - dk),
                                )) * Complex::from_polar(1.0, 2.0 * dw);
                                [t.re, t.im]
                            })
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    plant::hydro::database::Qtf {
        omega_rad_s: w.clone(),
        headings_rad: md.headings_rad.clone(),
        values,
    }
}

fn tu_barge_config() -> (plant::HydroDatabase, PlantConfig) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/tu-barge/tu_barge.db.json");
    let db = plant::HydroDatabase::load(&p).unwrap();
    let lc = db.loading_condition("standby").unwrap().clone();
    let lcg = db.reference.x_from_stern_m.unwrap() + lc.cog_m[0];
    let beta = 135f64.to_radians();
    let mut cfg = PlantConfig::calm(lc);
    // as hil-harness/src/dp.rs: RADIATION_FIT_OMEGA_MAX_RAD_S, WAVE_OMEGA_MAX_RAD_S
    cfg.fit.omega_max_rad_s = Some(1.5);
    let mut sea = SeaState::jonswap(2.0, 8.0, 1.4, beta, 200, 1);
    sea.omega_max_rad_s = 1.85;
    cfg.waves = Waves::Irregular(sea);
    cfg.wind = FlowConfig::tu_barge_wind(15.0, beta, 120.0, lcg, 8.56).unwrap();
    cfg.current = FlowConfig::tu_barge_current(1.0, beta, lcg, 8.56);
    cfg.actuation = Actuation::Thrusters(ThrusterSpec::default_layout(lcg));
    (db, cfg)
}

fn bench_tu_barge(c: &mut Criterion) {
    let (db, cfg) = tu_barge_config();
    let mut p = Plant::new(&db, &cfg).unwrap();
    p.set_thruster_commands(&[(100e3, 0.3); 6]).unwrap();
    eprintln!(
        "T-U barge plant: {} radiation states, 200 wave components",
        p.radiation_fit().n_states()
    );
    c.bench_function("plant_step/tu_barge_h0.05", |b| b.iter(|| black_box(&mut p).step()));
    // the same plant with the wave loads evaluated exactly at all three RK4 stage times
    let mut cfg_exact = cfg.clone();
    cfg_exact.wave_stages = plant::sim::WaveStages::Exact;
    let mut q = Plant::new(&db, &cfg_exact).unwrap();
    q.set_thruster_commands(&[(100e3, 0.3); 6]).unwrap();
    c.bench_function("plant_step/tu_barge_h0.05_exact_stages", |b| {
        b.iter(|| black_box(&mut q).step())
    });
    // the same plant with wind gusts
    let mut cfg_gusts = cfg.clone();
    cfg_gusts.wind_gusts = Some(plant::env::wind::GustConfig::npd(1));
    let mut g = Plant::new(&db, &cfg_gusts).unwrap();
    g.set_thruster_commands(&[(100e3, 0.3); 6]).unwrap();
    c.bench_function("plant_step/tu_barge_h0.05_gusts", |b| b.iter(|| black_box(&mut g).step()));
}

fn bench_radiation(c: &mut Criterion) {
    let db = tanker();
    let data = KernelData::from_db(&db, &nalgebra::Matrix6::identity());
    let opts = FitOptions { omega_max_rad_s: Some(2.8), ..plant::sim::PLANT_FIT };
    let fit = fit_all(&data, &opts).unwrap();
    let ss = fit.state_space();
    let pairs: Vec<(usize, usize)> = fit.couplings.iter().map(|c| (c.i, c.j)).collect();
    eprintln!("radiation: {} couplings, {} states", pairs.len(), ss.n_states);
    let mut g = c.benchmark_group("radiation");
    g.sample_size(20);
    for dt in [0.05, 0.001] {
        let n = ss.n_states;
        let mut z = vec![0.0; n];
        let mut k = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut tmp = vec![0.0; n];
        let nu = [0.1, 0.05, 0.02, 0.001, 0.002, 0.001];
        g.bench_function(format!("state_space/h{dt}"), |b| {
            b.iter(|| {
                let mut mu = [0.0; 6];
                ss.eval(&z, &nu, &mut k[0], &mut mu);
                for q in 0..n {
                    tmp[q] = z[q] + 0.5 * dt * k[0][q];
                }
                let mut d = [0.0; 6];
                ss.eval(&tmp, &nu, &mut k[1], &mut d);
                for q in 0..n {
                    tmp[q] = z[q] + 0.5 * dt * k[1][q];
                }
                ss.eval(&tmp, &nu, &mut k[2], &mut d);
                for q in 0..n {
                    tmp[q] = z[q] + dt * k[2][q];
                }
                ss.eval(&tmp, &nu, &mut k[3], &mut d);
                for q in 0..n {
                    z[q] += dt / 6.0 * (k[0][q] + 2.0 * k[1][q] + 2.0 * k[2][q] + k[3][q]);
                }
                black_box(mu)
            })
        });
        // built on first use only, so that a filtered run (`-- plant_step`) skips the slow
        // filling of 100 s of memory
        let mut conv: Option<RadiationConvolution> = None;
        g.bench_function(format!("convolution/h{dt}"), |b| {
            let conv = conv.get_or_insert_with(|| {
                let mut conv =
                    RadiationConvolution::new(&data.fit_range(&opts), &pairs, 100.0, dt, None)
                        .unwrap();
                // fill the memory so that every lag is used
                for _ in 0..((100.0 / dt) as usize + 2) {
                    conv.push(&nu);
                }
                conv
            });
            b.iter(|| black_box(conv.push(black_box(&nu))))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_plant, bench_tu_barge, bench_radiation);
criterion_main!(benches);
