//! Benchmarks of KesoAsmc.fmu through its C ABI (see the README): filled in by the next commit.
fn main() {}
