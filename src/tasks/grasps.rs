//! Grasp generation on the primitive objects: gripper poses in the object frame, with the
//! gripper's x axis the approach direction and y the closing direction (the convention of the
//! shipped Fetch and UR5 `gripper_link`). A robot whose tool frame approaches along another axis
//! gets them mapped onto it (`ToolFrame::grasp_to_tool`, applied in `generate`).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;

use super::format::{GraspGenerator, GraspSpec};
use crate::world::MovableObject;

/// Samples `spec.count` grasps on the named shape of `object` (the first shape when unnamed).
/// Returns `None` when the object has no such shape.
pub fn generate(
    spec: &GraspSpec,
    object: &MovableObject,
    rng: &mut impl Rng,
) -> Option<Vec<Isometry3<f64>>> {
    let shape = if spec.shape.is_empty() {
        object.shapes.first()?
    } else {
        object.shapes.iter().find(|s| s.name == spec.shape)?
    };
    let mut out = Vec::with_capacity(spec.count);
    let uniform = |rng: &mut dyn rand::RngCore, r: [f64; 2]| {
        if r[0] == r[1] {
            r[0]
        } else {
            rng.gen_range(r[0]..r[1])
        }
    };
    let base = spec.count.div_ceil(if spec.flip { 2 } else { 1 });
    for _ in 0..base {
        let phi = uniform(rng, spec.azimuth);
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
            out.push(shape.pose * Isometry3::from_parts(Translation3::from(point), rot));
            if out.len() == spec.count {
                return Some(out);
            }
        }
    }
    Some(out)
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

    fn spec(generator: GraspGenerator) -> GraspSpec {
        GraspSpec {
            generator,
            count: 40,
            shape: "body".into(),
            azimuth: [0.0, std::f64::consts::TAU],
            height: [-0.02, 0.02],
            tilt: [0.0, 0.5],
            depth: 0.01,
            flip: true,
        }
    }

    #[test]
    fn side_grasps_point_at_the_axis_at_the_asked_heights() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let g = generate(&spec(GraspGenerator::Around), &cup(), &mut rng).unwrap();
        assert_eq!(g.len(), 40);
        for p in &g {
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
            .all(|p| ((p.rotation * Vector3::x()) + Vector3::z()).norm() < 1e-9));
        let mut s = spec(GraspGenerator::Top);
        s.shape = "handle".into();
        assert!(generate(&s, &cup(), &mut rng).is_none());
    }
}
