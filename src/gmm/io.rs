//! The `foliated-gmm` file format (JSON), version 1.
//!
//! ```text
//! {
//!   "format": "foliated-gmm",          // required, exactly this string
//!   "version": 1,                       // required; this build reads version 1 only
//!   "robot": "fetch",                   // robot name, non-empty
//!   "joints": ["shoulder_pan_joint", …],// d joint names, the order of every vector below
//!   "components": [                     // K ≥ 1 components, weights summing to 1 (±1e-6)
//!     {"weight": 0.012,                 // ≥ 0
//!      "mean": [q1, …, qd],             // d finite numbers
//!      "covariance": [[…d…], …d rows…]} // d×d, symmetric positive definite
//!   ],
//!   "edges": [                          // roadmap edges, possibly empty
//!     {"a": 0, "b": 3, "count": 12, "mean_distance": 0.41}   // 0 ≤ a < b < K
//!   ],
//!   "meta": {"method": "dp", "components_requested": 91, "seed": 0, …}  // optional, see FitMeta
//! }
//! ```
//!
//! Unknown keys are rejected (a typo must not silently drop data); a change of layout bumps
//! `version`. Cholesky factors and log-normalisers are not stored; they are recomputed at
//! load. Numbers are written in shortest round-trip form. serde_json's default parser is
//! not correctly rounded: about 15% of values come back 1–2 ulp off (a relative 4e-16,
//! harmless for a model); with serde_json's `float_roundtrip` feature enabled the round
//! trip is bit-exact.

use std::path::Path;

use serde_json::{Map, Value};

use super::{Component, ComponentId, Edge, FitMeta, Gmm, GmmError, MAX_DOF};

/// Value of the `"format"` key.
pub const FORMAT: &str = "foliated-gmm";
/// The file-format version this build writes and reads.
pub const VERSION: u64 = 1;

/// On-disk layout, in the key order written (serde keeps struct field order).
#[derive(serde::Serialize)]
struct FileOut<'a> {
    format: &'static str,
    version: u64,
    robot: &'a str,
    joints: &'a [String],
    components: Vec<ComponentOut<'a>>,
    edges: Vec<EdgeOut>,
    meta: &'a FitMeta,
}

#[derive(serde::Serialize)]
struct ComponentOut<'a> {
    weight: f64,
    mean: &'a [f64],
    covariance: Vec<&'a [f64]>,
}

#[derive(serde::Serialize)]
struct EdgeOut {
    a: usize,
    b: usize,
    count: u64,
    mean_distance: f64,
}

/// Serialises `gmm` as a pretty-printed `foliated-gmm` version-1 JSON document (keys in
/// the order of the module docs, one trailing newline).
pub fn to_string(gmm: &Gmm) -> String {
    let d = gmm.dof().max(1);
    let doc = FileOut {
        format: FORMAT,
        version: VERSION,
        robot: &gmm.robot,
        joints: &gmm.joints,
        components: gmm
            .components
            .iter()
            .map(|c| ComponentOut {
                weight: c.weight,
                mean: &c.mean,
                covariance: c.covariance.chunks(d).collect(),
            })
            .collect(),
        edges: gmm
            .edges
            .iter()
            .map(|e| EdgeOut {
                a: e.a.0,
                b: e.b.0,
                count: e.count,
                mean_distance: e.mean_distance,
            })
            .collect(),
        meta: &gmm.meta,
    };
    // Serialising plain structs of strings and numbers cannot fail.
    let mut s = serde_json::to_string_pretty(&doc).unwrap_or_default();
    s.push('\n');
    s
}

/// Writes `gmm` to `path` (via a temporary file in the same folder, then a rename, so a
/// crash never leaves a truncated model behind).
///
/// # Returns
/// [`GmmError::Io`] when the file cannot be written.
pub fn save(gmm: &Gmm, path: impl AsRef<Path>) -> Result<(), GmmError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let io = |source| GmmError::Io {
        file: file.clone(),
        action: "write",
        source,
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    std::fs::write(&tmp, to_string(gmm)).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// Reads a model from `path` (see the module docs for the format).
///
/// # Returns
/// [`GmmError::Io`] (unreadable), [`GmmError::Truncated`] (the document ends early),
/// [`GmmError::Json`] (not JSON), [`GmmError::Version`], or [`GmmError::Field`] naming the
/// first bad field (missing, wrong type, wrong dimension, covariance not positive definite,
/// weights negative or not summing to 1, edge index out of range).
pub fn load(path: impl AsRef<Path>) -> Result<Gmm, GmmError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let bytes = match crate::limits::read_capped(path, crate::limits::MAX_DATA_FILE_BYTES) {
        Ok(b) => b,
        Err(crate::limits::ReadError::Limit(l)) => return Err(GmmError::Limit(l)),
        Err(crate::limits::ReadError::Io { message, .. }) => {
            return Err(GmmError::Io {
                file,
                action: "read",
                source: std::io::Error::other(message),
            });
        }
    };
    parse(&bytes, &file)
}

/// [`load`], then checks that the model is for `robot` with exactly `joints` in this order.
///
/// # Returns
/// [`GmmError::RobotMismatch`] or [`GmmError::JointMismatch`] on a mismatch; otherwise as
/// [`load`].
pub fn load_for<S: AsRef<str>>(
    path: impl AsRef<Path>,
    robot: &str,
    joints: &[S],
) -> Result<Gmm, GmmError> {
    let path = path.as_ref();
    let g = load(path)?;
    check_for(&g, &path.display().to_string(), robot, joints)?;
    Ok(g)
}

/// Parses a model from JSON text; `file` is the name used in error messages (e.g.
/// `"<test>"`).
pub fn from_str(text: &str, file: &str) -> Result<Gmm, GmmError> {
    parse(text.as_bytes(), file)
}

fn check_for<S: AsRef<str>>(
    g: &Gmm,
    file: &str,
    robot: &str,
    joints: &[S],
) -> Result<(), GmmError> {
    if g.robot != robot {
        return Err(GmmError::RobotMismatch {
            file: file.into(),
            expected: robot.into(),
            found: g.robot.clone(),
        });
    }
    if g.joints.len() != joints.len() || g.joints.iter().zip(joints).any(|(a, b)| a != b.as_ref()) {
        return Err(GmmError::JointMismatch {
            file: file.into(),
            expected: joints.iter().map(|s| s.as_ref().to_string()).collect(),
            found: g.joints.clone(),
        });
    }
    Ok(())
}

fn parse(bytes: &[u8], file: &str) -> Result<Gmm, GmmError> {
    let doc: Value = serde_json::from_slice(bytes).map_err(|e| {
        if e.classify() == serde_json::error::Category::Eof {
            GmmError::Truncated {
                file: file.into(),
                line: e.line(),
                column: e.column(),
            }
        } else {
            GmmError::Json {
                file: file.into(),
                line: e.line(),
                column: e.column(),
                message: e.to_string().replace('\n', "\\n").replace('\r', "\\r"),
            }
        }
    })?;
    let p = Parser { file };
    let top = p.obj(&doc, "(top level)")?;
    match top.get("format") {
        Some(Value::String(s)) if s == FORMAT => {}
        other => {
            return Err(p.err("format", format!("\"{FORMAT}\""), describe(other)));
        }
    }
    match top.get("version") {
        Some(v) if v.as_u64() == Some(VERSION) => {}
        other => {
            return Err(GmmError::Version {
                file: file.into(),
                found: describe(other),
                expected: VERSION,
            })
        }
    }
    p.known_keys(
        top,
        &[
            "format",
            "version",
            "robot",
            "joints",
            "components",
            "edges",
            "meta",
        ],
        "",
    )?;
    let robot = p.string(p.get(top, "robot", "", "a robot name")?, "robot")?;
    let joints_v = p.array(
        p.get(top, "joints", "", "an array of joint names")?,
        "joints",
    )?;
    let joints: Vec<String> = joints_v
        .iter()
        .enumerate()
        .map(|(i, v)| p.string(v, &format!("joints[{i}]")))
        .collect::<Result<_, _>>()?;
    let d = joints.len();
    if d == 0 || d > MAX_DOF {
        return Err(p.err(
            "joints",
            format!("between 1 and {MAX_DOF} joint names"),
            format!("{d} names"),
        ));
    }
    let comps_v = p.array(
        p.get(top, "components", "", "an array of components")?,
        "components",
    )?;
    crate::limits::at_most(
        file,
        "components",
        comps_v.len(),
        crate::limits::MAX_GMM_COMPONENTS,
    )?;
    let mut components = Vec::with_capacity(comps_v.len());
    for (k, cv) in comps_v.iter().enumerate() {
        let path = format!("components[{k}]");
        let c = p.obj(cv, &path)?;
        p.known_keys(c, &["weight", "mean", "covariance"], &path)?;
        let weight = p.number(
            p.get(c, "weight", &path, "a weight")?,
            &format!("{path}.weight"),
        )?;
        let mean = p.vector(
            p.get(c, "mean", &path, "the mean")?,
            &format!("{path}.mean"),
            d,
        )?;
        let cov_path = format!("{path}.covariance");
        let rows = p.array(p.get(c, "covariance", &path, "the covariance")?, &cov_path)?;
        if rows.len() != d {
            return Err(p.err(
                &cov_path,
                format!("{d} rows of {d} numbers ({d}x{d}, one row per joint)"),
                format!("{} rows", rows.len()),
            ));
        }
        let mut cov = Vec::with_capacity(d * d);
        for (i, r) in rows.iter().enumerate() {
            cov.extend(p.vector(r, &format!("{cov_path}[{i}]"), d)?);
        }
        let comp =
            Component::new(weight, mean, cov).map_err(|e| p.model(e, &format!("{path}.")))?;
        components.push(comp);
    }
    let edges_v = p.array(p.get(top, "edges", "", "an array of edges")?, "edges")?;
    crate::limits::at_most(file, "edges", edges_v.len(), crate::limits::MAX_GMM_EDGES)?;
    let mut edges = Vec::with_capacity(edges_v.len());
    for (i, ev) in edges_v.iter().enumerate() {
        let path = format!("edges[{i}]");
        let e = p.obj(ev, &path)?;
        p.known_keys(e, &["a", "b", "count", "mean_distance"], &path)?;
        let index = |key: &str| -> Result<usize, GmmError> {
            let f = format!("{path}.{key}");
            let v = p.uint(p.get(e, key, &path, "a component index")?, &f)?;
            usize::try_from(v).map_err(|_| p.err(&f, "a component index", v.to_string()))
        };
        let (a, b) = (index("a")?, index("b")?);
        let count = p.uint(
            p.get(e, "count", &path, "a count")?,
            &format!("{path}.count"),
        )?;
        let mean_distance = p.number(
            p.get(e, "mean_distance", &path, "a distance")?,
            &format!("{path}.mean_distance"),
        )?;
        edges.push(Edge {
            a: ComponentId(a),
            b: ComponentId(b),
            count,
            mean_distance,
        });
    }
    let meta = match top.get("meta") {
        None => FitMeta::default(),
        Some(m) => serde_json::from_value::<FitMeta>(m.clone()).map_err(|e| {
            p.err(
                "meta",
                "a meta object with the FitMeta fields",
                e.to_string(),
            )
        })?,
    };
    Gmm::new(robot, joints, components, edges, meta).map_err(|e| p.model(e, ""))
}

/// Short description of a JSON value for "found …" in messages.
fn describe(v: Option<&Value>) -> String {
    match v {
        None => "nothing (the key is missing)".into(),
        Some(Value::Null) => "null".into(),
        Some(Value::Bool(b)) => b.to_string(),
        Some(Value::Number(n)) => n.to_string(),
        Some(Value::String(s)) => {
            let short: String = s.chars().take(40).collect();
            format!("the string \"{short}\"")
        }
        Some(Value::Array(a)) => format!("an array of {} values", a.len()),
        Some(Value::Object(_)) => "an object".into(),
    }
}

struct Parser<'a> {
    file: &'a str,
}

impl Parser<'_> {
    fn err(&self, field: &str, expected: impl Into<String>, found: impl Into<String>) -> GmmError {
        GmmError::Field {
            file: self.file.into(),
            field: field.into(),
            expected: expected.into(),
            found: found.into(),
        }
    }

    /// Turns a model-check error into a file error, prefixing the field path.
    fn model(&self, e: GmmError, prefix: &str) -> GmmError {
        match e {
            GmmError::Model {
                field,
                expected,
                found,
            } => self.err(&format!("{prefix}{field}"), expected, found),
            other => other,
        }
    }

    fn obj<'v>(&self, v: &'v Value, path: &str) -> Result<&'v Map<String, Value>, GmmError> {
        v.as_object()
            .ok_or_else(|| self.err(path, "a JSON object", describe(Some(v))))
    }

    fn get<'v>(
        &self,
        o: &'v Map<String, Value>,
        key: &str,
        parent: &str,
        expected: &str,
    ) -> Result<&'v Value, GmmError> {
        let path = if parent.is_empty() {
            key.to_string()
        } else {
            format!("{parent}.{key}")
        };
        o.get(key)
            .ok_or_else(|| self.err(&path, expected, describe(None)))
    }

    fn known_keys(
        &self,
        o: &Map<String, Value>,
        allowed: &[&str],
        parent: &str,
    ) -> Result<(), GmmError> {
        for key in o.keys() {
            if !allowed.contains(&key.as_str()) {
                let path = if parent.is_empty() {
                    key.clone()
                } else {
                    format!("{parent}.{key}")
                };
                return Err(self.err(
                    &path,
                    format!("only the keys {allowed:?}"),
                    "an unknown key",
                ));
            }
        }
        Ok(())
    }

    fn string(&self, v: &Value, path: &str) -> Result<String, GmmError> {
        match v.as_str() {
            Some(s) if !s.is_empty() => Ok(s.to_string()),
            _ => Err(self.err(path, "a non-empty string", describe(Some(v)))),
        }
    }

    fn array<'v>(&self, v: &'v Value, path: &str) -> Result<&'v Vec<Value>, GmmError> {
        v.as_array()
            .ok_or_else(|| self.err(path, "an array", describe(Some(v))))
    }

    fn number(&self, v: &Value, path: &str) -> Result<f64, GmmError> {
        match v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.err(path, "a finite number", describe(Some(v)))),
        }
    }

    fn uint(&self, v: &Value, path: &str) -> Result<u64, GmmError> {
        v.as_u64()
            .ok_or_else(|| self.err(path, "a non-negative integer", describe(Some(v))))
    }

    fn vector(&self, v: &Value, path: &str, d: usize) -> Result<Vec<f64>, GmmError> {
        let a = self.array(v, path)?;
        if a.len() != d {
            return Err(self.err(
                path,
                format!("{d} numbers, one per joint"),
                format!("{} values", a.len()),
            ));
        }
        a.iter()
            .enumerate()
            .map(|(i, x)| self.number(x, &format!("{path}[{i}]")))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn describe_is_short() {
        assert_eq!(describe(None), "nothing (the key is missing)");
        let long = Value::String("x".repeat(100));
        assert!(describe(Some(&long)).len() < 70);
    }

    #[test]
    fn minimal_document_parses() {
        let text = r#"{"format":"foliated-gmm","version":1,"robot":"r","joints":["a"],
            "components":[{"weight":1.0,"mean":[0.5],"covariance":[[2.0]]}],"edges":[]}"#;
        let g = from_str(text, "<t>").unwrap();
        assert_eq!(g.components[0].mean, vec![0.5]);
        assert_eq!(g.meta, FitMeta::default());
    }

    #[test]
    fn unknown_key_is_named() {
        let text = r#"{"format":"foliated-gmm","version":1,"robot":"r","joints":["a"],
            "components":[{"weight":1.0,"mean":[0.5],"covariance":[[2.0]],"colour":1}],"edges":[]}"#;
        let e = from_str(text, "<t>").unwrap_err().to_string();
        assert!(e.contains("components[0].colour"), "{e}");
    }
}
