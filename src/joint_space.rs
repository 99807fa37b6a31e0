//! Distances in the joint space, defined once: the Euclidean distance between configurations,
//! the length of a path (the sum over its chords), and "the same configuration" (within 1e-6 per
//! joint).

/// Tolerance (per joint) within which two configurations are the same.
pub const SAME: f64 = 1e-6;

/// Euclidean distance between two configurations (over the shorter's joints).
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Sum of the Euclidean distances between consecutive waypoints (0 for fewer than two).
pub fn path_length(path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| distance(&w[0], &w[1])).sum()
}

/// Whether two configurations are equal within [`SAME`] per joint.
pub fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < SAME)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_and_sameness() {
        assert_eq!(distance(&[0.0, 0.0], &[3.0, 4.0]), 5.0);
        assert_eq!(
            path_length(&[vec![0.0, 0.0], vec![3.0, 4.0], vec![3.0, 5.0]]),
            6.0
        );
        assert_eq!(path_length(&[vec![1.0]]), 0.0);
        assert!(close(&[1.0, 2.0], &[1.0 + 5e-7, 2.0]));
        assert!(!close(&[1.0, 2.0], &[1.0 + 2e-6, 2.0]));
        assert!(!close(&[1.0], &[1.0, 2.0]));
    }
}
