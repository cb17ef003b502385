//! Angles on the circle.

use std::f64::consts::{PI, TAU};

/// Wraps an angle into `(-pi, pi]`. Non-finite input is returned unchanged.
pub fn wrap_angle(x: f64) -> f64 {
    if !x.is_finite() {
        return x;
    }
    if x > -PI && x <= PI {
        return x;
    }
    let r = x.rem_euclid(TAU); // [0, 2 pi)
    if r > PI { r - TAU } else { r }
}

/// The signed difference `a - b` wrapped into `(-pi, pi]`.
pub fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_angle(a - b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(TAU + 0.25) - 0.25).abs() < 1e-15);
        assert!((wrap_angle(-TAU - 0.25) + 0.25).abs() < 1e-15);
        assert_eq!(wrap_angle(0.5), 0.5);
        assert!(wrap_angle(f64::NAN).is_nan());
    }

    #[test]
    fn difference_is_shortest_way_round() {
        assert!((angle_diff(PI - 0.1, -PI + 0.1) + 0.2).abs() < 1e-12);
    }
}
