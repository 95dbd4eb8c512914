//! Placeholder bench (disorder), being written.
fn main() {}
