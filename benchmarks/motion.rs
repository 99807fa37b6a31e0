//! Micro-benchmarks of planning inside one manifold (paper Sec. III-A): one projection onto the
//! slide-cup manifold (from random configurations and from near-manifold ones, with the success
//! rate printed), and one constrained RRT-Connect solve of the slide-cup motion on Fetch
//! (projected and atlas space) and on UR5 (target: Fetch projected median <= 100 ms).

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/motion_support.rs"]
mod support;

use common::TestRng as Rng;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use foliated::motion::{
    plan_in_manifold, MotionRequest, SpaceKind, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE,
};

fn bench(c: &mut Criterion) {
    let mut s = support::slide("fetch");
    let spec = s.spec.clone();
    let bounds = s.world.bounds().to_vec();
    let dof = bounds.len();

    // Projection from random configurations in the joint box.
    let mut rng = Rng(1);
    let starts: Vec<Vec<f64>> = (0..1000).map(|_| rng.config(&bounds)).collect();
    let mut flat: Vec<f64> = starts.concat();
    let mut ok = vec![0u8; starts.len()];
    spec.project_many(
        &s.world,
        &mut flat,
        &mut ok,
        DEFAULT_TOLERANCE,
        DEFAULT_MAX_ITERATIONS,
    )
    .unwrap();
    let converged = ok.iter().filter(|&&o| o == 1).count();
    let in_limits = flat
        .chunks(dof)
        .zip(&ok)
        .filter(|(q, &o)| {
            o == 1
                && q.iter()
                    .zip(&bounds)
                    .all(|(v, (lo, hi))| v >= lo && v <= hi)
        })
        .count();
    println!(
        "projection from {} random configurations: {:.1}% converged, {:.1}% converged inside the joint limits",
        starts.len(),
        100.0 * converged as f64 / starts.len() as f64,
        100.0 * in_limits as f64 / starts.len() as f64
    );
    c.bench_function("fetch/slide_cup/project_from_random", |b| {
        let mut i = 0;
        let mut q = vec![0.0; dof];
        b.iter(|| {
            i = (i + 1) % starts.len();
            q.copy_from_slice(&starts[i]);
            black_box(
                spec.project(&s.world, &mut q, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS)
                    .unwrap(),
            )
        })
    });

    // Projection from 0.05 rad around manifold points (the steps of a geodesic).
    let manifold: Vec<Vec<f64>> = flat
        .chunks(dof)
        .zip(&ok)
        .filter(|(_, &o)| o == 1)
        .map(|(q, _)| q.to_vec())
        .collect();
    let near: Vec<Vec<f64>> = manifold
        .iter()
        .map(|q| q.iter().map(|v| v + rng.uniform(-0.05, 0.05)).collect())
        .collect();
    let mut flat_near = near.concat();
    let mut ok_near = vec![0u8; near.len()];
    spec.project_many(
        &s.world,
        &mut flat_near,
        &mut ok_near,
        DEFAULT_TOLERANCE,
        DEFAULT_MAX_ITERATIONS,
    )
    .unwrap();
    println!(
        "projection from {} near-manifold configurations: {:.1}% converged",
        near.len(),
        100.0 * ok_near.iter().filter(|&&o| o == 1).count() as f64 / near.len() as f64
    );
    c.bench_function("fetch/slide_cup/project_near_manifold", |b| {
        let mut i = 0;
        let mut q = vec![0.0; dof];
        b.iter(|| {
            i = (i + 1) % near.len();
            q.copy_from_slice(&near[i]);
            black_box(
                spec.project(&s.world, &mut q, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS)
                    .unwrap(),
            )
        })
    });

    // One constrained solve of the slide-cup motion, a different seed each iteration. Criterion's
    // figures are means over batches; the per-solve median is measured here directly, over seeds.
    let mut u = support::slide("ur5");
    for (name, slide) in [("fetch", &mut s), ("ur5", &mut u)] {
        for space in [SpaceKind::Projected, SpaceKind::Atlas] {
            let mut times = Vec::new();
            let mut solved = 0usize;
            for seed in 1000..1200 {
                let mut req = MotionRequest::new(
                    Some(slide.spec.clone()),
                    slide.start.clone(),
                    slide.goal.clone(),
                );
                req.space = space;
                req.seed = seed;
                let r = plan_in_manifold(&mut slide.world, &req).unwrap();
                solved += usize::from(r.solved());
                times.push(r.time_s);
            }
            times.sort_by(f64::total_cmp);
            println!(
                "slide-cup solve {name}/{}: median {:.1} ms, p90 {:.1} ms over {} seeds, {solved} solved",
                space.as_str(),
                1e3 * times[times.len() / 2],
                1e3 * times[times.len() * 9 / 10],
                times.len()
            );
        }
    }

    let mut group = c.benchmark_group("slide_cup_solve");
    group.sample_size(30);
    for space in [SpaceKind::Projected, SpaceKind::Atlas] {
        let mut solved = 0usize;
        let mut runs = 0usize;
        let mut seed = 0u64;
        group.bench_function(format!("fetch/{}", space.as_str()), |b| {
            b.iter(|| {
                seed += 1;
                let mut req =
                    MotionRequest::new(Some(spec.clone()), s.start.clone(), s.goal.clone());
                req.space = space;
                req.seed = seed;
                let r = plan_in_manifold(&mut s.world, &req).unwrap();
                runs += 1;
                solved += usize::from(r.solved());
                black_box(r.length)
            })
        });
        println!(
            "fetch/{}: {solved}/{runs} solved within 1 s",
            space.as_str()
        );
    }
    let mut seed = 0u64;
    group.bench_function("ur5/projected", |b| {
        b.iter(|| {
            seed += 1;
            let mut req = MotionRequest::new(Some(u.spec.clone()), u.start.clone(), u.goal.clone());
            req.seed = seed;
            black_box(plan_in_manifold(&mut u.world, &req).unwrap().length)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
