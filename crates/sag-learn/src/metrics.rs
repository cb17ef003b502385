//! Agreement between two labellings of the same frames.

use std::collections::HashMap;
use std::hash::Hash;

use crate::LearnError;

/// The adjusted Rand index (Hubert and Arabie 1985) of two labellings of the
/// same items: 1 for identical partitions (whatever the label names), about 0
/// for independent ones, negative below chance. Empty or single-item input
/// gives 1. Labellings of different lengths are not of the same items: an
/// error, never a silent truncation.
pub fn adjusted_rand_index<A: Eq + Hash, B: Eq + Hash>(
    a: &[A],
    b: &[B],
) -> Result<f64, LearnError> {
    if a.len() != b.len() {
        return Err(LearnError::LengthMismatch {
            what: "labellings compared by the adjusted Rand index",
            left: a.len(),
            right: b.len(),
        });
    }
    let n = a.len();
    if n < 2 {
        return Ok(1.0);
    }
    let mut joint: HashMap<(&A, &B), u64> = HashMap::new();
    let mut ra: HashMap<&A, u64> = HashMap::new();
    let mut rb: HashMap<&B, u64> = HashMap::new();
    for (x, y) in a.iter().zip(b) {
        *joint.entry((x, y)).or_default() += 1;
        *ra.entry(x).or_default() += 1;
        *rb.entry(y).or_default() += 1;
    }
    let c2 = |k: u64| (k * k.saturating_sub(1)) as f64 / 2.0;
    let index: f64 = joint.values().map(|&k| c2(k)).sum();
    let sa: f64 = ra.values().map(|&k| c2(k)).sum();
    let sb: f64 = rb.values().map(|&k| c2(k)).sum();
    let expected = sa * sb / c2(n as u64);
    let max = 0.5 * (sa + sb);
    if (max - expected).abs() < 1e-12 {
        return Ok(if (index - expected).abs() < 1e-12 {
            1.0
        } else {
            0.0
        });
    }
    Ok((index - expected) / (max - expected))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn ari<A: Eq + Hash, B: Eq + Hash>(a: &[A], b: &[B]) -> f64 {
        adjusted_rand_index(a, b).unwrap()
    }

    #[test]
    fn different_lengths_are_an_error() {
        assert!(adjusted_rand_index(&[0, 0, 1], &[0, 0]).is_err());
    }

    #[test]
    fn known_values() {
        assert_eq!(ari(&[0, 0, 1, 1], &["a", "a", "b", "b"]), 1.0);
        assert_eq!(ari(&[0, 0, 1, 1], &[1, 1, 0, 0]), 1.0);
        // scikit-learn: adjusted_rand_score([0,0,1,1], [0,0,1,2]) = 0.5714285714
        assert!((ari(&[0, 0, 1, 1], &[0, 0, 1, 2]) - 0.571_428_571_428_571_4).abs() < 1e-12);
        // By hand: index 2, expected 36/15, max 6: (2 - 2.4) / (6 - 2.4) = -1/9 (below chance).
        assert!((ari(&[0, 0, 0, 1, 1, 1], &[0, 1, 0, 1, 0, 1]) + 1.0 / 9.0).abs() < 1e-12);
        // One cluster against many: 0.
        assert_eq!(ari(&[0, 0, 0, 0], &[0, 1, 2, 3]), 0.0);
    }
}
