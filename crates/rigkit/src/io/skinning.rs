//! Skinning a whole asset in one call: pose → world matrices → each skin's palette → deform.

use glam::{Affine3A, Vec3};

use super::Asset;
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::pose::local_to_model;
use crate::skin::{deform, palette, Method};

/// The deformed vertices of one skinned primitive.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedOutput {
    /// Index into `asset.meshes`.
    pub mesh: usize,
    pub positions: Vec<Vec3>,
    /// Empty when the mesh has no normals.
    pub normals: Vec<Vec3>,
}

impl Asset {
    /// Deforms every skinned primitive (`skin: Some`) of the asset, in the order of `meshes`, for
    /// the local pose of the whole skeleton.
    ///
    /// Results are in world space as glTF defines skinning: joint world matrix × inverse bind
    /// matrix; the transform of the node that instances a skinned mesh is ignored.
    pub fn skin_meshes(
        &self,
        local_pose: &[Transform],
        method: Method,
    ) -> Result<Vec<SkinnedOutput>> {
        let mut world = vec![Affine3A::IDENTITY; self.skeleton.len()];
        local_to_model(&self.skeleton, local_pose, &mut world)?;
        let mut palettes: Vec<Option<Vec<Affine3A>>> = vec![None; self.skins.len()];
        let mut out = Vec::new();
        for (index, mesh) in self.meshes.iter().enumerate() {
            let Some(s) = mesh.skin else { continue };
            let element = || {
                format!(
                    "mesh {} primitive {} ('{}')",
                    mesh.mesh, mesh.primitive, mesh.name
                )
            };
            let skin = self.skins.get(s).ok_or_else(|| {
                Error::format(
                    &self.source,
                    element(),
                    format!("uses skin {s} of {}", self.skins.len()),
                )
            })?;
            let pal = match &mut palettes[s] {
                Some(p) => p,
                slot => {
                    let mut p = vec![Affine3A::IDENTITY; skin.len()];
                    palette(skin, &world, &mut p)?;
                    slot.insert(p)
                }
            };
            let mut positions = vec![Vec3::ZERO; mesh.positions.len()];
            let mut normals = vec![Vec3::ZERO; mesh.normals.len()];
            deform(
                method,
                pal,
                &mesh.influences,
                &mesh.positions,
                &mesh.normals,
                &mut positions,
                &mut normals,
            )
            .map_err(|e| Error::format(&self.source, element(), e.to_string()))?;
            out.push(SkinnedOutput {
                mesh: index,
                positions,
                normals,
            });
        }
        Ok(out)
    }
}
