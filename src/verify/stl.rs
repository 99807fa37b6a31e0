//! STL meshes (binary and ASCII) read in Rust for the verifier's parry shapes: the same files the
//! C++ world reads with `cpp/stl.cpp`, read a second time by other code.

use std::path::Path;

use super::VerifyError;
use crate::limits::{read_capped, MAX_MESH_BYTES, MAX_MESH_TRIANGLES};

fn fail(path: &Path, what: impl Into<String>) -> VerifyError {
    VerifyError::Model {
        file: path.display().to_string(),
        message: what.into(),
    }
}

/// The vertices of a mesh file, three per triangle, scaled per axis. At most
/// [`MAX_MESH_BYTES`] bytes and [`MAX_MESH_TRIANGLES`] triangles.
pub(crate) fn load(path: &Path, scale: [f64; 3]) -> Result<Vec<[f64; 3]>, VerifyError> {
    if scale.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(fail(path, "scale must be three finite positive numbers"));
    }
    let bytes = read_capped(path, MAX_MESH_BYTES).map_err(|e| fail(path, e.to_string()))?;
    let scaled = |v: [f64; 3]| [v[0] * scale[0], v[1] * scale[1], v[2] * scale[2]];
    // Binary: 80-byte header, a u32 count, 50 bytes per triangle; its size says so exactly.
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * count {
            if count as u64 > MAX_MESH_TRIANGLES {
                return Err(fail(
                    path,
                    format!("{count} triangles is beyond the limit (at most {MAX_MESH_TRIANGLES})"),
                ));
            }
            if count == 0 {
                return Err(fail(path, "binary STL with no triangles"));
            }
            let mut out = Vec::with_capacity(3 * count);
            for t in 0..count {
                for v in 0..3 {
                    let at = 84 + 50 * t + 12 + 12 * v;
                    let f = |k: usize| {
                        let b = &bytes[at + 4 * k..at + 4 * k + 4];
                        f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
                    };
                    let p = [f(0), f(1), f(2)];
                    if p.iter().any(|x| !x.is_finite()) {
                        return Err(fail(path, format!("triangle {t}: a vertex is not finite")));
                    }
                    out.push(scaled(p));
                }
            }
            return Ok(out);
        }
    }
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| fail(path, "neither a binary STL (size mismatch) nor ASCII text"))?;
    let mut words = text.split_whitespace();
    let mut out = Vec::new();
    while let Some(w) = words.next() {
        if w != "vertex" {
            continue;
        }
        let mut p = [0.0; 3];
        for x in &mut p {
            *x = words
                .next()
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    fail(
                        path,
                        "ASCII STL `vertex` not followed by three finite numbers",
                    )
                })?;
        }
        if out.len() as u64 >= 3 * MAX_MESH_TRIANGLES {
            return Err(fail(
                path,
                format!("more triangles than the limit (at most {MAX_MESH_TRIANGLES})"),
            ));
        }
        out.push(scaled(p));
    }
    if out.is_empty() || out.len() % 3 != 0 {
        return Err(fail(
            path,
            "ASCII STL without a whole number of triangles (expected `vertex x y z`, 3 per facet)",
        ));
    }
    Ok(out)
}
