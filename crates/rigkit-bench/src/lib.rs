//! rigkit's benchmarks, kept out of the library (not published): the performance workloads and
//! their scalar baselines ([`workloads`]), the targets ([`targets`]), ozz-animation as a same-run
//! anchor ([`ozz`]), ACL as the anchor of compressed clips ([`acl`]), running their harnesses
//! ([`harness`]), the IK table ([`ik`]) and the one timer ([`timer`]). The criterion benches under
//! `benches/` and `rigkit bench` both use them, so both measure the same.
#![warn(missing_docs)]

pub mod acl;
pub mod data;
pub mod harness;
pub mod ik;
pub mod ozz;
pub mod targets;
pub mod timer;
pub mod workloads;

pub use timer::{time_calls, Timing};
pub use workloads::{FkWorkload, LayersWorkload, SamplingWorkload, SkinningWorkload};
