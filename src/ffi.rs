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

    /// One collision shape of a robot link: the link's index and the shape in the link's frame.
    #[derive(Debug, Clone, PartialEq)]
    struct LinkShape {
        link: usize,
        shape: ShapeSpec,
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
        fn link_shapes(self: &World) -> Vec<LinkShape>;
        /// The triangles of an STL file times `scale`, 9 numbers per triangle.
        fn mesh_triangles(path: &str, scale: [f64; 3]) -> Result<Vec<f64>>;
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

    // ==== Motion planning in one manifold (owner: src/motion/, cpp/constraint.*, cpp/manifold_planner.*,
    // cpp/guided_sampler.cpp). Paper Sec. III-A, V-A.3, V-B. ====

    /// One row of F: axis 0..2 position, 3..5 rotation vector, 6 the cone's tilt, 7 its yaw
    /// (`foliation::constraint::AXES`); band 0 = equality.
    #[derive(Debug, Clone, Copy, PartialEq)]
    struct RowData {
        axis: u32,
        band: f64,
    }

    /// A pose constraint as `cpp/constraint.h` takes it (built from `motion::ConstraintSpec`,
    /// classified in Rust).
    #[derive(Debug, Clone, PartialEq)]
    struct ConstraintData {
        /// Index of the link holding the object.
        link: usize,
        /// The object's frame in the link's frame.
        object_in_link: Pose,
        /// Reference pose of the object in the root frame.
        reference: Pose,
        /// Rows of F, classified in Rust (`foliation::constraint`).
        rows: Vec<RowData>,
        /// Bands checked beside F (over-constrained manifolds), widest first.
        inequalities: Vec<RowData>,
        /// Projection tolerance on |F| (row units).
        tolerance: f64,
        /// Newton iterations of one projection.
        max_iterations: u32,
    }

    /// Which constrained state space plans.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum SpaceKind {
        /// OMPL's ProjectedStateSpace.
        Projected,
        /// OMPL's AtlasStateSpace.
        Atlas,
    }

    /// Outcome codes of `plan_in_manifold`.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum PlanStatus {
        Solved,
        Timeout,
        PathRejected,
        BadRequest,
        StartInvalid,
        GoalInvalid,
        StartOffManifold,
        GoalOffManifold,
        DegenerateChart,
    }

    /// Parameters of OMPL's AtlasStateSpace.
    #[derive(Debug, Clone, Copy, PartialEq)]
    struct AtlasParams {
        epsilon: f64,
        rho: f64,
        alpha: f64,
        exploration: f64,
        max_charts_per_extension: u32,
        separate: bool,
    }

    /// One planning query in one manifold.
    #[derive(Debug, Clone)]
    struct PlanRequest {
        /// Whether `constraint` applies (false: plain joint space).
        constrained: bool,
        constraint: ConstraintData,
        space: SpaceKind,
        start: Vec<f64>,
        /// Goal configurations, stride dof.
        goals: Vec<f64>,
        /// Guidance chart origins, stride dof.
        chart_origins: Vec<f64>,
        time_limit: f64,
        seed: u64,
        /// RRT-Connect range (0 = OMPL's default).
        range: f64,
        /// Step of the constrained space's geodesics.
        delta: f64,
        /// Largest joint change between returned waypoints of a constrained path (rad).
        waypoint_step: f64,
        /// Largest joint change between checked states of the dense re-check (rad).
        check_step: f64,
        simplify: bool,
        atlas: AtlasParams,
        /// Records to reserve room for.
        record_capacity: usize,
    }

    /// What `plan_in_manifold` found.
    #[derive(Debug, Clone)]
    struct PlanReply {
        status: PlanStatus,
        /// Why (for every status but Solved).
        message: String,
        /// The offending goal for GoalInvalid / GoalOffManifold, the reached goal for Solved.
        index: usize,
        /// Waypoints, stride dof.
        path: Vec<f64>,
        time_s: f64,
        /// Validity of the start/goal for StartInvalid/GoalInvalid (Valid otherwise).
        validity: Validity,
        /// Distance |F| for StartOffManifold/GoalOffManifold.
        violation: f64,
        /// Sample records: configurations, stride dof.
        record_q: Vec<f64>,
        /// Sample records: stage * 8 + status (see `motion::SampleStatus`).
        record_tag: Vec<u8>,
        /// Guidance charts that could be used, per chart origin (1) or were skipped (0).
        charts_usable: Vec<u8>,
        /// Charts of the atlas at the end (0 for the projected space).
        atlas_charts: usize,
        /// States in RRT-Connect's two trees at the end of the (last) search.
        tree_states: usize,
    }

    extern "Rust" {
        /// The Rust guidance of one query (`motion::GuidedSampler`).
        type GuidedSampler;
        /// One raw sample: -1 = a configuration written into `q`, i >= 0 = a tangent point of chart i
        /// written into `u`, -2 = the buffers do not fit.
        fn draw(self: &mut GuidedSampler, q: &mut [f64], u: &mut [f64]) -> i64;
        /// Which guidance charts exist on the C++ side, and the radius of their tangent balls.
        fn set_charts(self: &mut GuidedSampler, usable: &[u8], rho_s: f64);
    }

    unsafe extern "C++" {
        include!("foliated/cpp/constraint.h");
        include!("foliated/cpp/manifold_planner.h");
        fn constraint_evaluate(
            world: &World,
            data: &ConstraintData,
            q: &[f64],
            values: &mut [f64],
            jacobian: &mut [f64],
        ) -> Result<()>;
        fn constraint_project(
            world: &World,
            data: &ConstraintData,
            q: &mut [f64],
            ok: &mut [u8],
        ) -> Result<()>;
        fn plan_in_manifold(
            world: Pin<&mut World>,
            request: &PlanRequest,
            sampler: &mut GuidedSampler,
        ) -> Result<PlanReply>;
    }
}

pub(crate) use bridge::*;
// The Rust side of the motion-planning bridge (extern "Rust" types resolve in this module's scope).
use crate::motion::GuidedSampler;
