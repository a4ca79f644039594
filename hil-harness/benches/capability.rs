//! Criterion benchmarks of the static DP capability (`hil capability`, docs/CAPABILITY.md): the
//! Level 2 loads of every heading (the plant's wind, current and the mean drift of 35 wave
//! fields), the balance of every heading × condition (intact, each thruster, each group) by
//! `controller::capability`, and one balance as the unit. Run:
//! `cargo bench -p hil-harness --bench capability`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use controller::allocation::Thruster;
use controller::capability::Capability;
use criterion::{Criterion, criterion_group, criterion_main};
use hil_harness::studies::capability::environment::{headings, weather};
use hil_harness::studies::capability::level2::Level2Loads;
use hil_harness::studies::capability::{Condition, analyse, vessel_groups};

fn bench(c: &mut Criterion) {
    let db = plant::HydroDatabase::load(&hil_harness::dp::default_db()).unwrap();
    let lc = db.loading_condition("standby").unwrap();
    let lcg = hil_harness::dp::setup::lcg_from_stern_m(&db, lc).unwrap();
    let thr: Vec<Thruster<f64>> =
        controller::default_layout(lcg, 0.0).iter().map(Thruster::from_config).collect();
    let thetas = headings(10.0).unwrap();
    let conditions =
        Condition::all(thr.len(), &vessel_groups(&hil_harness::dp::vessel::Vessel::tu_barge()));
    let mut g = c.benchmark_group("capability");
    g.sample_size(10);
    g.bench_function("level2_loads_36_headings", |b| {
        b.iter(|| {
            black_box(
                Level2Loads::new(
                    &db,
                    &hil_harness::dp::vessel::Vessel::tu_barge(),
                    black_box(&thetas),
                )
                .unwrap(),
            )
        })
    });
    let loads =
        Level2Loads::new(&db, &hil_harness::dp::vessel::Vessel::tu_barge(), &thetas).unwrap();
    g.bench_function("level2_balance_36_headings_x_10_conditions", |b| {
        b.iter(|| black_box(analyse(&thr, &conditions, &thetas, 1.0, &|k, w| loads.load(k, w))))
    });
    g.bench_function("level2_all", |b| {
        b.iter(|| {
            let l = Level2Loads::new(&db, &hil_harness::dp::vessel::Vessel::tu_barge(), &thetas)
                .unwrap();
            black_box(analyse(&thr, &conditions, &thetas, 1.0, &|k, w| l.load(k, w)))
        })
    });
    g.finish();
    let cap = Capability::<f64>::new(&thr);
    let f = loads.load(9, &weather(7.5));
    let tau = nalgebra::Vector3::new(-f[0], -f[1], -f[2]);
    let avail = Condition::Intact.available(thr.len());
    c.bench_function("capability/one_balance", |b| {
        b.iter(|| black_box(cap.utilisation(black_box(&tau), &avail)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
