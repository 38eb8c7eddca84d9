//! FBX (`.fbx`, binary 6100–7700 and ASCII) import through ufbx, as the same [`Asset`] the glTF
//! loader returns.
//!
//! Conventions of the result:
//! - The skeleton is the whole node hierarchy (bones, meshes, nulls, cameras, lights) below
//!   ufbx's root, in ufbx's node order. Names are the nodes' names, made unique with a `#k`
//!   suffix. Each local transform is the one ufbx resolves from the node's properties: FBX's
//!   `T * Roff * Rp * Rpre * R * Rpost⁻¹ * Rp⁻¹ * Soff * Sp * S * Sp⁻¹` with the node's rotation
//!   order, as TRS. Maya's segment-scale-compensated joints are compensated by ufbx (inverse
//!   scale of the children, or helper nodes named `_scale_helper` when that cannot be exact).
//! - Y up and metres: the file's `GlobalSettings` axes and `UnitScaleFactor` give a rotation and a
//!   scale ([`Frame`]); every local transform and matrix is conjugated by it, vertices rotated and
//!   scaled. A file that does not state them is refused unless [`FbxOptions`] gives them.
//! - A skinned mesh keeps its vertices in geometry space; each cluster becomes a palette entry
//!   with the cluster's geometry-to-bone matrix as inverse bind matrix (the bind pose of the file),
//!   so skinning gives world positions. Vertices no cluster weights follow the mesh's node.
//! - A rigid mesh keeps its vertices in the node's space (the geometric transform folded in).
//! - Vertices are split where a face corner's normal or UV differs (glTF-style); faces are
//!   triangulated by ufbx. One [`SkinnedMesh`](crate::skin::SkinnedMesh) per mesh instance.
//! - Every animation stack is a clip, baked by ufbx into local TRS keys at each key time of the
//!   file's curves (plus resampling at the scene's frame rate inside non-linear segments).
//! - Blend shapes (morph targets) are kept in [`FbxImport::blend_shapes`] at full weight.

mod frame;
mod mesh;

use std::collections::HashMap;
use std::path::Path;

use glam::{Affine3A, Quat, Vec3};

pub use self::frame::Frame;
pub use self::mesh::BlendShape;
use super::Asset;
use crate::anim::{Clip, Interpolation, Track};
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::skeleton::{JointDef, Skeleton};

/// Which file axis points up, as a caller states it when the file does not (or states it wrong).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpAxis {
    /// Only ever read from a file (no override gives it).
    X,
    /// Y up, Z towards the viewer (Maya, Blender's FBX export, Unity).
    Y,
    /// Z up, -Y towards the viewer (3ds Max, Blender's own space).
    Z,
}

impl std::str::FromStr for UpAxis {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "y" => Ok(UpAxis::Y),
            "z" => Ok(UpAxis::Z),
            _ => Err(format!("'{s}' is not an up axis (expected y or z)")),
        }
    }
}

/// What an FBX file may not state, given by the caller; `None` keeps the file's own statement.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FbxOptions {
    /// Metres per file unit (FBX's `UnitScaleFactor` is centimetres per unit: 1.0 means 0.01).
    pub unit_meters: Option<f32>,
    /// Up axis of the file's coordinates.
    pub up: Option<UpAxis>,
}

/// An imported FBX file and what FBX has that [`Asset`] does not.
#[derive(Clone, Debug)]
pub struct FbxImport {
    /// The imported asset.
    pub asset: Asset,
    /// The conversion applied to reach Y-up metres, and where its parts came from.
    pub frame: Frame,
    /// Morph targets of `asset.meshes`.
    pub blend_shapes: Vec<BlendShape>,
    /// For each of `asset.meshes`, the FBX control point (what skin clusters and blend shapes
    /// index, and Blender calls a vertex) of each vertex.
    pub source_positions: Vec<Vec<u32>>,
    /// FBX version (e.g. 7400) and whether the file is ASCII.
    pub version: u32,
    /// Whether the file was ASCII FBX (else binary).
    pub ascii: bool,
    /// The application that wrote the file, as it names itself.
    pub creator: String,
}

/// Loads a `.fbx` file with the file's own unit and axes.
pub fn load(path: &Path) -> Result<Asset> {
    import(path, &FbxOptions::default()).map(|i| i.asset)
}

/// Loads a `.fbx` file, keeping what [`Asset`] has no place for.
pub fn import(path: &Path, options: &FbxOptions) -> Result<FbxImport> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&path.display().to_string(), &bytes, options)
}

/// Imports FBX bytes; `file` names them in errors.
pub fn parse(file: &str, bytes: &[u8], options: &FbxOptions) -> Result<FbxImport> {
    let opts = ufbx::LoadOpts {
        // Clusters whose bone is missing stay in the deformer, so that they can be named.
        connect_broken_elements: true,
        // Not used: material parts and embedded textures.
        skip_mesh_parts: true,
        ignore_embedded: true,
        inherit_mode_handling: ufbx::InheritModeHandling::Compensate,
        generate_missing_normals: true,
        // Without an explicit budget a hostile file may ask for any amount of memory.
        scale_helper_name: "_scale_helper".into(),
        result_allocator: ufbx::AllocatorOpts {
            memory_limit: 64 * bytes.len().max(1 << 20),
            ..Default::default()
        },
        temp_allocator: ufbx::AllocatorOpts {
            memory_limit: 64 * bytes.len().max(1 << 20),
            ..Default::default()
        },
        ..Default::default()
    };
    let scene = ufbx::load_memory(bytes, opts).map_err(|e| load_error(file, bytes, &e))?;
    let version = scene.metadata.version;
    if version < 6100 {
        return Err(Error::format(
            file,
            "header",
            format!("FBX version {version} is not supported (6100 and later are)"),
        ));
    }
    let frame = Frame::read(file, &scene, options)?;
    check_curves(file, &scene)?;
    check_skins(file, &scene)?;

    // Joints: every node but ufbx's synthetic root, indexed by typed_id.
    let mut joint_of_node: Vec<Option<usize>> = vec![None; scene.nodes.len()];
    let mut joints = Vec::with_capacity(scene.nodes.len());
    let mut used: HashMap<String, usize> = HashMap::new();
    for node in scene.nodes.iter() {
        if node.is_root {
            continue;
        }
        joint_of_node[node.element.typed_id as usize] = Some(joints.len());
        joints.push(node);
    }
    let defs = joints
        .iter()
        .map(|node| {
            let base = if node.element.name.is_empty() {
                format!("node{}", node.element.typed_id)
            } else {
                node.element.name.to_string()
            };
            let name = unique_name(&mut used, base);
            let parent = node
                .parent
                .as_ref()
                .and_then(|p| joint_of_node[p.element.typed_id as usize]);
            JointDef {
                name,
                parent,
                rest: frame.transform(transform(&node.local_transform)),
            }
        })
        .collect();
    let skeleton = Skeleton::new(defs).map_err(|e| e.in_file(file))?;
    let joint_of_typed: Vec<Option<usize>> = joint_of_node
        .iter()
        .map(|j| j.map(|j| skeleton.joint_of_source(j)))
        .collect();
    let joint = |typed_id: u32| -> Option<usize> {
        joint_of_typed.get(typed_id as usize).copied().flatten()
    };

    let mut asset = Asset {
        source: file.to_string(),
        skeleton,
        skins: Vec::new(),
        meshes: Vec::new(),
        clips: Vec::new(),
        bvh: None,
        extras: None,
    };
    let mut blend_shapes = Vec::new();
    let mut uvs = Vec::new();
    let mut source_positions = Vec::new();
    for node in scene.nodes.iter() {
        let Some(m) = node.mesh.as_ref() else {
            continue;
        };
        let Some(node_joint) = joint(node.element.typed_id) else {
            continue;
        };
        let built = mesh::build(file, &frame, node, m, node_joint, &joint, &asset)?;
        let index = asset.meshes.len();
        if let Some(skin) = built.skin {
            asset.skins.push(skin);
        }
        blend_shapes.extend(built.blend_shapes.into_iter().map(|mut b| {
            b.mesh = index;
            b
        }));
        uvs.push(built.uvs);
        source_positions.push(built.source_positions);
        asset.meshes.push(built.mesh);
    }
    asset.extras = mesh::extras(&asset, uvs);

    for stack in scene.anim_stacks.iter() {
        asset
            .clips
            .push(bake_stack(file, &scene, stack, &frame, &joint, &asset)?);
    }
    Ok(FbxImport {
        asset,
        frame,
        blend_shapes,
        source_positions,
        version,
        ascii: scene.metadata.ascii,
        creator: scene.metadata.creator.to_string(),
    })
}

/// ufbx's error as a rigkit one, naming the common cases in words.
fn load_error(file: &str, bytes: &[u8], e: &ufbx::Error) -> Error {
    use ufbx::ErrorType as E;
    let problem = match e.type_ {
        E::TruncatedFile => format!("is truncated ({} bytes)", bytes.len()),
        E::EmptyFile => "is empty".to_string(),
        E::UnrecognizedFileFormat => "is not an FBX file (no FBX header)".to_string(),
        E::UnsupportedVersion => format!("FBX version is not supported ({})", e.description),
        E::OutOfMemory | E::MemoryLimit | E::AllocationLimit => {
            "needs more memory than a file of its size may ask for".to_string()
        }
        _ if bytes.starts_with(b"Kaydara FBX Binary") && bytes.len() < 64 => {
            format!(
                "is truncated ({} bytes: no room for a node record)",
                bytes.len()
            )
        }
        _ => {
            // ufbx-rust's `Error::info` unwraps a UTF-8 conversion of text that may quote the file.
            let info =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| e.info().to_string()))
                    .unwrap_or_default();
            if info.is_empty() {
                e.description.to_string()
            } else {
                format!("{}: {info}", e.description)
            }
        }
    };
    Error::format(file, "FBX", problem)
}

/// Refuses curves with non-finite key times, values or tangents before anything samples them.
fn check_curves(file: &str, scene: &ufbx::Scene) -> Result<()> {
    for curve in scene.anim_curves.iter() {
        let bad = curve.keyframes.iter().position(|k| {
            !(k.time.is_finite()
                && k.value.is_finite()
                && k.left.dx.is_finite()
                && k.left.dy.is_finite()
                && k.right.dx.is_finite()
                && k.right.dy.is_finite())
        });
        if let Some(k) = bad {
            let owner = curve
                .element
                .connections_src
                .iter()
                .map(|c| c.dst.name.to_string())
                .next()
                .unwrap_or_default();
            return Err(Error::format(
                file,
                format!("animation curve '{}' of '{owner}'", curve.element.name),
                format!("key {k} is not a finite number"),
            ));
        }
    }
    Ok(())
}

/// Refuses skin data that lost its links: a skin deformer that deforms no mesh, or a cluster
/// that belongs to no skin deformer (either would silently leave a mesh rigid).
fn check_skins(file: &str, scene: &ufbx::Scene) -> Result<()> {
    for d in scene.skin_deformers.iter() {
        let id = d.element.element_id;
        let used = scene
            .meshes
            .iter()
            .any(|m| m.skin_deformers.iter().any(|k| k.element.element_id == id));
        if !used {
            return Err(Error::format(
                file,
                format!("skin deformer '{}'", d.element.name),
                "deforms no mesh (its link to a geometry is missing)",
            ));
        }
    }
    for c in scene.skin_clusters.iter() {
        let id = c.element.element_id;
        let owned = scene
            .skin_deformers
            .iter()
            .any(|d| d.clusters.iter().any(|k| k.element.element_id == id));
        if !owned {
            return Err(Error::format(
                file,
                format!("skin cluster '{}'", c.element.name),
                "belongs to no skin deformer (the mesh's skin deformer is missing)",
            ));
        }
    }
    Ok(())
}

/// `name`, or `name#k` with the first free k.
fn unique_name(used: &mut HashMap<String, usize>, base: String) -> String {
    let mut name = base.clone();
    let mut k = 1;
    while used.contains_key(&name) {
        name = format!("{base}#{k}");
        k += 1;
    }
    used.insert(name.clone(), 0);
    name
}

pub(super) fn transform(t: &ufbx::Transform) -> Transform {
    Transform {
        translation: vec3(t.translation),
        rotation: quat(t.rotation),
        scale: vec3(t.scale),
    }
}

pub(super) fn vec3(v: ufbx::Vec3) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

pub(super) fn quat(q: ufbx::Quat) -> Quat {
    Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize()
}

pub(super) fn affine(m: &ufbx::Matrix) -> Affine3A {
    Affine3A::from_cols_array(&[
        m.m00 as f32,
        m.m10 as f32,
        m.m20 as f32,
        m.m01 as f32,
        m.m11 as f32,
        m.m21 as f32,
        m.m02 as f32,
        m.m12 as f32,
        m.m22 as f32,
        m.m03 as f32,
        m.m13 as f32,
        m.m23 as f32,
    ])
}

/// One animation stack as a clip: ufbx's baked local TRS of every node it moves.
fn bake_stack(
    file: &str,
    scene: &ufbx::Scene,
    stack: &ufbx::AnimStack,
    frame: &Frame,
    joint: &dyn Fn(u32) -> Option<usize>,
    asset: &Asset,
) -> Result<Clip> {
    let name = stack.element.name.to_string();
    let element = || format!("animation stack '{name}'");
    let fps = scene.settings.frames_per_second;
    let opts = ufbx::BakeOpts {
        resample_rate: if fps.is_finite() && fps > 0.0 {
            fps.clamp(24.0, 240.0)
        } else {
            30.0
        },
        ..Default::default()
    };
    let baked = ufbx::bake_anim(scene, &stack.anim, opts)
        .map_err(|e| Error::format(file, element(), e.description.to_string()))?;
    let mut translations = Vec::new();
    let mut rotations = Vec::new();
    let mut scales = Vec::new();
    for bn in baked.nodes.iter() {
        let Some(j) = joint(bn.typed_id) else {
            continue;
        };
        let jo = j as u32;
        let err = |e: Error| Error::format(file, element(), e.to_string());
        // Rotation keys are converted on their own (conjugation is not component-wise).
        let (times, values) = keys(
            bn.translation_keys.iter().map(|k| (k.time, vec3(k.value))),
            |v| frame.point(v),
        );
        translations.push(Track::new(jo, Interpolation::Linear, times, values).map_err(err)?);
        let (times, values) = keys(
            bn.rotation_keys.iter().map(|k| (k.time, quat(k.value))),
            |q| frame.transform(Transform::from_rotation(q)).rotation,
        );
        rotations.push(Track::new(jo, Interpolation::Linear, times, values).map_err(err)?);
        let (times, values) = keys(bn.scale_keys.iter().map(|k| (k.time, vec3(k.value))), |s| {
            frame
                .transform(Transform {
                    scale: s,
                    ..Transform::IDENTITY
                })
                .scale
        });
        scales.push(Track::new(jo, Interpolation::Linear, times, values).map_err(err)?);
    }
    Clip::new(
        name.clone(),
        asset.skeleton.len(),
        translations,
        rotations,
        scales,
    )
    .map_err(|e| e.in_file(file))
}

/// Key times as f32 seconds with the values converted; keys that f32 cannot tell apart from the
/// one before (ufbx's step keys, a few microseconds apart) keep the later value.
fn keys<T: Copy>(
    raw: impl Iterator<Item = (f64, T)>,
    convert: impl Fn(T) -> T,
) -> (Vec<f32>, Vec<T>) {
    let mut times: Vec<f32> = Vec::new();
    let mut values = Vec::new();
    for (t, v) in raw {
        let t = t as f32;
        let v = convert(v);
        if times.last().is_some_and(|&last| t <= last) {
            if let Some(slot) = values.last_mut() {
                *slot = v;
            }
            continue;
        }
        times.push(t);
        values.push(v);
    }
    (times, values)
}
