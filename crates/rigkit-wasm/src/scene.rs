//! One character for the viewer: the asset, its playback (`rigkit::anim::Playback`: clip,
//! clock, crossfade and hand-over), the IK chain being dragged, the line of action and the
//! principles applied to the clips (`crate::expressive`), and the buffers FK and skinning write
//! every frame.
//!
//! A frame from JavaScript: `advance(dt)`, `evaluate()` (sample and blend into the local pose),
//! optionally `solve_line_of_action()` and `solve_ik(...)`, then `skin(method)` (FK, palettes,
//! deformation), then read `positions(m)`, `normals(m)` and `joint_positions()`.

use glam::{Affine3A, Mat4, Vec3};
use rigkit::anim::{blend, Contribution, CrossfadeOptions, Easing, Layer, Playback, SamplingCache};
use rigkit::asset::{Asset, Frame};
use rigkit::ik::{self, Chain, Settings, Solver, Target};
use rigkit::io::{bvh, gltf};
use rigkit::procedural::{humanoid, twisted_arm_pose, Cylinder, HumanoidDetail};
use rigkit::skin::{Influences, Method};
use rigkit::{Error, Transform};
use wasm_bindgen::prelude::*;

use crate::{js, Files};

#[wasm_bindgen]
pub struct Scene {
    pub(crate) asset: Asset,
    pub(crate) caches: Vec<SamplingCache>,
    /// The pose used where no clip animates: the rest pose, or the twisted-arm pose.
    base: Vec<Transform>,
    pub(crate) local: Vec<Transform>,
    /// The incoming clip's pose during a crossfade, and the blend of the two.
    incoming: Vec<Transform>,
    blended: Vec<Transform>,
    /// FK matrices, palettes and deformed meshes, written by `rigkit::Asset`'s frame path.
    pub(crate) frame: Frame,
    playback: Playback,
    /// What `playback` says to sample this frame.
    contributions: Vec<Contribution>,
    /// The last IK chain, kept while the same root and end are dragged.
    chain: Option<(usize, usize, Chain)>,
    /// The stroke the chain is posed to, and the principles applied to the clips.
    pub(crate) expressive: crate::expressive::State,
    /// Centres of rotation of each mesh, computed the first time CoR skins it (`crate::weights`).
    pub(crate) cor_centres: Vec<Option<Vec<Vec3>>>,
}

impl Scene {
    fn new(asset: Asset) -> Scene {
        let rest = asset.skeleton.rest_pose().to_vec();
        Scene {
            caches: asset.clips.iter().map(SamplingCache::new).collect(),
            local: rest.clone(),
            incoming: rest.clone(),
            blended: rest.clone(),
            base: rest,
            frame: asset.frame(),
            playback: Playback::new(&asset.clips),
            contributions: Vec::with_capacity(2),
            chain: None,
            expressive: crate::expressive::State::new(asset.clips.len()),
            cor_centres: vec![None; asset.meshes.len()],
            asset,
        }
    }

    pub(crate) fn check_mesh(&self, mesh: usize) -> Result<(), JsError> {
        if mesh < self.asset.meshes.len() {
            Ok(())
        } else {
            Err(js(Error::invalid(
                format!("mesh {mesh}"),
                format!("the asset has {} meshes", self.asset.meshes.len()),
            )))
        }
    }
}

fn flatten(v: &[Vec3]) -> Vec<f32> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

#[wasm_bindgen]
impl Scene {
    /// Loads glTF/GLB or BVH bytes, chosen by the file name's extension; the buffers a `.gltf`
    /// names by URI are looked up by name in `others` (the files opened with it). `bvh_scale`
    /// multiplies BVH offsets (e.g. 0.01 for centimetres, 0.0254/0.45 for CMU's units).
    pub fn load(
        bytes: &[u8],
        name: &str,
        bvh_scale: f32,
        others: &Files,
    ) -> Result<Scene, JsError> {
        let lower = name.to_ascii_lowercase();
        let asset = if lower.ends_with(".bvh") {
            let text = std::str::from_utf8(bytes)
                .map_err(|e| js(Error::format(name, "file", format!("not UTF-8 text: {e}"))))?;
            bvh::parse(text, name, bvh_scale)
        } else if lower.ends_with(".glb") || lower.ends_with(".gltf") {
            gltf::load_slice_with_files(bytes, name, others.as_slice())
        } else {
            Err(Error::format(
                name,
                "file name",
                "unknown extension (expected .gltf, .glb or .bvh)",
            ))
        };
        Ok(Scene::new(asset.map_err(js)?))
    }

    /// Replaces every clip by its compressed form within `precision` at `shell_distance` (the
    /// skeleton's units: metres for glTF), played from then on without its keys (what
    /// `rigkit --clip-error` loads). Returns the clips' bytes after.
    pub fn compress_clips(
        &mut self,
        precision: f32,
        shell_distance: f32,
    ) -> Result<usize, JsError> {
        let options = rigkit::anim::CompressOptions {
            precision,
            shell_distance,
            sample_rate: None,
        };
        rigkit::io::ClipStorage::Compressed(options)
            .store_all(&mut self.asset)
            .map_err(js)?;
        self.caches = self.asset.clips.iter().map(SamplingCache::new).collect();
        self.playback = Playback::new(&self.asset.clips);
        Ok(self.asset.clips.iter().map(|c| c.byte_size()).sum())
    }

    /// The procedural humanoid with its left arm raised and the forearm twisted by `twist`
    /// radians: where LBS collapses and DQS keeps the volume.
    pub fn twisted_arm(twist: f32) -> Result<Scene, JsError> {
        let c = humanoid(HumanoidDetail::default()).map_err(js)?;
        let mut scene = Scene::new(c.into_asset("twisted arm"));
        scene.set_twist(twist);
        Ok(scene)
    }

    /// A tube of `rings × 256` vertices along `bones` bones with four influences per vertex
    /// (each vertex weighs the four bones nearest its height): the skinning benchmark mesh.
    pub fn tube(rings: usize, bones: usize) -> Result<Scene, JsError> {
        let shape = Cylinder {
            rings,
            segments: 256,
            radius: 0.25,
            length: bones as f32 * 0.5,
            bones,
        };
        let mut asset = shape.asset().map_err(js)?;
        let mesh = &mut asset.meshes[0];
        let (mut joints, mut weights) = (Vec::new(), Vec::new());
        let top = bones.saturating_sub(1) as i64;
        for p in &mesh.positions {
            let t = p.y / shape.length * bones as f32 - 0.5;
            let first = t.floor() as i64 - 1;
            for b in first..first + 4 {
                joints.push(b.clamp(0, top) as u16);
                weights.push((2.0 - (t - b as f32).abs()).max(0.01));
            }
        }
        mesh.influences = Influences::new(4, joints, weights, bones).map_err(js)?;
        let mut scene = Scene::new(asset);
        if let Ok(pose) = shape.bend_twist_pose(0.6, 1.2) {
            scene.base = pose;
        }
        Ok(scene)
    }

    /// For the twisted-arm scene: the forearm twist (radians). A no-op on other skeletons.
    pub fn set_twist(&mut self, twist: f32) {
        self.base = twisted_arm_pose(&self.asset.skeleton, twist);
    }

    pub fn source(&self) -> String {
        self.asset.source.clone()
    }

    pub fn joint_count(&self) -> usize {
        self.asset.skeleton.len()
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.asset.skeleton.names().to_vec()
    }

    /// Parent of each joint, -1 for roots (parents come first).
    pub fn parents(&self) -> Vec<i32> {
        self.asset
            .skeleton
            .parents()
            .iter()
            .map(|&p| if p == u32::MAX { -1 } else { p as i32 })
            .collect()
    }

    /// Whether joint `j` is used by a skin (glTF skeletons hold every node; BVH's are all joints).
    pub fn joint_is_bone(&self, j: usize) -> bool {
        self.asset.skins.is_empty()
            || self
                .asset
                .skins
                .iter()
                .any(|s| s.joints.contains(&(j as u32)))
    }

    pub fn clip_names(&self) -> Vec<String> {
        self.asset.clips.iter().map(|c| c.name.clone()).collect()
    }

    pub fn clip_start(&self, clip: usize) -> f32 {
        self.asset.clips.get(clip).map_or(0.0, |c| c.start())
    }

    pub fn clip_duration(&self, clip: usize) -> f32 {
        self.asset.clips.get(clip).map_or(0.0, |c| c.duration())
    }

    pub fn mesh_count(&self) -> usize {
        self.asset.meshes.len()
    }

    pub fn mesh_name(&self, mesh: usize) -> String {
        self.asset
            .meshes
            .get(mesh)
            .map_or(String::new(), |m| m.name.clone())
    }

    pub fn mesh_indices(&self, mesh: usize) -> Result<Vec<u32>, JsError> {
        self.check_mesh(mesh)?;
        Ok(self.asset.meshes[mesh].indices.clone())
    }

    pub fn mesh_is_skinned(&self, mesh: usize) -> bool {
        self.asset
            .meshes
            .get(mesh)
            .is_some_and(|m| m.skin.is_some())
    }

    /// Vertices over all meshes.
    pub fn vertex_count(&self) -> usize {
        self.asset.meshes.iter().map(|m| m.vertex_count()).sum()
    }

    /// Plays `clip` from its start, or the base pose for a negative index.
    pub fn play(&mut self, clip: i32) -> Result<(), JsError> {
        let clip = usize::try_from(clip).ok();
        self.playback.play(&self.asset.clips, clip).map_err(js)
    }

    /// The playing clip, -1 for none.
    pub fn clip(&self) -> i32 {
        self.playback.clip().map_or(-1, |c| c as i32)
    }

    pub fn set_loop(&mut self, looping: bool) {
        self.playback.set_looping(looping);
    }

    /// Scrubs the playing clip to `time` (seconds on the clip's axis); ends any crossfade.
    pub fn set_time(&mut self, time: f32) {
        self.playback.seek(time as f64);
    }

    /// Sample time of the playing clip (wrapped when looping, clamped otherwise).
    pub fn time(&self) -> f32 {
        self.playback.time()
    }

    /// Starts blending from the playing clip to `clip` over `duration` seconds (linear weight;
    /// the incoming clip starts at its beginning). Without a playing clip, just plays it.
    pub fn crossfade_to(&mut self, clip: usize, duration: f32) -> Result<(), JsError> {
        let options = CrossfadeOptions {
            duration,
            sync: false,
            warp: false,
            easing: Easing::Linear,
        };
        self.playback
            .crossfade_to(&self.asset.clips, clip, options)
            .map_err(js)
    }

    /// The incoming clip's weight, 0 when no crossfade runs.
    pub fn fade_weight(&self) -> f32 {
        self.playback.fade().map_or(0.0, |(_, w)| w)
    }

    /// The clip being faded in, -1 for none.
    pub fn fade_target(&self) -> i32 {
        self.playback.fade().map_or(-1, |(c, _)| c as i32)
    }

    /// Advances playback by `dt` seconds (the caller multiplies by the speed).
    pub fn advance(&mut self, dt: f32) {
        self.playback.advance(dt);
    }

    /// Samples the playing clip (and the incoming one, blended) into the local pose.
    pub fn evaluate(&mut self) -> Result<(), JsError> {
        self.local.copy_from_slice(&self.base);
        self.playback.contributions(&mut self.contributions);
        for k in 0..self.contributions.len() {
            self.principled_clip(self.contributions[k].clip)?;
        }
        let clips = &self.asset.clips;
        let Some(&first) = self.contributions.first() else {
            return Ok(());
        };
        clips[first.clip]
            .sample(first.time, &mut self.caches[first.clip], &mut self.local)
            .map_err(js)?;
        if let Some(&second) = self.contributions.get(1) {
            self.incoming.copy_from_slice(&self.base);
            clips[second.clip]
                .sample(
                    second.time,
                    &mut self.caches[second.clip],
                    &mut self.incoming,
                )
                .map_err(js)?;
            let layers = [
                Layer::new(&self.local, first.weight),
                Layer::new(&self.incoming, second.weight),
            ];
            blend(
                self.asset.skeleton.rest_pose(),
                &layers,
                0.0,
                &mut self.blended,
            )
            .map_err(js)?;
            std::mem::swap(&mut self.local, &mut self.blended);
        }
        Ok(())
    }

    /// Solves the chain from joint `root` down to joint `end` toward the model-space `target`
    /// (`[x, y, z]`) on the current local pose with `solver` (`two-bone`, `ccd`, `fabrik`, `jt`,
    /// `pinv`, `dls`, `sdls`). Returns `[iterations, error, reached (0/1)]`.
    pub fn solve_ik(
        &mut self,
        root: usize,
        end: usize,
        solver: &str,
        target: &[f32],
    ) -> Result<Vec<f32>, JsError> {
        let solver: Solver = solver.parse().map_err(js)?;
        let &[x, y, z] = target else {
            return Err(js(Error::invalid(
                "IK target",
                format!("needs 3 numbers, got {}", target.len()),
            )));
        };
        let chain = match self.chain.take() {
            Some((r, e, chain)) if r == root && e == end => chain,
            _ => Chain::new(&self.asset.skeleton, root, end).map_err(js)?,
        };
        let chain = &mut self.chain.insert((root, end, chain)).2;
        let target = Target::position(Vec3::new(x, y, z));
        let report = ik::solve(
            chain,
            &self.asset.skeleton,
            &mut self.local,
            &target,
            solver,
            &Settings::default(),
        )
        .map_err(js)?;
        Ok(vec![
            report.iterations as f32,
            report.error,
            if report.reached { 1.0 } else { 0.0 },
        ])
    }

    /// FK and the skinning palettes of the current local pose, without deforming: what drawing
    /// with skinning on the GPU needs (see [`Scene::palette`]).
    pub fn pose(&mut self) -> Result<(), JsError> {
        self.asset
            .pose_frame(&self.local, &mut self.frame)
            .map_err(js)
    }

    /// [`Scene::pose`], then every mesh deformed by `method` (`lbs`, `dqs`, `rigid`, `cor`); meshes
    /// without a skin follow their node.
    pub fn skin(&mut self, method: &str) -> Result<(), JsError> {
        let method: Method = method.parse().map_err(js)?;
        if method == Method::Cor {
            return self.skin_cor();
        }
        self.pose()?;
        self.asset.deform_frame(method, &mut self.frame).map_err(js)
    }

    /// Deformed positions of `mesh` from the last `skin`, `x, y, z` per vertex.
    pub fn positions(&self, mesh: usize) -> Result<Vec<f32>, JsError> {
        self.check_mesh(mesh)?;
        Ok(flatten(&self.frame.positions[mesh]))
    }

    /// Deformed normals of `mesh` (empty when the file has none).
    pub fn normals(&self, mesh: usize) -> Result<Vec<f32>, JsError> {
        self.check_mesh(mesh)?;
        Ok(flatten(&self.frame.normals[mesh]))
    }

    /// The skin a mesh is bound to, -1 for a mesh that follows its node.
    pub fn mesh_skin(&self, mesh: usize) -> i32 {
        self.asset
            .meshes
            .get(mesh)
            .and_then(|m| m.skin)
            .map_or(-1, |s| s as i32)
    }

    /// Model matrix (column-major 4x4) of the node a mesh without skin follows, from the last
    /// `pose` or `skin`.
    pub fn mesh_node_matrix(&self, mesh: usize) -> Result<Vec<f32>, JsError> {
        self.check_mesh(mesh)?;
        let node = self.asset.meshes[mesh].node;
        let m = self
            .frame
            .model
            .get(node)
            .copied()
            .unwrap_or(Affine3A::IDENTITY);
        Ok(Mat4::from(m).to_cols_array().to_vec())
    }

    /// Bind-pose positions of `mesh`, `x, y, z` per vertex (the input of skinning).
    pub fn rest_positions(&self, mesh: usize) -> Result<Vec<f32>, JsError> {
        self.check_mesh(mesh)?;
        Ok(flatten(&self.asset.meshes[mesh].positions))
    }

    /// Bind-pose normals of `mesh` (empty when the file has none).
    pub fn rest_normals(&self, mesh: usize) -> Result<Vec<f32>, JsError> {
        self.check_mesh(mesh)?;
        Ok(flatten(&self.asset.meshes[mesh].normals))
    }

    /// Influences per vertex of `mesh` (a multiple of 4 for glTF).
    pub fn influence_width(&self, mesh: usize) -> Result<usize, JsError> {
        self.check_mesh(mesh)?;
        Ok(self.asset.meshes[mesh].influences.width())
    }

    /// Palette slot of each influence, `influence_width` per vertex.
    pub fn influence_joints(&self, mesh: usize) -> Result<Vec<u16>, JsError> {
        self.check_mesh(mesh)?;
        Ok(self.asset.meshes[mesh].influences.joints().to_vec())
    }

    /// Weight of each influence as rigkit skins with it (normalised at load).
    pub fn influence_weights(&self, mesh: usize) -> Result<Vec<f32>, JsError> {
        self.check_mesh(mesh)?;
        Ok(self.asset.meshes[mesh].influences.weights().to_vec())
    }

    pub fn skin_count(&self) -> usize {
        self.asset.skins.len()
    }

    /// The skinning palette of `skin` from the last `pose` or `skin` (joint model matrix times
    /// inverse bind matrix), a column-major 4x4 matrix per skin joint: what a skinning shader
    /// (three.js `SkinnedMesh`) multiplies the bind-pose vertices by.
    pub fn palette(&self, skin: usize) -> Result<Vec<f32>, JsError> {
        let Some(p) = self.frame.palettes.get(skin) else {
            return Err(js(Error::invalid(
                format!("skin {skin}"),
                format!("the asset has {} skins", self.frame.palettes.len()),
            )));
        };
        Ok(p.iter()
            .flat_map(|m| Mat4::from(*m).to_cols_array())
            .collect())
    }

    /// Model-space joint positions from the last `skin`, `x, y, z` per joint.
    pub fn joint_positions(&self) -> Vec<f32> {
        self.frame
            .model
            .iter()
            .flat_map(|m| m.translation.to_array())
            .collect()
    }
}
