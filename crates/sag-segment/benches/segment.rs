//! Benches of sag-segment (being written).
fn main() {}
