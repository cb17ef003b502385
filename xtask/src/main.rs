//! Project chores (being written).
fn main() {}
