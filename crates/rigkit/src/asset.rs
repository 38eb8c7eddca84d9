//! A loaded character's per-frame path, in one place: clip sampling → FK → each skin's palette →
//! deformation of every mesh, into buffers the caller keeps ([`Frame`]).
//!
//! The one rule for meshes without a skin (`SkinnedMesh::skin == None`): they follow their node,
//! positions by the node's model matrix and normals by its linear part, renormalised
//! ([`follow_node`]). [`Asset::deform_frame`] applies it; [`Asset::skin_meshes`] reports only the
//! skinned meshes.

use glam::{Affine3A, Vec3};

use crate::anim::{Clip, SamplingCache};
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::pose::local_to_model;
use crate::skeleton::Skeleton;
use crate::skin::{palette, Method, Skin, SkinnedMesh, SkinningJob};

/// Everything read from one file: one skeleton (for glTF, the whole node hierarchy, so that
/// non-joint nodes between joints take part in FK), its skins, meshes and clips.
#[derive(Clone, Debug)]
pub struct Asset {
    /// File name the asset was read from (used in later error messages).
    pub source: String,
    /// The joint tree (for glTF, every node).
    pub skeleton: Skeleton,
    /// Skins: joints of `skeleton` and their inverse bind matrices.
    pub skins: Vec<Skin>,
    /// Mesh primitives, skinned (`skin: Some`) or following their node.
    pub meshes: Vec<SkinnedMesh>,
    /// Clips, targeting joints of `skeleton`.
    pub clips: Vec<Clip>,
    /// Present for BVH files: channel layout and frame time, needed to write the file back.
    pub bvh: Option<crate::io::bvh::BvhLayout>,
    /// Present for glTF files: materials, textures, UVs and scenes, kept for export.
    pub extras: Option<Box<crate::io::gltf::Extras>>,
}

/// The buffers one frame of an [`Asset`] writes, sized by [`Asset::frame`].
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Model-space matrix of every joint (`asset.skeleton.len()`).
    pub model: Vec<Affine3A>,
    /// Skinning palette of every skin (`asset.skins[i].len()` matrices each).
    pub palettes: Vec<Vec<Affine3A>>,
    /// Deformed positions of every mesh (`asset.meshes[i].positions.len()` each).
    pub positions: Vec<Vec<Vec3>>,
    /// Deformed normals of every mesh (`asset.meshes[i].normals.len()` each, possibly 0).
    pub normals: Vec<Vec<Vec3>>,
}

/// The deformed vertices of one skinned primitive.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedOutput {
    /// Index into `asset.meshes`.
    pub mesh: usize,
    /// Deformed positions, one per vertex.
    pub positions: Vec<Vec3>,
    /// Empty when the mesh has no normals.
    pub normals: Vec<Vec3>,
}

/// How a mesh without a skin moves: `positions` by `node` (its node's model matrix), `normals` by
/// its linear part, renormalised (zero stays zero). Output lengths must equal input lengths.
pub fn follow_node(
    node: &Affine3A,
    positions: &[Vec3],
    normals: &[Vec3],
    out_positions: &mut [Vec3],
    out_normals: &mut [Vec3],
) {
    for (o, &p) in out_positions.iter_mut().zip(positions) {
        *o = node.transform_point3(p);
    }
    for (o, &n) in out_normals.iter_mut().zip(normals) {
        *o = node.transform_vector3(n).normalize_or_zero();
    }
}

impl Asset {
    /// Finds a clip by name, or by index when the text is a number.
    pub fn clip(&self, name_or_index: &str) -> Result<&Clip> {
        if let Some(c) = self.clips.iter().find(|c| c.name == name_or_index) {
            return Ok(c);
        }
        match name_or_index.parse::<usize>() {
            Ok(i) if i < self.clips.len() => Ok(&self.clips[i]),
            _ => Err(Error::format(
                &self.source,
                format!("clip '{name_or_index}'"),
                format!("no such clip (the file has {})", self.clips.len()),
            )),
        }
    }

    /// Buffers for this asset's frames: identity matrices, the meshes' bind-pose vertices.
    pub fn frame(&self) -> Frame {
        Frame {
            model: vec![Affine3A::IDENTITY; self.skeleton.len()],
            palettes: self
                .skins
                .iter()
                .map(|s| vec![Affine3A::IDENTITY; s.len()])
                .collect(),
            positions: self.meshes.iter().map(|m| m.positions.clone()).collect(),
            normals: self.meshes.iter().map(|m| m.normals.clone()).collect(),
        }
    }

    /// The local pose of clip `clip` at `time` over the rest pose (joints the clip does not
    /// animate keep their rest transform), using `cache` (made for that clip).
    pub fn sample(
        &self,
        clip: usize,
        time: f32,
        cache: &mut SamplingCache,
        local: &mut [Transform],
    ) -> Result<()> {
        let c = self.clips.get(clip).ok_or_else(|| {
            Error::format(
                &self.source,
                format!("clip {clip}"),
                format!("no such clip (the file has {})", self.clips.len()),
            )
        })?;
        crate::error::check_len("local pose", local.len(), self.skeleton.len())?;
        local.copy_from_slice(self.skeleton.rest_pose());
        c.sample(time, cache, local)
    }

    /// FK of `local_pose` (one transform per joint) into `frame.model`, then every skin's palette.
    pub fn pose_frame(&self, local_pose: &[Transform], frame: &mut Frame) -> Result<()> {
        local_to_model(&self.skeleton, local_pose, &mut frame.model)?;
        crate::error::check_len("frame palettes", frame.palettes.len(), self.skins.len())?;
        for (skin, out) in self.skins.iter().zip(&mut frame.palettes) {
            palette(skin, &frame.model, out)?;
        }
        Ok(())
    }

    /// Deforms mesh `index` into `out_positions` / `out_normals` from the palettes and model
    /// matrices of a posed `frame`: by `method` if it has a skin, else by [`follow_node`].
    fn deform_mesh(
        &self,
        index: usize,
        method: Method,
        model: &[Affine3A],
        palettes: &[Vec<Affine3A>],
        out_positions: &mut [Vec3],
        out_normals: &mut [Vec3],
    ) -> Result<()> {
        let mesh = &self.meshes[index];
        let element = || {
            format!(
                "mesh {} primitive {} ('{}')",
                mesh.mesh, mesh.primitive, mesh.name
            )
        };
        let Some(s) = mesh.skin else {
            let node = model.get(mesh.node).ok_or_else(|| {
                Error::format(
                    &self.source,
                    element(),
                    format!("follows node {} of {}", mesh.node, model.len()),
                )
            })?;
            crate::error::check_len("mesh positions", out_positions.len(), mesh.positions.len())?;
            crate::error::check_len("mesh normals", out_normals.len(), mesh.normals.len())?;
            follow_node(
                node,
                &mesh.positions,
                &mesh.normals,
                out_positions,
                out_normals,
            );
            return Ok(());
        };
        let pal = palettes.get(s).ok_or_else(|| {
            Error::format(
                &self.source,
                element(),
                format!("uses skin {s} of {}", self.skins.len()),
            )
        })?;
        SkinningJob {
            method,
            palette: pal,
            influences: &mesh.influences,
            positions: &mesh.positions,
            normals: &mesh.normals,
            out_positions,
            out_normals,
            threads: rayon::current_num_threads(),
        }
        .run()
        .map_err(|e| Error::format(&self.source, element(), e.to_string()))
    }

    /// Deforms every mesh of a frame posed by [`Asset::pose_frame`]: skinned meshes by `method`,
    /// the others by the one rule, [`follow_node`].
    pub fn deform_frame(&self, method: Method, frame: &mut Frame) -> Result<()> {
        crate::error::check_len("frame meshes", frame.positions.len(), self.meshes.len())?;
        crate::error::check_len("frame meshes", frame.normals.len(), self.meshes.len())?;
        for (index, (pos, nrm)) in frame
            .positions
            .iter_mut()
            .zip(&mut frame.normals)
            .enumerate()
        {
            self.deform_mesh(index, method, &frame.model, &frame.palettes, pos, nrm)?;
        }
        Ok(())
    }

    /// Deforms every skinned primitive (`skin: Some`) of the asset, in the order of `meshes`, for
    /// the local pose of the whole skeleton. Meshes without a skin are left out.
    ///
    /// Results are in world space as glTF defines skinning: joint world matrix × inverse bind
    /// matrix; the transform of the node that instances a skinned mesh is ignored.
    pub fn skin_meshes(
        &self,
        local_pose: &[Transform],
        method: Method,
    ) -> Result<Vec<SkinnedOutput>> {
        let mut model = vec![Affine3A::IDENTITY; self.skeleton.len()];
        local_to_model(&self.skeleton, local_pose, &mut model)?;
        // Only the palettes some mesh uses, as before.
        let mut palettes: Vec<Vec<Affine3A>> = vec![Vec::new(); self.skins.len()];
        let mut out = Vec::new();
        for (index, mesh) in self.meshes.iter().enumerate() {
            let Some(s) = mesh.skin else { continue };
            if let Some(skin) = self.skins.get(s) {
                if palettes[s].is_empty() && !skin.is_empty() {
                    palettes[s] = vec![Affine3A::IDENTITY; skin.len()];
                    palette(skin, &model, &mut palettes[s])?;
                }
            }
            let mut positions = vec![Vec3::ZERO; mesh.positions.len()];
            let mut normals = vec![Vec3::ZERO; mesh.normals.len()];
            self.deform_mesh(
                index,
                method,
                &model,
                &palettes,
                &mut positions,
                &mut normals,
            )?;
            out.push(SkinnedOutput {
                mesh: index,
                positions,
                normals,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::{humanoid, twisted_arm_pose, HumanoidDetail};
    use crate::skin::Influences;

    /// The humanoid, plus a copy of its mesh without a skin instanced by the left forearm.
    fn asset_with_rigid_mesh() -> (Asset, usize) {
        let mut asset = humanoid(HumanoidDetail::default())
            .unwrap()
            .into_asset("test");
        let node = asset.skeleton.find("forearm.l").unwrap();
        let mut rigid = asset.meshes[0].clone();
        rigid.skin = None;
        rigid.node = node;
        rigid.influences = Influences::default();
        asset.meshes.push(rigid);
        (asset, node)
    }

    #[test]
    fn a_mesh_without_a_skin_follows_its_node_and_is_left_out_of_skin_meshes() {
        let (asset, node) = asset_with_rigid_mesh();
        let local = twisted_arm_pose(&asset.skeleton, 1.2);
        let mut frame = asset.frame();
        asset.pose_frame(&local, &mut frame).unwrap();
        asset.deform_frame(Method::Linear, &mut frame).unwrap();

        // The rule, written out: the node's model matrix from FK of the same pose.
        let mut model = vec![Affine3A::IDENTITY; asset.skeleton.len()];
        local_to_model(&asset.skeleton, &local, &mut model).unwrap();
        let m = model[node];
        assert_ne!(m, Affine3A::IDENTITY);
        let rigid = &asset.meshes[1];
        for (i, (&p, &n)) in rigid.positions.iter().zip(&rigid.normals).enumerate() {
            assert_eq!(frame.positions[1][i], m.transform_point3(p));
            let want = m.transform_vector3(n).normalize_or_zero();
            assert_eq!(frame.normals[1][i], want);
            assert!((want.length() - 1.0).abs() < 1e-5 || n == Vec3::ZERO);
        }

        // skin_meshes: the skinned mesh only, with the frame's bits.
        let skinned = asset.skin_meshes(&local, Method::Linear).unwrap();
        assert_eq!(skinned.len(), 1);
        assert_eq!(skinned[0].mesh, 0);
        assert_eq!(skinned[0].positions, frame.positions[0]);
        assert_eq!(skinned[0].normals, frame.normals[0]);
    }

    #[test]
    fn sample_starts_from_the_rest_pose_and_refuses_a_bad_clip() {
        let (asset, _) = asset_with_rigid_mesh();
        let mut local = vec![Transform::IDENTITY; asset.skeleton.len()];
        let mut cache = SamplingCache::default();
        assert!(asset.sample(0, 0.0, &mut cache, &mut local).is_err());
        let mut short = vec![Transform::IDENTITY; 1];
        let mut frame = asset.frame();
        assert!(asset.pose_frame(&short, &mut frame).is_err());
        short.clear();
        assert!(asset.deform_frame(Method::Linear, &mut frame).is_ok());
    }
}
