//! Project tasks (packaging): filled in by the next commit.
fn main() {}
