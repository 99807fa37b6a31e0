//! Pictures of a scene and a solution: an SVG with a top view (x-y) and a side view (x-z) of the
//! obstacles, the placements, the gripper's path and the held object's path.

use nalgebra::{Point3, Vector3};

use crate::foliation::{FoliationKind, Problem};
use crate::planners::Segment;
use crate::world::{Scene, Shape, World, WorldError};

const COLOURS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf",
];

/// Points on the surface of a shape (in its pose's frame mapped to the root frame).
fn outline_points(shape: &Shape, pose: &nalgebra::Isometry3<f64>) -> Vec<Point3<f64>> {
    let mut local = Vec::new();
    let ring = |r: f64, z: f64, out: &mut Vec<Point3<f64>>| {
        for k in 0..16 {
            let a = k as f64 * std::f64::consts::TAU / 16.0;
            out.push(Point3::new(r * a.cos(), r * a.sin(), z));
        }
    };
    match shape {
        Shape::Box { size } => {
            for sx in [-0.5, 0.5] {
                for sy in [-0.5, 0.5] {
                    for sz in [-0.5, 0.5] {
                        local.push(Point3::new(sx * size[0], sy * size[1], sz * size[2]));
                    }
                }
            }
        }
        Shape::Cylinder { radius, length } => {
            ring(*radius, -length / 2.0, &mut local);
            ring(*radius, length / 2.0, &mut local);
        }
        Shape::Capsule { radius, length } => {
            for z in [
                -length / 2.0 - radius,
                -length / 2.0,
                length / 2.0,
                length / 2.0 + radius,
            ] {
                ring(*radius, z, &mut local);
            }
        }
        Shape::Sphere { radius } => {
            for z in [-radius, -radius / 2.0, 0.0, radius / 2.0, *radius] {
                ring(
                    (radius * radius - z * z).max(0.0).sqrt().max(radius * 0.3),
                    z,
                    &mut local,
                );
            }
        }
        Shape::Mesh { .. } => local.push(Point3::origin()),
    }
    local.into_iter().map(|p| pose * p).collect()
}

/// 2-D convex hull (Andrew's monotone chain).
fn hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(f64, f64)> = Vec::new();
    for p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], *p) <= 0.0 {
            lower.pop();
        }
        lower.push(*p);
    }
    let mut upper: Vec<(f64, f64)> = Vec::new();
    for p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], *p) <= 0.0 {
            upper.pop();
        }
        upper.push(*p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// One drawn item in the plane of a view (metres), before fitting to the panel.
enum Item {
    Polygon(Vec<(f64, f64)>, String),
    Line(Vec<(f64, f64)>, &'static str, f64, bool),
    Dot((f64, f64), f64, &'static str),
}

const PANEL: f64 = 520.0;
const MARGIN: f64 = 40.0;

/// Fits the items into a PANEL x PANEL square at `x0` with one scale for both axes.
fn render(items: &[Item], x0: f64, y0: f64, title: &str) -> String {
    let mut lo = (f64::INFINITY, f64::INFINITY);
    let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut see = |p: &(f64, f64)| {
        lo = (lo.0.min(p.0), lo.1.min(p.1));
        hi = (hi.0.max(p.0), hi.1.max(p.1));
    };
    for it in items {
        match it {
            Item::Polygon(ps, _) | Item::Line(ps, ..) => ps.iter().for_each(&mut see),
            Item::Dot(p, ..) => see(p),
        }
    }
    let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-6);
    let scale = (PANEL - 2.0 * MARGIN) / span;
    let map = |p: &(f64, f64)| {
        (
            x0 + MARGIN + (p.0 - lo.0) * scale,
            y0 + PANEL - MARGIN - (p.1 - lo.1) * scale,
        )
    };
    let pts = |ps: &[(f64, f64)]| {
        ps.iter()
            .map(map)
            .map(|(x, y)| format!("{x:.1},{y:.1}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut out = format!(
        "<text x=\"{}\" y=\"{}\">{title} (1 m = {:.0} px)</text>\n",
        x0 + MARGIN,
        y0 + 20.0,
        scale
    );
    for it in items {
        out += &match it {
            Item::Polygon(ps, name) => format!(
                "<polygon points=\"{}\" fill=\"#bbbbbb\" fill-opacity=\"0.35\" stroke=\"#777\" stroke-width=\"0.8\"><title>{name}</title></polygon>\n",
                pts(&hull(ps.clone()))
            ),
            Item::Line(ps, colour, width, dashed) => format!(
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"{width}\"{}/>\n",
                pts(ps),
                if *dashed { " stroke-dasharray=\"4 3\"" } else { "" }
            ),
            Item::Dot(p, r, colour) => {
                let (x, y) = map(p);
                format!("<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{r}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.2\"/>\n")
            }
        };
    }
    out
}

/// Draws the scene and a solution of `problem`; `world` must hold the problem's scene.
pub fn solution_svg(
    world: &mut World,
    scene: &Scene,
    problem: &Problem,
    segments: &[Segment],
    caption: &str,
) -> Result<String, WorldError> {
    let ee = world.link_index(&problem.end_effector)?;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"13\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"10\" y=\"20\" font-size=\"15\">{}</text>\n",
        2.0 * PANEL,
        PANEL + 90.0,
        caption
    );
    for (k, (axes, title)) in [
        ((0usize, 1usize), "top view: x right, y up"),
        ((0, 2), "side view: x right, z up"),
    ]
    .iter()
    .enumerate()
    {
        let flat = |p: &Vector3<f64>| (p[axes.0], p[axes.1]);
        let mut items = Vec::new();
        for o in &scene.obstacles {
            let pts = outline_points(&o.geometry.shape, &o.geometry.pose)
                .iter()
                .map(|p| flat(&p.coords))
                .collect();
            items.push(Item::Polygon(pts, o.name.clone()));
        }
        for f in problem
            .foliations
            .iter()
            .filter(|f| f.kind == FoliationKind::Placement)
        {
            for (k, p) in f.co_parameters.iter().enumerate() {
                // A dropped placement (the object collides there) is no place the object can be.
                if !f.is_dropped(k) {
                    items.push(Item::Dot(flat(&p.translation.vector), 3.0, "#444"));
                }
            }
        }
        for (i, s) in segments.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let f = problem.foliation(s.manifold.foliation);
            let g_inv = f.co_parameters[s.manifold.co_parameter].inverse();
            let (mut gripper, mut object) = (Vec::new(), Vec::new());
            for q in &s.waypoints {
                let t = world.link_pose(q, ee)?;
                gripper.push(flat(&t.translation.vector));
                if f.kind == FoliationKind::Grasp {
                    object.push(flat(&(t * g_inv).translation.vector));
                }
            }
            items.push(Item::Line(gripper, colour, 1.0, true));
            if !object.is_empty() {
                items.push(Item::Line(object, colour, 3.0, false));
            }
        }
        items.push(Item::Dot(flat(&Vector3::zeros()), 6.0, "black"));
        svg += &render(&items, k as f64 * PANEL, 30.0, title);
    }
    let mut y = PANEL + 50.0;
    svg += &format!("<text x=\"10\" y=\"{y}\">dashed: gripper path; thick: held object path; small circles: placements; big black circle: robot base; one colour per segment:</text>\n");
    y += 20.0;
    let mut x = 10.0;
    for (i, s) in segments.iter().enumerate() {
        let label = problem.manifold_name(s.manifold);
        svg += &format!(
            "<text x=\"{x}\" y=\"{y}\" fill=\"{}\">{}. {}</text>\n",
            COLOURS[i % COLOURS.len()],
            i + 1,
            label
        );
        x += 20.0 + 8.0 * label.len() as f64;
    }
    svg += "</svg>\n";
    Ok(svg)
}
