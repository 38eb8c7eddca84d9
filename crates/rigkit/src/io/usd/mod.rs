//! USD export as `.usda` text with UsdSkel: what `usdview`, Houdini, Maya and Omniverse read.
//!
//! Layout of the written stage (Y up, metres, stated in the layer metadata):
//! - `/Root`, a `SkelRoot`. Under it one `Skeleton` per skin (`Skel0`, `Skel1`, ...; one named
//!   `Skel` when the asset has no skin) with every joint of the asset's skeleton, as paths of
//!   sanitised names (`Hips/Spine`); `restTransforms` are the local rest pose, `bindTransforms`
//!   the world bind matrices (the inverse of the skin's inverse bind matrix for its joints, the
//!   rest pose's world matrix for the others).
//! - One `SkelAnimation` per clip under each skeleton (`Anim0`, ...), sampled at every key time of
//!   the clip (time codes = seconds × `timeCodesPerSecond`); the skeleton's
//!   `skel:animationSource` is the first.
//! - One `Mesh` per skinned primitive with `SkelBindingAPI`: triangles, `normals` and
//!   `primvars:st` (from glTF `TEXCOORD_0`, v flipped back) per vertex, `skel:joints` (the skin's
//!   palette), `primvars:skel:jointIndices` / `jointWeights`, identity `geomBindTransform`.
//! - A rigid mesh is written at its node's world matrix in the rest pose (not animated).
//!
//! What UsdSkel cannot hold is refused by name: a skin listing one joint twice with different
//! bind matrices.
//!
//! UsdSkel stores animated scales as `half3` (11 significant bits): a joint scale of 0.3 would be
//! read back as 0.2998, which moves the skinned points of a nested rig by up to 5e-5 of its size
//! (RecursiveSkeletons). So a joint whose scale is uniform, the same in the rest pose and in every
//! clip, and not exact in half precision, has that scale folded out of its local transforms: the
//! joint's written scale is 1, its children's translations are multiplied by the product `A` of
//! the folded scales above them, and the joint's bind transform is multiplied by `1/A`. Skinned
//! points and joint positions are unchanged (the joint's world matrix loses only the uniform
//! factor `A`, which its bind transform loses too); other rigs are written as before.
//!
//! `.usdc` (the binary crate format) is not written here; the Python package converts the
//! `.usda` with usd-core (`python -m rigkit.usd IN OUT.usdc`).

use std::fmt::Write as _;
use std::path::Path;

use glam::{Affine3A, Mat4};

use super::Asset;
use crate::error::{Error, Result};
use crate::math::Transform;
use crate::pose::local_to_model;

/// Time codes per second of the written stage.
pub const TIME_CODES_PER_SECOND: f64 = 120.0;

/// Why `.usdc` is refused, and the route that writes it.
pub const USDC_REFUSED: &str = "expected a .usda extension: rigkit writes USD as .usda text; \
for .usdc (binary) use the Python package with usd-core: \
pip install usd-core, then python -m rigkit.usd IN OUT.usdc";

/// Writes `asset` as a `.usda` file (through a temporary file beside it, renamed at the end).
pub fn save(path: &Path, asset: &Asset) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref() != Some("usda") {
        return Err(Error::format(
            path.display().to_string(),
            "file name",
            USDC_REFUSED,
        ));
    }
    let text = to_usda(asset)?;
    let tmp = path.with_extension("usda.tmp");
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// True when `x` survives a round trip through IEEE half precision (zero, or a normal half).
fn half_exact(x: f32) -> bool {
    if x == 0.0 {
        return true;
    }
    let b = x.to_bits();
    let exp = ((b >> 23) & 0xff) as i32 - 127;
    (-14..=15).contains(&exp) && b & 0x1fff == 0
}

/// The uniform scale folded out of each joint (1 for most) and the product `A` of the folded
/// scales from the root down to each joint (see the module documentation).
fn folded_scales(asset: &Asset) -> (Vec<f32>, Vec<f32>) {
    let s = &asset.skeleton;
    let rest = s.rest_pose();
    let mut fold: Vec<f32> = rest
        .iter()
        .map(|t| {
            let k = t.scale;
            if k.x == k.y && k.y == k.z && k.x.is_finite() && k.x > 0.0 && !half_exact(k.x) {
                k.x
            } else {
                1.0
            }
        })
        .collect();
    for clip in &asset.clips {
        for track in clip.scales() {
            let j = track.joint as usize;
            let Some(f) = fold.get_mut(j) else { continue };
            let constant = track.interpolation != crate::anim::Interpolation::CubicSpline
                && track.values.iter().all(|v| *v == rest[j].scale);
            if !constant {
                *f = 1.0;
            }
        }
    }
    let mut acc = vec![1.0f32; s.len()];
    for j in 0..s.len() {
        let above = s.parent(j).map_or(1.0, |p| acc[p]);
        acc[j] = above * fold[j];
    }
    (fold, acc)
}

/// `t`, the local transform of joint `j`, with the folded scales taken out.
fn fold_local(asset: &Asset, fold: &[f32], acc: &[f32], j: usize, t: &Transform) -> Transform {
    let above = asset.skeleton.parent(j).map_or(1.0, |p| acc[p]);
    let mut out = *t;
    if above != 1.0 {
        out.translation *= above;
    }
    if fold[j] != 1.0 {
        out.scale /= fold[j];
    }
    out
}

/// Valid USD identifiers, unique among siblings, for every joint; and their paths.
fn joint_paths(asset: &Asset) -> Vec<String> {
    let s = &asset.skeleton;
    let mut names: Vec<String> = Vec::with_capacity(s.len());
    let mut paths: Vec<String> = Vec::with_capacity(s.len());
    let mut taken: std::collections::HashSet<(u32, String)> = Default::default();
    for j in 0..s.len() {
        let parent = s.parents()[j];
        let base = identifier(s.name(j));
        let mut name = base.clone();
        let mut k = 1;
        while !taken.insert((parent, name.clone())) {
            name = format!("{base}_{k}");
            k += 1;
        }
        let path = match s.parent(j) {
            Some(p) => format!("{}/{name}", paths[p]),
            None => name.clone(),
        };
        names.push(name);
        paths.push(path);
    }
    paths
}

/// `name` with every character USD does not allow in an identifier replaced by `_`.
fn identifier(name: &str) -> String {
    let mut out: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    out
}

fn matrix(out: &mut String, m: Mat4) {
    let c = m.to_cols_array_2d();
    out.push_str("( ");
    for (i, row) in c.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        let _ = write!(out, "({}, {}, {}, {})", row[0], row[1], row[2], row[3]);
    }
    out.push_str(" )");
}

fn list<T>(out: &mut String, items: impl IntoIterator<Item = T>, f: impl Fn(&mut String, T)) {
    out.push('[');
    for (i, x) in items.into_iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        f(out, x);
    }
    out.push(']');
}

fn tokens(out: &mut String, items: &[String]) {
    list(out, items, |o, s| {
        let _ = write!(o, "\"{s}\"");
    });
}

/// The stage as `.usda` text.
pub fn to_usda(asset: &Asset) -> Result<String> {
    let s = &asset.skeleton;
    let paths = joint_paths(asset);
    let rest = s.rest_pose();
    let mut world = vec![Affine3A::IDENTITY; s.len()];
    local_to_model(s, rest, &mut world)?;
    let (fold, acc) = folded_scales(asset);
    let rest_written: Vec<Transform> = rest
        .iter()
        .enumerate()
        .map(|(j, t)| fold_local(asset, &fold, &acc, j, t))
        .collect();

    let (start, end) = asset.clips.iter().fold((f64::MAX, f64::MIN), |(a, b), c| {
        (a.min(c.start() as f64), b.max(c.end() as f64))
    });
    let mut o = String::new();
    o.push_str(
        "#usda 1.0\n(\n    defaultPrim = \"Root\"\n    metersPerUnit = 1\n    upAxis = \"Y\"\n",
    );
    let _ = writeln!(o, "    timeCodesPerSecond = {TIME_CODES_PER_SECOND}");
    if start <= end {
        let _ = writeln!(
            o,
            "    startTimeCode = {}\n    endTimeCode = {}",
            start * TIME_CODES_PER_SECOND,
            end * TIME_CODES_PER_SECOND
        );
    }
    let _ = writeln!(
        o,
        "    doc = \"Written by rigkit from {}\"\n)\n",
        escape(&asset.source)
    );
    o.push_str("def SkelRoot \"Root\"\n{\n");

    let skeleton_count = asset.skins.len().max(1);
    let skel_name = |k: usize| {
        if asset.skins.is_empty() {
            "Skel".to_string()
        } else {
            format!("Skel{k}")
        }
    };
    let anim_names: Vec<String> = (0..asset.clips.len()).map(|i| format!("Anim{i}")).collect();
    for k in 0..skeleton_count {
        let mut bind: Vec<Mat4> = world.iter().map(|m| Mat4::from(*m)).collect();
        if let Some(skin) = asset.skins.get(k) {
            let mut set: Vec<Option<Affine3A>> = vec![None; s.len()];
            for (&j, ib) in skin.joints.iter().zip(&skin.inverse_binds) {
                let b = ib.inverse();
                if let Some(prev) = set[j as usize] {
                    if !prev.abs_diff_eq(b, 1e-5 * (1.0 + b.translation.length())) {
                        return Err(Error::invalid(
                            format!("skin '{}'", skin.name),
                            format!(
                                "joint '{}' appears twice with different bind matrices (UsdSkel has one per joint)",
                                s.name(j as usize)
                            ),
                        ));
                    }
                }
                set[j as usize] = Some(b);
                bind[j as usize] = Mat4::from(b);
            }
        }
        for (m, &a) in bind.iter_mut().zip(&acc) {
            if a != 1.0 {
                *m *= Mat4::from_scale(glam::Vec3::splat(a.recip()));
            }
        }
        let _ = writeln!(
            o,
            "    def Skeleton \"{}\" (\n        prepend apiSchemas = [\"SkelBindingAPI\"]\n    )\n    {{",
            skel_name(k)
        );
        o.push_str("        uniform token[] joints = ");
        tokens(&mut o, &paths);
        o.push_str("\n        uniform matrix4d[] bindTransforms = ");
        list(&mut o, &bind, |o, m| matrix(o, *m));
        o.push_str("\n        uniform matrix4d[] restTransforms = ");
        list(&mut o, &rest_written, |o, t| matrix(o, t.to_matrix()));
        o.push('\n');
        if !anim_names.is_empty() {
            let _ = writeln!(
                o,
                "        rel skel:animationSource = </Root/{}/{}>",
                skel_name(k),
                anim_names[0]
            );
        }
        for (clip, name) in asset.clips.iter().zip(&anim_names) {
            animation(&mut o, asset, clip, name, &paths, (&fold, &acc))?;
        }
        o.push_str("    }\n\n");
    }

    for (i, m) in asset.meshes.iter().enumerate() {
        let _ = write!(
            o,
            "    def Mesh \"{}\"",
            identifier(&format!("Mesh{i}_{}", m.name))
        );
        let skin = m.skin.and_then(|k| asset.skins.get(k).map(|s| (k, s)));
        if skin.is_some() {
            o.push_str(" (\n        prepend apiSchemas = [\"SkelBindingAPI\"]\n    )\n    {\n");
        } else {
            o.push_str("\n    {\n");
            o.push_str("        matrix4d xformOp:transform = ");
            matrix(
                &mut o,
                Mat4::from(world.get(m.node).copied().unwrap_or_default()),
            );
            o.push_str("\n        uniform token[] xformOpOrder = [\"xformOp:transform\"]\n");
        }
        let tris = m.indices.len() / 3;
        o.push_str("        int[] faceVertexCounts = ");
        list(&mut o, 0..tris, |o, _| o.push('3'));
        o.push_str("\n        int[] faceVertexIndices = ");
        list(&mut o, &m.indices[..tris * 3], |o, v| {
            let _ = write!(o, "{v}");
        });
        o.push_str("\n        point3f[] points = ");
        list(&mut o, &m.positions, |o, p| {
            let _ = write!(o, "({}, {}, {})", p.x, p.y, p.z);
        });
        let (lo, hi) = m.positions.iter().fold(
            (glam::Vec3::splat(f32::MAX), glam::Vec3::splat(f32::MIN)),
            |(a, b), p| (a.min(*p), b.max(*p)),
        );
        if !m.positions.is_empty() && skin.is_none() {
            let _ = write!(
                o,
                "\n        float3[] extent = [({}, {}, {}), ({}, {}, {})]",
                lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
            );
        }
        if m.normals.len() == m.positions.len() && !m.normals.is_empty() {
            o.push_str("\n        normal3f[] normals = ");
            list(&mut o, &m.normals, |o, n| {
                let _ = write!(o, "({}, {}, {})", n.x, n.y, n.z);
            });
            o.push_str(" (\n            interpolation = \"vertex\"\n        )");
        }
        if let Some(uv) = texcoords(asset, i) {
            o.push_str("\n        texCoord2f[] primvars:st = ");
            list(&mut o, uv.chunks_exact(2), |o, c| {
                let _ = write!(o, "({}, {})", c[0], 1.0 - c[1]);
            });
            o.push_str(" (\n            interpolation = \"vertex\"\n        )");
        }
        o.push_str("\n        uniform token subdivisionScheme = \"none\"\n");
        if let Some((k, skin)) = skin {
            let w = m.influences.width();
            let _ = write!(o, "        int[] primvars:skel:jointIndices = ");
            list(&mut o, m.influences.joints(), |o, j| {
                let _ = write!(o, "{j}");
            });
            let _ = writeln!(o, " (\n            elementSize = {w}\n            interpolation = \"vertex\"\n        )");
            o.push_str("        float[] primvars:skel:jointWeights = ");
            list(&mut o, m.influences.weights(), |o, x| {
                let _ = write!(o, "{x}");
            });
            let _ = writeln!(o, " (\n            elementSize = {w}\n            interpolation = \"vertex\"\n        )");
            o.push_str("        matrix4d primvars:skel:geomBindTransform = ");
            matrix(&mut o, Mat4::IDENTITY);
            o.push_str("\n        uniform token[] skel:joints = ");
            let palette: Vec<String> = skin
                .joints
                .iter()
                .map(|&j| paths[j as usize].clone())
                .collect();
            tokens(&mut o, &palette);
            let _ = writeln!(o, "\n        rel skel:skeleton = </Root/{}>", skel_name(k));
        }
        o.push_str("    }\n\n");
    }
    o.push_str("}\n");
    Ok(o)
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

fn texcoords(asset: &Asset, mesh: usize) -> Option<&[f32]> {
    let n = asset.meshes[mesh].vertex_count();
    asset
        .extras
        .as_ref()?
        .primitives
        .get(mesh)?
        .attributes
        .iter()
        .find(|a| a.semantic == "TEXCOORD_0" && a.components == 2 && a.values.len() == 2 * n)
        .map(|a| a.values.as_slice())
}

/// Every joint's local TRS at each key time of the clip.
fn animation(
    o: &mut String,
    asset: &Asset,
    clip: &crate::anim::Clip,
    name: &str,
    paths: &[String],
    (fold, acc): (&[f32], &[f32]),
) -> Result<()> {
    let times = clip_times(clip);
    let rest = asset.skeleton.rest_pose();
    let mut poses: Vec<(f32, Vec<Transform>)> = Vec::with_capacity(times.len());
    let mut cache = crate::anim::SamplingCache::new(clip);
    for &t in &times {
        let mut pose = rest.to_vec();
        clip.sample(t, &mut cache, &mut pose)?;
        for (j, x) in pose.iter_mut().enumerate() {
            *x = fold_local(asset, fold, acc, j, x);
        }
        poses.push((t, pose));
    }
    let _ = writeln!(o, "        def SkelAnimation \"{name}\"\n        {{");
    let _ = writeln!(
        o,
        "            custom string rigkit:clip = \"{}\"",
        escape(&clip.name)
    );
    o.push_str("            uniform token[] joints = ");
    tokens(o, paths);
    o.push('\n');
    let samples = |o: &mut String, ty: &str, attr: &str, f: &dyn Fn(&mut String, &Transform)| {
        let _ = writeln!(o, "            {ty} {attr}.timeSamples = {{");
        for (t, pose) in &poses {
            let _ = write!(o, "                {}: ", *t as f64 * TIME_CODES_PER_SECOND);
            list(o, pose, |o, x| f(o, x));
            o.push_str(",\n");
        }
        o.push_str("            }\n");
    };
    samples(o, "float3[]", "translations", &|o, x| {
        let _ = write!(
            o,
            "({}, {}, {})",
            x.translation.x, x.translation.y, x.translation.z
        );
    });
    samples(o, "quatf[]", "rotations", &|o, x| {
        let q = x.rotation;
        let _ = write!(o, "({}, {}, {}, {})", q.w, q.x, q.y, q.z);
    });
    samples(o, "half3[]", "scales", &|o, x| {
        let _ = write!(o, "({}, {}, {})", x.scale.x, x.scale.y, x.scale.z);
    });
    o.push_str("        }\n");
    Ok(())
}

/// The union of the clip's key times (at least its start).
pub fn clip_times(clip: &crate::anim::Clip) -> Vec<f32> {
    let mut times: Vec<f32> = clip
        .translations()
        .iter()
        .flat_map(|t| t.times.iter().copied())
        .chain(
            clip.rotations()
                .iter()
                .flat_map(|t| t.times.iter().copied()),
        )
        .chain(clip.scales().iter().flat_map(|t| t.times.iter().copied()))
        .collect();
    times.sort_by(f32::total_cmp);
    times.dedup();
    if times.is_empty() {
        times.push(clip.start());
    }
    times
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shared data folder as the integration tests find it (`RIGKIT_DATA`), or a `SKIP:`
    /// line (a failure under `CI=true`).
    fn data_file(relative: &str) -> Option<std::path::PathBuf> {
        let dir = std::env::var_os("RIGKIT_DATA")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
        let path = dir.join(relative);
        if path.is_file() {
            return Some(path);
        }
        assert!(
            std::env::var("CI").map_or(true, |v| v != "true"),
            "{} missing under CI=true",
            path.display()
        );
        eprintln!("SKIP: {} not found (set RIGKIT_DATA)", path.display());
        None
    }

    #[test]
    fn half_exact_matches_ieee_half() {
        for x in [1.0f32, 0.5, 0.25, 2.0, 1.5, 0.299_804_7, 65504.0, 0.0] {
            assert!(half_exact(x), "{x}");
        }
        for x in [0.3f32, 0.1, 1.0001, 1e-6, 1e6, 0.01] {
            assert!(!half_exact(x), "{x}");
        }
    }

    /// Folding RecursiveSkeletons' 0.3 joint scales out keeps every skinning matrix (world ×
    /// inverse bind) and joint position, at the rest pose and at a clip key, and writes only scales
    /// that half precision holds exactly.
    #[test]
    fn folded_scales_keep_skinning_matrices() {
        let Some(path) = data_file("gltf/RecursiveSkeletons.glb") else {
            return;
        };
        let asset = crate::io::gltf::load(&path).expect("load");
        let (fold, acc) = folded_scales(&asset);
        assert!(
            fold.iter().any(|&f| f != 1.0),
            "RecursiveSkeletons has 0.3 scales"
        );
        let s = &asset.skeleton;
        let rest = s.rest_pose().to_vec();
        let clip = &asset.clips[0];
        let mut posed = rest.clone();
        let mut cache = crate::anim::SamplingCache::new(clip);
        clip.sample(clip_times(clip)[1], &mut cache, &mut posed)
            .expect("sample");
        for pose in [rest, posed] {
            let folded: Vec<Transform> = pose
                .iter()
                .enumerate()
                .map(|(j, t)| fold_local(&asset, &fold, &acc, j, t))
                .collect();
            for t in &folded {
                assert!(half_exact(t.scale.x) && half_exact(t.scale.y) && half_exact(t.scale.z));
            }
            let mut world = vec![Affine3A::IDENTITY; s.len()];
            let mut world_f = world.clone();
            local_to_model(s, &pose, &mut world).unwrap();
            local_to_model(s, &folded, &mut world_f).unwrap();
            for skin in &asset.skins {
                for (&j, ib) in skin.joints.iter().zip(&skin.inverse_binds) {
                    let j = j as usize;
                    let bind_f = Mat4::from(ib.inverse())
                        * Mat4::from_scale(glam::Vec3::splat(acc[j].recip()));
                    let a = Mat4::from(world[j]) * Mat4::from(*ib);
                    let b = Mat4::from(world_f[j]) * bind_f.inverse();
                    assert!(a.abs_diff_eq(b, 1e-5), "joint {j}: {a} vs {b}");
                    let d = world[j].translation - world_f[j].translation;
                    assert!(d.length() < 1e-5, "joint {j} moved by {d}");
                }
            }
        }
    }
}
