//! The cxx bridge: the only module that names C++ types.
//!
//! Every `extern "C++"` function that can reach urdfdom, FCL or OMPL returns `Result`, so a C++
//! exception (caught and re-thrown with context by `cpp/guard.h`) arrives as an `Err` carrying its
//! message. Safe wrappers live in [`crate::world`]; nothing else calls these functions.

#[cxx::bridge(namespace = "foliated")]
pub(crate) mod bridge {
    /// A rigid transform: translation in metres, rotation matrix row-major.
    #[derive(Debug, Clone, Copy, PartialEq)]
    struct Pose {
        translation: [f64; 3],
        rotation: [f64; 9],
    }

    #[derive(Debug, Clone, PartialEq)]
    struct NamedValue {
        name: String,
        value: f64,
    }

    #[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
    struct NamePair {
        a: String,
        b: String,
    }

    /// What the C++ side needs to build a robot: the URDF text and the SRDF facts parsed in Rust.
    #[derive(Debug, Clone)]
    struct RobotSpec {
        /// The URDF document.
        urdf_xml: String,
        /// Directory relative mesh paths are resolved against ("" = current directory).
        base_dir: String,
        /// Actuated joints in configuration order.
        group_joints: Vec<String>,
        /// Links allowed to touch a held or placed object (the gripper).
        gripper_links: Vec<String>,
        /// Values of joints outside the group.
        fixed_joints: Vec<NamedValue>,
        /// Link pairs never checked for self-collision.
        disabled_pairs: Vec<NamePair>,
    }

    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum ShapeKind {
        /// `dims` = full extents x, y, z.
        Box,
        /// `dims[0]` = radius, `dims[1]` = length along local z.
        Cylinder,
        /// `dims[0]` = radius.
        Sphere,
        /// `dims[0]` = radius, `dims[1]` = segment length along local z.
        Capsule,
        /// `mesh_path` = STL file, `dims` = scale.
        Mesh,
    }

    /// One primitive or mesh, posed in its parent frame (the scene, an object or a link).
    #[derive(Debug, Clone, PartialEq)]
    struct ShapeSpec {
        kind: ShapeKind,
        dims: [f64; 3],
        mesh_path: String,
        pose: Pose,
    }

    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Validity {
        Valid,
        JointLimits,
        SelfCollision,
        EnvCollision,
        ObjectCollision,
    }

    /// The verdict of a validity check with the colliding pairs of the failing category.
    #[derive(Debug, Clone)]
    struct CheckReport {
        status: Validity,
        pairs: Vec<NamePair>,
    }

    #[derive(Debug, Clone)]
    struct IkRequest {
        /// Index of the link whose pose is sought.
        link: usize,
        target: Pose,
        seed: u64,
        /// Number of restarts (the first starts from `initial` when it is not empty).
        attempts: u32,
        collision_free: bool,
        initial: Vec<f64>,
        position_tolerance: f64,
        orientation_tolerance: f64,
    }

    #[derive(Debug, Clone)]
    struct IkResult {
        found: bool,
        joints: Vec<f64>,
        position_error: f64,
        orientation_error: f64,
    }

    unsafe extern "C++" {
        include!("foliated/cpp/world.h");

        type World;

        fn new_world(spec: &RobotSpec) -> Result<UniquePtr<World>>;
        fn joint_names(self: &World) -> Vec<String>;
        /// Lower and upper bound of each joint, interleaved.
        fn joint_bounds(self: &World) -> Vec<f64>;
        fn link_names(self: &World) -> Vec<String>;
        fn fk_all(self: Pin<&mut World>, q: &[f64], out: &mut [f64]) -> Result<()>;
        fn link_pose(self: Pin<&mut World>, q: &[f64], link: usize) -> Result<Pose>;
        fn jacobian(self: Pin<&mut World>, q: &[f64], link: usize, out: &mut [f64]) -> Result<()>;
        fn add_obstacle(self: Pin<&mut World>, name: &str, shape: &ShapeSpec) -> Result<()>;
        fn clear_obstacles(self: Pin<&mut World>);
        fn set_object(
            self: Pin<&mut World>,
            name: &str,
            shapes: &[ShapeSpec],
            allowed: &[String],
        ) -> Result<()>;
        fn place_object(self: Pin<&mut World>, pose: &Pose);
        fn attach_object(self: Pin<&mut World>, link: usize, object_in_link: &Pose) -> Result<()>;
        fn remove_object(self: Pin<&mut World>);
        fn check(self: Pin<&mut World>, q: &[f64]) -> Validity;
        fn check_report(self: Pin<&mut World>, q: &[f64]) -> Result<CheckReport>;
        fn ik(self: Pin<&mut World>, request: &IkRequest) -> Result<IkResult>;
    }
}

pub(crate) use bridge::*;
