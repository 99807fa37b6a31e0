//! Grasp generation on the primitive objects: gripper poses in the object frame, with the
//! gripper's x axis the approach direction and y the closing direction (the convention of the
//! shipped Fetch and UR5 `gripper_link`). A robot whose tool frame approaches along another axis
//! gets them mapped onto it (`ToolFrame::grasp_to_tool`, applied in `generate`).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;

use super::format::{GeneratorSpec, GraspGenerator, GraspSpec};
use crate::world::MovableObject;

/// One generated grasp: the gripper's pose in the object frame and the index of the object shape
/// it was made on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    /// Gripper pose in the object frame (x approaches, y closes).
    pub pose: Isometry3<f64>,
    /// Index of the grasped shape in the object's `shapes`.
    pub shape: usize,
}

/// Samples the grasps of every generator of `spec`, in order (generator 0's first): the set's
/// grasp indices. `Err(k)` when generator `k` names a shape the object does not have.
pub fn generate(
    spec: &GraspSpec,
    object: &MovableObject,
    rng: &mut impl Rng,
) -> Result<Vec<Grasp>, usize> {
    let mut out = Vec::with_capacity(spec.count());
    for (k, g) in spec.generators.iter().enumerate() {
        generate_one(g, object, rng, &mut out).ok_or(k)?;
    }
    Ok(out)
}

/// A uniform draw in `r` (`r[0]` when the interval is a single value).
fn uniform(rng: &mut dyn rand::RngCore, r: [f64; 2]) -> f64 {
    if r[0] == r[1] {
        r[0]
    } else {
        rng.gen_range(r[0]..r[1])
    }
}

/// A uniform draw over the union of `intervals`: an interval with probability proportional to
/// its length (uniformly among them when every one is a single angle), then a point in it. One
/// interval draws exactly as [`uniform`].
fn uniform_union(rng: &mut dyn rand::RngCore, intervals: &[[f64; 2]]) -> f64 {
    match intervals {
        [] => 0.0,
        [one] => uniform(rng, *one),
        _ => {
            let total: f64 = intervals.iter().map(|r| r[1] - r[0]).sum();
            if total <= 0.0 {
                return intervals[rng.gen_range(0..intervals.len())][0];
            }
            let mut u = rng.gen_range(0.0..total);
            for r in intervals {
                let len = r[1] - r[0];
                if u < len {
                    return r[0] + u;
                }
                u -= len;
            }
            intervals[intervals.len() - 1][1]
        }
    }
}

/// Appends `spec.count` grasps on the named shape of `object` (the first shape when unnamed) to
/// `out`. Returns `None` when the object has no such shape.
fn generate_one(
    spec: &GeneratorSpec,
    object: &MovableObject,
    rng: &mut impl Rng,
    out: &mut Vec<Grasp>,
) -> Option<()> {
    let index = if spec.shape.is_empty() {
        (!object.shapes.is_empty()).then_some(0)?
    } else {
        object.shapes.iter().position(|s| s.name == spec.shape)?
    };
    let shape = &object.shapes[index];
    let mut made = 0;
    let base = spec.count.div_ceil(if spec.flip { 2 } else { 1 });
    for _ in 0..base {
        let phi = uniform_union(rng, &spec.azimuth);
        let h = uniform(rng, spec.height);
        let (approach, closing) = match spec.generator {
            GraspGenerator::Around => {
                let tilt = uniform(rng, spec.tilt);
                let radial = Vector3::new(phi.cos(), phi.sin(), 0.0);
                // Towards the axis, tipped down by `tilt`.
                let a = -(radial * tilt.cos() + Vector3::z() * tilt.sin());
                (a, Vector3::new(-phi.sin(), phi.cos(), 0.0))
            }
            GraspGenerator::Top => (-Vector3::z(), Vector3::new(phi.cos(), phi.sin(), 0.0)),
        };
        let point = Vector3::new(0.0, 0.0, h) - approach * spec.depth;
        for flipped in [false, true].iter().take(if spec.flip { 2 } else { 1 }) {
            let y = if *flipped { -closing } else { closing };
            let m = Matrix3::from_columns(&[approach, y, approach.cross(&y)]);
            let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
            out.push(Grasp {
                pose: shape.pose * Isometry3::from_parts(Translation3::from(point), rot),
                shape: index,
            });
            made += 1;
            if made == spec.count {
                return Some(());
            }
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{PosedShape, Shape};
    use rand::SeedableRng;

    fn cup() -> MovableObject {
        MovableObject {
            name: "cup".into(),
            shapes: vec![PosedShape {
                name: "body".into(),
                shape: Shape::Cylinder {
                    radius: 0.04,
                    length: 0.12,
                },
                pose: Isometry3::translation(0.0, 0.0, 0.06),
            }],
            placement: Isometry3::identity(),
            allowed_contacts: vec![],
        }
    }

    fn generator(generator: GraspGenerator) -> GeneratorSpec {
        GeneratorSpec {
            generator,
            count: 40,
            shape: "body".into(),
            azimuth: vec![[0.0, std::f64::consts::TAU]],
            height: [-0.02, 0.02],
            tilt: [0.0, 0.5],
            depth: 0.01,
            flip: true,
        }
    }

    fn spec(generator: GraspGenerator) -> GraspSpec {
        GraspSpec {
            generators: vec![self::generator(generator)],
            check_opening: false,
            check_palm: false,
        }
    }

    #[test]
    fn side_grasps_point_at_the_axis_at_the_asked_heights() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let g = generate(&spec(GraspGenerator::Around), &cup(), &mut rng).unwrap();
        assert_eq!(g.len(), 40);
        for p in g.iter().map(|g| &g.pose) {
            let a = p.rotation * Vector3::x();
            // The approach axis passes (depth) behind the cup's axis point at the grasp height.
            let on_axis = p.translation.vector + a * 0.01;
            assert!(on_axis.xy().norm() < 1e-9, "{on_axis:?}");
            assert!((0.04 - 1e-9..=0.08 + 1e-9).contains(&on_axis.z));
            assert!(a.z <= 1e-12, "approach from above or level");
            let r = p.rotation.to_rotation_matrix();
            assert!((r.matrix().determinant() - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn top_grasps_approach_downwards_and_unknown_shapes_are_none() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let g = generate(&spec(GraspGenerator::Top), &cup(), &mut rng).unwrap();
        assert!(g
            .iter()
            .all(|g| ((g.pose.rotation * Vector3::x()) + Vector3::z()).norm() < 1e-9));
        let mut s = spec(GraspGenerator::Top);
        s.generators.push(s.generators[0].clone());
        s.generators[1].shape = "handle".into();
        assert_eq!(generate(&s, &cup(), &mut rng), Err(1));
    }

    #[test]
    fn several_generators_follow_each_other_and_azimuth_stays_in_its_intervals() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut s = spec(GraspGenerator::Around);
        let intervals = vec![[0.2, 0.5], [2.0, 2.1], [4.0, 4.0]];
        s.generators[0].azimuth = intervals.clone();
        s.generators[0].flip = false;
        s.generators[0].tilt = [0.0, 0.0];
        let mut top = generator(GraspGenerator::Top);
        top.count = 7;
        s.generators.push(top);
        let g = generate(&s, &cup(), &mut rng).unwrap();
        assert_eq!(g.len(), 47);
        let mut hits = [0usize; 3];
        for p in &g[..40] {
            // The approach points at the axis from azimuth phi: a = -(cos phi, sin phi, 0).
            let a = p.pose.rotation * Vector3::x();
            let phi = (-a.y).atan2(-a.x).rem_euclid(std::f64::consts::TAU);
            let k = intervals
                .iter()
                .position(|r| phi >= r[0] - 1e-9 && phi <= r[1] + 1e-9)
                .unwrap_or_else(|| panic!("azimuth {phi} outside {intervals:?}"));
            hits[k] += 1;
        }
        // Proportional to length: the 0.3 rad interval gets most, the single angle none.
        assert!(hits[0] > hits[1] && hits[2] == 0, "{hits:?}");
        assert!(g[40..]
            .iter()
            .all(|g| ((g.pose.rotation * Vector3::x()) + Vector3::z()).norm() < 1e-9));
    }
}
