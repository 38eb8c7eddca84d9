//! Skins (which joints deform a mesh, and their bind matrices), meshes with per-vertex joint
//! influences, the skinning palette, and the deformers: rigid, linear blend, dual quaternion.

mod auto_weights;
mod bone_segments;
pub mod cor;
#[cfg(target_arch = "x86_64")]
mod cor_avx2;
#[cfg(target_arch = "x86_64")]
mod cor_avx512;
mod deform;
mod dual_quat;
#[cfg(target_arch = "x86_64")]
mod dual_quat_avx2;
#[cfg(target_arch = "x86_64")]
mod dual_quat_avx512;
mod heat_weights;
mod influences;
#[cfg(target_arch = "x86_64")]
mod lanes;
#[cfg(target_arch = "x86_64")]
mod lanes_avx2;
#[cfg(target_arch = "x86_64")]
mod lanes_avx512;
pub mod laplacian;
mod linear;
#[cfg(target_arch = "x86_64")]
mod linear_avx2;
#[cfg(target_arch = "x86_64")]
mod linear_avx512;
mod palette;
mod rigid;
mod visibility;

pub(crate) use auto_weights::segment_distance;
pub use auto_weights::{distance_weights, BoneSegment};
pub use bone_segments::{bind_segments, deforming_segments, used_entries};
pub use deform::{deform, Method, SkinningJob};
pub use heat_weights::{heat_weights, HeatOptions, HeatReport, HeatWeights};
pub use influences::Influences;
pub use palette::{palette, Skin};

use glam::Vec3;

/// A mesh primitive as loaded, with its influences if it is skinned.
#[derive(Clone, Debug)]
pub struct SkinnedMesh {
    /// Name of the node that instances the mesh (glTF) or a generated one.
    pub name: String,
    /// Skeleton joint (glTF node) that instances this mesh.
    pub node: usize,
    /// Index of the mesh and of the primitive inside it, in the file.
    pub mesh: usize,
    /// Index of the primitive inside the mesh, in the file.
    pub primitive: usize,
    /// Index into the asset's skins; `None` for a rigid mesh that follows `node`.
    pub skin: Option<usize>,
    /// Bind-pose positions and normals (normals may be empty when the file has none).
    pub positions: Vec<Vec3>,
    /// Bind-pose normals, one per position or none.
    pub normals: Vec<Vec3>,
    /// Triangle list indices (three per triangle).
    pub indices: Vec<u32>,
    /// Palette indices and weights, `width` per vertex; empty for a rigid mesh.
    pub influences: Influences,
}

impl SkinnedMesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
}
