//! glTF 2.0 import (`.gltf` with external or data-URI buffers, and `.glb`).
//!
//! What the [`Asset`] holds:
//! - **Skeleton**: every node of the file is a joint (also nodes outside any scene), with the
//!   node's TRS (or its decomposed matrix) as rest pose, so that FK yields world matrices. Unnamed
//!   nodes are called `node{index}`. glTF allows duplicate names; joint names must be unique, so
//!   nodes are named in file order and a node whose name is already taken gets `.{index}`
//!   appended (`Hips`, `Hips.7`), repeatedly if that is taken too. The skeleton keeps the map to
//!   node indices ([`Skeleton::source_index`](crate::Skeleton::source_index)). A node matrix
//!   must be affine; shear, which TRS cannot hold, is dropped by the decomposition.
//! - **Skins**: one per file skin, joints as skeleton joints; identity where the file gives no
//!   inverse bind matrices.
//! - **Meshes**: one [`SkinnedMesh`](crate::skin::SkinnedMesh) per triangle primitive per mesh
//!   node, in depth-first pre-order of the default scene (scene 0 if none is set; children in
//!   array order, primitives in order), then mesh nodes outside that scene in node order. Strips
//!   and fans become triangle lists; point and line primitives are skipped. All `JOINTS_n` /
//!   `WEIGHTS_n` sets of a skinned primitive are concatenated into influences of width `4 * sets`.
//! - **Clips**: one per animation (named after it, or `animation{index}`), with translation,
//!   rotation and scale channels; morph-target weight channels are skipped. Rotation keys are
//!   normalised (normalised-integer outputs converted first); cubic-spline tangents are kept.
//!
//! Files that require an extension changing geometry (Draco, meshopt) are refused.
//!
//! Nothing in a file can make the loader panic: accessors are read by a bounds-checked reader of
//! our own (see `accessor.rs`), and every error names the file, the element and the problem.
//! The loader decodes at most 16 components per buffer byte (at least 2^24): each mesh instance
//! gets its own copy of its vertices, so a file that instances a mesh more often than that is
//! refused rather than allowed to exhaust memory.

mod accessor;
mod anims;
mod container;
mod crowd;
mod export;
mod extras;
mod meshes;
mod nodes;
mod skins;

use std::path::Path;

use gltf::json;

pub use container::{external_uris, percent_decode};
pub use crowd::{animated_joints, crowd_to_glb, CrowdBake};
pub use export::{save, to_glb, to_gltf_json};
pub use extras::{Attribute, Extras, Image, PrimitiveExtras};

use super::Asset;
use crate::error::{Error, Result};
use container::External;

/// A parsed document with its buffers and the file name used in errors.
struct Doc<'a> {
    file: &'a str,
    root: &'a json::Root,
    buffers: &'a [std::borrow::Cow<'a, [u8]>],
    /// Components the readers may still decode (see `accessor::MIN_DECODE_BUDGET`).
    budget: std::cell::Cell<u64>,
    /// What each clip keeps, applied as it is read.
    clips: crate::io::ClipStorage,
}

impl Doc<'_> {
    fn err(&self, element: impl std::fmt::Display, problem: impl Into<String>) -> Error {
        Error::format(self.file, element.to_string(), problem)
    }

    /// Re-labels an error from a validating constructor (`Track::new`, ...) with our element name.
    fn within(&self, element: impl std::fmt::Display, e: Error) -> Error {
        match e {
            Error::Invalid {
                element: inner,
                problem,
            } => self.err(element, format!("{inner}: {problem}")),
            other => other,
        }
    }
}

/// Loads a `.gltf` or `.glb` file; external buffers are resolved beside it. Clips keep their
/// playback layout only ([`crate::io::ClipStorage::Playback`]).
pub fn load(path: &Path) -> Result<Asset> {
    load_storing(path, crate::io::ClipStorage::Playback)
}

/// [`load`] with each clip stored as `clips` says, as it is read.
pub fn load_storing(path: &Path, clips: crate::io::ClipStorage) -> Result<Asset> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let expect_glb = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let base = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    parse(
        &bytes,
        &path.display().to_string(),
        &External::Dir(base),
        expect_glb,
        clips,
    )
}

/// Loads glTF JSON or GLB from memory (fuzzing, WebAssembly). `name` is used in errors; external
/// buffer files are read from `base_dir`, and are an error without it.
pub fn load_slice(bytes: &[u8], name: &str, base_dir: Option<&Path>) -> Result<Asset> {
    let external = base_dir.map_or(External::None, External::Dir);
    parse(bytes, name, &external, false, Default::default())
}

/// Loads glTF JSON or GLB from memory with the files it refers to given by name (what a browser
/// hands over when several files are picked or dropped together): a buffer or image URI is
/// matched to the file named like its last path segment. A buffer not among `files` is an error
/// naming `name`, the buffer and the URI.
pub fn load_slice_with_files(
    bytes: &[u8],
    name: &str,
    files: &[(String, Vec<u8>)],
) -> Result<Asset> {
    parse(
        bytes,
        name,
        &External::Named(files),
        false,
        Default::default(),
    )
}

fn decode_budget(buffers: &[std::borrow::Cow<[u8]>]) -> u64 {
    let bytes: u64 = buffers.iter().map(|b| b.len() as u64).sum();
    bytes
        .saturating_mul(accessor::BUDGET_PER_BUFFER_BYTE)
        .max(accessor::MIN_DECODE_BUDGET)
}

fn parse(
    bytes: &[u8],
    file: &str,
    external: &External,
    expect_glb: bool,
    clips: crate::io::ClipStorage,
) -> Result<Asset> {
    let container = container::parse(bytes, file, external, expect_glb)?;
    let doc = Doc {
        file,
        root: &container.root,
        buffers: &container.buffers,
        budget: std::cell::Cell::new(decode_budget(&container.buffers)),
        clips,
    };
    let skeleton = nodes::skeleton(&doc)?;
    let skins = skins::skins(&doc, &skeleton)?;
    let meshes = meshes::meshes(&doc, &skeleton, &skins)?;
    let clips = anims::clips(&doc, &skeleton)?;
    let extras = extras::extras(&doc, container.raw, &meshes, external);
    Ok(Asset {
        source: file.to_string(),
        skeleton,
        skins,
        meshes,
        clips,
        bvh: None,
        extras: Some(Box::new(extras)),
    })
}
