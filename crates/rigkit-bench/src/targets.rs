//! Issue 2's and 5's figures: the anchors (ozz-animation 0.16 measured on the development machine,
//! not in the run that prints them) and the targets. They live with the benchmarks, not in the
//! library: a ratio to them is a rough guide; the same-run anchors are the scalar baselines.

/// ozz SkinningJob, SSE2 build, million vertices per second (AVX2 build: 69).
pub const OZZ_SKINNING_MVPS: f64 = 67.0;
/// Linear blend skinning, one thread, million vertices per second, at least.
pub const LBS_MVPS: f64 = 100.0;
/// DQS time over LBS time, at most.
pub const DQS_OVER_LBS: f64 = 1.3;
/// Two threads over one, speed-up at least.
pub const TWO_THREAD_SPEEDUP: f64 = 1.7;
/// ozz LocalToModelJob, ns per joint.
pub const OZZ_FK_NS: f64 = 22.0;
/// Forward kinematics, ns per joint, at most.
pub const FK_NS: f64 = 20.0;
/// ozz SamplingJob, ns per joint (range 9–21; the middle).
pub const OZZ_SAMPLING_NS: f64 = 15.0;
/// Forward sampling of T+R+S, ns per joint, at most.
pub const SAMPLING_NS: f64 = 15.0;
/// Issue 5: 3-layer blend, ns per joint, at most.
pub const BLEND_NS: f64 = 10.0;
/// Issue 5: the whole 67-joint character frame, µs, at most.
pub const FRAME_US: f64 = 7.0;
/// ozz-animation's frame of that character on this machine, µs (measured 7.0–7.6).
pub const OZZ_FRAME_US: f64 = 7.3;
/// ozz-animation's `IKTwoBoneJob`, one solve, ns.
pub const OZZ_TWO_BONE_NS: f64 = 341.0;
