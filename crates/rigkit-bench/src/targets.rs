//! Issue 2's and 5's targets. They live with the benchmarks, not in the library. Anchors are
//! never stored here: ozz-animation is timed in the same run by `rigkit bench core --ozz`
//! (`reference/ozz/`).

/// Linear blend skinning, one thread, million vertices per second, at least.
pub const LBS_MVPS: f64 = 100.0;
/// DQS time over LBS time, at most.
pub const DQS_OVER_LBS: f64 = 1.3;
/// Two threads over one, speed-up at least.
pub const TWO_THREAD_SPEEDUP: f64 = 1.7;
/// Forward kinematics, ns per joint, at most.
pub const FK_NS: f64 = 20.0;
/// Forward sampling of T+R+S, ns per joint, at most.
pub const SAMPLING_NS: f64 = 15.0;
/// Issue 5: 3-layer blend, ns per joint, at most.
pub const BLEND_NS: f64 = 10.0;
/// Issue 5: the whole 67-joint character frame, µs, at most.
pub const FRAME_US: f64 = 7.0;
