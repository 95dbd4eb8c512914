//! Placeholder bench (design), being written.
fn main() {}
