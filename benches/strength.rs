//! Cost of one strength-limit evaluation (`StrengthDb::limits`), f64 and dual number.
//! Target: well under 100 ns per f64 evaluation.

use criterion::{criterion_group, criterion_main, Criterion};
use dynlift::strength::{BodySize, StrengthDb, StrengthJoint};
use num_dual::Dual64;
use std::hint::black_box;

fn bench_limits(c: &mut Criterion) {
    let body = BodySize {
        mass_kg: 82.17,
        stature_m: 1.808,
    };
    for name in ["default-male", "anderson-male"] {
        let db = StrengthDb::builtin(name).unwrap();
        c.bench_function(&format!("limits/{name}/hip/f64"), |b| {
            b.iter(|| {
                db.limits(
                    StrengthJoint::Hip,
                    black_box(&body),
                    black_box(0.7),
                    black_box(-1.2),
                    black_box(0.5),
                )
            })
        });
        c.bench_function(&format!("limits/{name}/hip/dual64-dq"), |b| {
            b.iter(|| {
                db.limits(
                    StrengthJoint::Hip,
                    black_box(&body),
                    Dual64::from(black_box(0.7)).derivative(),
                    Dual64::from(black_box(-1.2)),
                    Dual64::from(black_box(0.5)),
                )
            })
        });
    }
    let db = StrengthDb::builtin("default-male").unwrap();
    c.bench_function("limits/default-male/all-6-joints/f64", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for j in StrengthJoint::ALL {
                let l = db.limits(
                    j,
                    black_box(&body),
                    black_box(0.4),
                    black_box(0.8),
                    black_box(0.0),
                );
                s += l.upper - l.lower;
            }
            s
        })
    });
}

criterion_group!(benches, bench_limits);
criterion_main!(benches);
