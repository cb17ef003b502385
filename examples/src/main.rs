//! Example programs (being written).
fn main() {}
