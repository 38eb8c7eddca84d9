//! Automatic skin weights for a whole file: every skinned mesh rebound by bone heat or bone
//! distance ([`crate::skin::heat_weights`], [`crate::skin::distance_weights`]), everything else
//! of the asset kept.

use crate::io::Asset;
use crate::skin::{
    bind_segments, deforming_segments, distance_weights, heat_weights, used_entries, HeatOptions,
};
use crate::{Error, Result};

/// How the weights are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeightMethod {
    /// Bone heat (Baran & Popović 2007), Blender's Automatic Weights, with fallbacks for parts
    /// no bone sees.
    Heat,
    /// Inverse distance to the bone segments (falloff 8).
    Distance,
}

/// Recomputes the influences of every skinned mesh of `asset` (at most `max_influences` per
/// vertex) from the bones its skin's weights use (all of the skin's bones when they use none),
/// decided from the weights as loaded. Returns one line per mesh, `mesh M primitive P ('NAME'):
/// what weighted how many vertices`; an error names the file and mesh, or says there was no
/// skinned mesh.
pub fn reweight(
    asset: &mut Asset,
    method: WeightMethod,
    max_influences: usize,
) -> Result<Vec<String>> {
    if max_influences == 0 {
        return Err(Error::invalid("max influences", "must be at least 1"));
    }
    let source = asset.source.clone();
    let mut report = Vec::new();
    // Bones the file's weights never use (IK targets, slots) are not deform bones: decided from
    // the weights as loaded, before any mesh is rebound.
    let used_by_skin: Vec<Vec<bool>> = (0..asset.skins.len())
        .map(|s| {
            used_entries(
                asset
                    .meshes
                    .iter()
                    .filter(|m| m.skin == Some(s))
                    .map(|m| &m.influences),
                asset.skins[s].len(),
            )
        })
        .collect();
    for index in 0..asset.meshes.len() {
        let mesh = &asset.meshes[index];
        let Some(s) = mesh.skin else { continue };
        let element = format!(
            "mesh {} primitive {} ('{}')",
            mesh.mesh, mesh.primitive, mesh.name
        );
        let skin = asset.skins.get(s).ok_or_else(|| {
            Error::format(
                &source,
                &element,
                format!("uses skin {s} of {}", asset.skins.len()),
            )
        })?;
        let used = &used_by_skin[s];
        let bones = bind_segments(&asset.skeleton, skin);
        let bones = if used.iter().any(|&u| u) {
            deforming_segments(&bones, used)
        } else {
            bones
        };
        let influences = match method {
            WeightMethod::Heat => {
                let options = HeatOptions {
                    max_influences,
                    ..HeatOptions::default()
                };
                let h = heat_weights(&mesh.positions, &mesh.indices, &bones, &options)
                    .map_err(|e| Error::format(&source, &element, e.to_string()))?;
                report.push(format!("{element}: {}", h.report));
                h.influences
            }
            WeightMethod::Distance => {
                let inf = distance_weights(&mesh.positions, None, &bones, max_influences, 8.0)
                    .map_err(|e| Error::format(&source, &element, e.to_string()))?;
                report.push(format!(
                    "{element}: {} vertices by distance to {} bones",
                    mesh.positions.len(),
                    bones.len()
                ));
                inf
            }
        };
        asset.meshes[index].influences = influences;
    }
    if report.is_empty() {
        return Err(Error::format(
            &source,
            "meshes",
            "no skinned mesh to weight",
        ));
    }
    Ok(report)
}
