//! Criterion benchmarks of the thrust allocation and the consequence check on the default
//! six-thruster layout, in f64 and f32: the fast path (the redistributed pseudo-inverse, a demand
//! within capacity) and the constrained allocation (a demand beyond what is left after the stern
//! pair is lost), cold (`split`, from λ = 0) and warm (`allocate` from the previous period's λ,
//! as in the step); the consequence check of the default three groups for the same two loads
//! (all six available, and the stern pair lost). Run: `cargo bench -p controller --bench
//! allocation`; compare the times as ratios to `alloc_*_pseudo_inverse_unsaturated`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use controller::allocation::{Allocator, Thruster};
use controller::capability::Capability;
use controller::consequence::{ConsequenceCheck, ConsequenceState};
use controller::{ConsequenceConfig, Real, default_groups, default_layout};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use protocol::MAX_THRUSTERS;

fn alloc<T: Real>() -> Allocator<T> {
    let th: Vec<Thruster<T>> =
        default_layout(86.422, 0.0).iter().map(Thruster::from_config).collect();
    Allocator::new(&th, T::c(0.001), T::c(0.1))
}

/// Demands that vary a little per call so that nothing is constant-folded.
fn demands<T: Real>(base: [f64; 3]) -> Vec<Vector3<T>> {
    (0..64)
        .map(|k| {
            let s = 1.0 + 0.01 * (k as f64 * 0.37).sin();
            Vector3::new(T::c(base[0] * s), T::c(base[1] * s), T::c(base[2] * (2.0 - s)))
        })
        .collect()
}

fn bench<T: Real>(c: &mut Criterion, prec: &str) {
    let al = alloc::<T>();
    let all = {
        let mut m = [false; MAX_THRUSTERS];
        m.iter_mut().take(6).for_each(|x| *x = true);
        m
    };
    let mut stern_lost = all;
    stern_lost[0] = false;
    stern_lost[1] = false;
    // Within capacity (the fast path meets it), and the standby beam load with a 2 MN sway
    // demand after the stern pair is lost (beyond the 1.5 MN left: the QP).
    let inside = demands::<T>([2e5, 1.0e6, 1.0e7]);
    let beyond = demands::<T>([1e5, 2.0e6, 1.6e7]);
    for d in &inside {
        assert!(al.split(d, &all).2, "{prec}: the unsaturated case saturates");
    }
    for d in &beyond {
        assert!(!al.split(d, &stern_lost).2, "{prec}: the saturated case is met");
    }
    let mut k = 0;
    c.bench_function(&format!("alloc_{prec}_pseudo_inverse_unsaturated"), |b| {
        b.iter(|| {
            k = (k + 1) % inside.len();
            black_box(al.split(black_box(&inside[k]), &all))
        })
    });
    c.bench_function(&format!("alloc_{prec}_qp_saturated_cold"), |b| {
        b.iter(|| {
            k = (k + 1) % beyond.len();
            black_box(al.split(black_box(&beyond[k]), &stern_lost))
        })
    });
    let mut s = al.start();
    c.bench_function(&format!("alloc_{prec}_qp_saturated_warm"), |b| {
        b.iter(|| {
            k = (k + 1) % beyond.len();
            black_box(al.allocate(&mut s, black_box(&beyond[k]), &stern_lost))
        })
    });
    let mut s = al.start();
    c.bench_function(&format!("alloc_{prec}_allocate_unsaturated"), |b| {
        b.iter(|| {
            k = (k + 1) % inside.len();
            black_box(al.allocate(&mut s, black_box(&inside[k]), &all))
        })
    });
    // The consequence check of the three default groups, each period warm from the last: the
    // load within capacity with all six available, and the saturated load with the stern
    // pair lost (then every group's loss leaves two or four thrusters).
    let th: Vec<Thruster<T>> =
        default_layout(86.422, 0.0).iter().map(Thruster::from_config).collect();
    let chk = ConsequenceCheck::new(
        Capability::new(&th),
        &default_groups(),
        &ConsequenceConfig { load_filter_s: 0.0, ..ConsequenceConfig::default() },
        0.1,
    );
    for (name, loads, mask) in
        [("unsaturated", &inside, &all), ("saturated_stern_pair_lost", &beyond, &stern_lost)]
    {
        let mut st = ConsequenceState::default();
        c.bench_function(&format!("consequence_{prec}_{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % loads.len();
                black_box(chk.step(&mut st, black_box(&loads[k]), mask))
            })
        });
    }
}

fn benches(c: &mut Criterion) {
    bench::<f64>(c, "f64");
    bench::<f32>(c, "f32");
}

criterion_group!(allocation, benches);
criterion_main!(allocation);
