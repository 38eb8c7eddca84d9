//! File to file, the steps every front runs the same way (`rigkit convert` and `rigkit
//! retarget`, the Python package's `convert`/`retarget`, and `rigkit.batch`'s tasks): an asset
//! written in another format, a clip retargeted onto a character and checked to stand upright,
//! each output written atomically ([`crate::io::output::write_atomic`]); a clip baked at a fixed
//! rate ([`bake`]), or its skinned vertices as a point cache ([`bake_vertex_cache`]); a file's skin weights recomputed ([`reweight`]).

mod bake;
mod motion_db;
mod pc2;
mod weights;

pub use bake::bake;
pub use motion_db::motion_db;
pub use pc2::{bake_vertex_cache, VertexCache};
pub use weights::{reweight, WeightMethod};

use std::path::Path;

use crate::anim::Clip;
use crate::io::{output, Asset};
use crate::retarget::{self, check, JointMap, Options, Retargeted, Rig};
use crate::skeleton::Skeleton;
use crate::{Error, Result};

/// Writes `asset` to `path` in the format its extension names ([`crate::io::save`]: glTF keeps
/// every clip and the file's node and mesh names, BVH writes clip `clip` (default the first)
/// over the skin joints and their ancestors, every `frame_time` seconds when the clip has no
/// frame time of its own), through a temporary file renamed into place.
pub fn save(path: &Path, asset: &Asset, clip: Option<usize>, frame_time: f32) -> Result<()> {
    output::write_atomic(path, |tmp| crate::io::save(tmp, asset, clip, frame_time))
}

/// Index of clip `name` of `asset` (its name, else its index; see [`Asset::clip`]), `None`
/// when no clip is named.
pub fn clip_index(asset: &Asset, name: Option<&str>) -> Result<Option<usize>> {
    match name {
        None => Ok(None),
        Some(c) => {
            let found = asset.clip(c)?;
            Ok(asset.clips.iter().position(|k| std::ptr::eq(k, found)))
        }
    }
}

/// The first clip of `motion`, the one retargeted when none is named; an error naming the file
/// when it has none.
pub fn first_clip(motion: &Asset) -> Result<&Clip> {
    motion
        .clips
        .first()
        .ok_or_else(|| Error::format(&motion.source, "clips", "the file has no clip to retarget"))
}

/// A clip retargeted onto a character: the character with that one animation, and what
/// retargeting did.
pub struct Retarget {
    /// The character with the retargeted clip as its only animation.
    pub asset: Asset,
    /// The joint pairs, scale, foot clean-up and unmapped joints.
    pub result: Retargeted,
}

/// Retargets `clip` of `motion` onto `character` ([`retarget::retarget_rigs`], with the rigs
/// the caller built so that it can time the work alone); errors without a file name the
/// character's file.
pub fn retarget(
    (motion, source): (&Asset, &Rig),
    clip: &Clip,
    (character, target): (&Asset, &Rig),
    map: &JointMap,
    options: &Options,
) -> Result<Retarget> {
    let (asset, result) =
        retarget::retarget_rigs((motion, source), clip, (character, target), map, options)
            .map_err(|e| e.in_file(&character.source))?;
    Ok(Retarget { asset, result })
}

impl Retarget {
    /// What is wrong with the first frame as a standing biped ([`check::upright_of`], the feet
    /// as far off the ground as `clip`'s are on the `source` rig, times the scale); empty when it
    /// stands. Takes the rigs [`retarget`] was given, so none is built again (building one
    /// samples a skeleton-only file's whole first clip, or skins the rest pose); a skeleton-only
    /// character's rig stands on its own first clip, so the output gets its own rig then.
    pub fn not_upright(&self, source: &Rig, target: &Rig, clip: &Clip) -> Result<Vec<String>> {
        let expected = check::foot_clearance_of(source, clip)?.map(|c| c * self.result.scale);
        if self.asset.meshes.is_empty() {
            check::upright(&self.asset, &self.asset.clips[0], expected)
        } else {
            check::upright_of(target, &self.asset.clips[0], expected)
        }
    }

    /// Refuses a result that does not stand (`wrong` from [`Retarget::not_upright`] not empty):
    /// `CHARACTER: ELEMENT: does not stand upright: WHAT; nothing written (ALLOW writes it
    /// anyway)NOTE`, with `note` called only then (it may add the map used). `Ok` when it stands.
    pub fn refuse_unless_upright(
        &self,
        wrong: &[String],
        element: &str,
        allow: &str,
        note: impl FnOnce() -> String,
    ) -> Result<()> {
        if wrong.is_empty() {
            return Ok(());
        }
        Err(Error::format(
            &self.asset.source,
            element,
            format!(
                "does not stand upright: {}; nothing written ({allow} writes it anyway){}",
                wrong.join("; "),
                note()
            ),
        ))
    }

    /// The joint map used, as JSON for a user's [`JointMap`] ([`retarget::map_json`]); `motion`
    /// is the source skeleton, `target` the character's rig.
    pub fn map_json(&self, motion: &Skeleton, target: &Rig) -> serde_json::Value {
        retarget::map_json(
            &self.result.pairs,
            motion,
            &self.asset.skeleton,
            &target.candidates,
        )
    }

    /// Writes the character with the clip to `path` (.glb or .gltf) through a temporary file.
    pub fn save(&self, path: &Path) -> Result<()> {
        output::write_atomic(path, |tmp| crate::io::gltf::save(tmp, &self.asset))
    }
}
