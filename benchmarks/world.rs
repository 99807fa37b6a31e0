//! Micro-benchmarks of the world model: FK of all links, one Jacobian, one full validity check of
//! Fetch in the shelf scene (targets: FK <= 2 us, check median <= 20 us).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use foliated::world::{Robot, Scene, World};

fn configs(world: &World, n: usize) -> Vec<Vec<f64>> {
    // A fixed low-discrepancy sweep of the joint box, the same in every run.
    (0..n)
        .map(|i| {
            world
                .bounds()
                .iter()
                .enumerate()
                .map(|(j, &(lo, hi))| {
                    let u = ((i as f64 + 0.5) * (0.618_033_988_75 + 0.1 * j as f64)).fract();
                    lo + (hi - lo) * u
                })
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let robot = Robot::resolve("fetch", None).expect("fetch");
    let mut world = World::new(&robot).expect("world");
    let qs = configs(&world, 256);
    let mut out = vec![0.0; 12 * world.link_names().len()];
    let ee = world.link_index(&robot.srdf.end_effector).expect("ee");

    c.bench_function("fetch/fk_all_links", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % qs.len();
            world.fk_into(black_box(&qs[i]), &mut out).expect("fk");
        })
    });
    c.bench_function("fetch/jacobian_gripper", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(world.jacobian(black_box(&qs[i]), ee).expect("jacobian"));
        })
    });
    world
        .set_scene(&Scene::resolve("rearrange_shelf").expect("shelf scene"))
        .expect("scene");
    c.bench_function("fetch/check_shelf_scene", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(world.check(black_box(&qs[i])).expect("check"));
        })
    });
    let q0 = robot.srdf.initial.clone();
    c.bench_function("fetch/check_shelf_scene_initial", |b| {
        b.iter(|| black_box(world.check(black_box(&q0)).expect("check")))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
