//! Empty: exists so that the `[build-dependencies]` pins of the proc-macros' syn take part in
//! feature resolution.
fn main() {}
