//! Root-finding steps shared by the fits.

/// The step `x - x_next` of Halley's method for `f(x) = 0` given `f`, `f'`
/// and `f''` at `x`: `2 f f' / (2 f'^2 - f f'')`, or Newton's `f / f'`
/// where Halley's denominator is not positive (far from the root).
pub(crate) fn halley_step(f: f64, f1: f64, f2: f64) -> f64 {
    halley(f, f1, f2).0
}

/// [`halley_step`], and whether it is Halley's step (whose remaining error
/// is of order its size cubed, so that a bracketed solve may stop once such
/// a step is small) rather than Newton's.
pub(crate) fn halley(f: f64, f1: f64, f2: f64) -> (f64, bool) {
    let denom = 2.0 * f1 * f1 - f * f2;
    if denom > 0.0 {
        (2.0 * f * f1 / denom, true)
    } else {
        (f / f1, false)
    }
}
