//! Plant benchmarks (placeholder until the plant step exists).

fn main() {}
