//! Motion matching and motion graphs over a database of recorded clips.
//!
//! [`Database`] (database.rs) resamples clips to one rate, mirrors them, adds a simulation bone
//! (the ground projection of the hips with a smoothed heading) as joint 0, and stores local
//! poses, world positions and velocities and foot contacts, in ranges that searches never cross;
//! rkm.rs reads and writes it as one `.rkm` file. features.rs computes Holden's 27-D matching
//! feature (or any [`FeatureSet`]) normalised per group; search.rs finds the nearest frame by
//! brute force (the oracle) or over two levels of bounding boxes; inertialize.rs decays the
//! offset of a transition with Holden's exact damped spring; controller.rs drives a character
//! from a stick or a path; graph.rs builds a Kovar motion graph.

pub mod controller;
pub mod database;
pub mod features;
pub mod graph;
pub mod inertialize;
pub mod mirror;
pub mod quality;
pub mod rkm;
pub mod search;
pub mod spring;

pub use controller::{Controller, ControllerSettings, Input, Matcher, RunReport, StepInfo};
pub use database::{BuildOptions, Database, Range, Roles};
pub use features::{FeatureSet, FeatureTerm, Features};
pub use inertialize::Inertializer;
pub use search::{BoxIndex, Match};
