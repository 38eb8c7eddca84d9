//! A motion database from a set of takes, the step `rigkit motion db` and `rigkit.batch`'s
//! `motion_db` operation share.

use std::path::PathBuf;

use crate::io::Asset;
use crate::motion::database::{tags_from_name, BuildOptions, ClipSource, Database};
use crate::{Error, Result};

/// Builds a [`Database`] from every clip of `assets` (loaded from `files`, in that order), at
/// `rate` frames per second, each clip also mirrored when `mirror`. A clip's name is its file's
/// stem; its tags are read from that name ([`tags_from_name`]) plus each `FILE_STEM=tag` of
/// `tags`. A file without a clip, or a tag naming no file, is refused.
pub fn motion_db(
    assets: &[Asset],
    files: &[PathBuf],
    tags: &[String],
    mirror: bool,
    rate: f32,
) -> Result<Database> {
    if assets.len() != files.len() {
        return Err(Error::invalid(
            "motion database",
            format!("{} files for {} assets", files.len(), assets.len()),
        ));
    }
    let stems: Vec<String> = files
        .iter()
        .map(|p| {
            p.file_stem().map_or_else(
                || p.display().to_string(),
                |s| s.to_string_lossy().to_string(),
            )
        })
        .collect();
    let mut clip_tags: Vec<Vec<String>> = stems.iter().map(|s| tags_from_name(s)).collect();
    for t in tags {
        let (stem, tag) = t
            .split_once('=')
            .ok_or_else(|| Error::invalid(format!("--tag {t}"), "expected FILE_STEM=tag"))?;
        let i = stems.iter().position(|s| s == stem).ok_or_else(|| {
            Error::invalid(format!("--tag {t}"), format!("no clip file named {stem}"))
        })?;
        clip_tags[i].push(tag.to_string());
    }
    let mut sources = Vec::new();
    for (i, a) in assets.iter().enumerate() {
        if a.clips.is_empty() {
            return Err(Error::format(
                files[i].display().to_string(),
                "clips",
                "the file has no clip",
            ));
        }
        for c in &a.clips {
            sources.push(ClipSource {
                name: &stems[i],
                skeleton: &a.skeleton,
                clip: c,
                tags: &clip_tags[i],
            });
        }
    }
    let options = BuildOptions {
        mirror,
        frame_rate: rate,
        ..Default::default()
    };
    Database::build(&sources, &options)
}
