//! The viewer's weights display and centre-of-rotation skinning: the weight one bone has on
//! each vertex of a mesh, and every mesh deformed by CoR (`rigkit::skin::cor`), its centres
//! computed once per mesh.

use rigkit::skin::cor::{centres, deform_cor};
use rigkit::skin::Method;
use rigkit::Error;
use wasm_bindgen::prelude::*;

use crate::{js, Scene};

#[wasm_bindgen]
impl Scene {
    /// [`Scene::pose`], then every skinned mesh deformed by centre-of-rotation skinning (the
    /// others follow their node, as in [`Scene::skin`]). Each mesh's centres are computed from
    /// its weights the first time.
    pub fn skin_cor(&mut self) -> Result<(), JsError> {
        self.pose()?;
        // Meshes without a skin (and the buffers' shapes) by the shared path first.
        self.asset
            .deform_frame(Method::Linear, &mut self.frame)
            .map_err(js)?;
        for m in 0..self.asset.meshes.len() {
            let mesh = &self.asset.meshes[m];
            let Some(s) = mesh.skin else { continue };
            if self.cor_centres[m].is_none() {
                let c = centres(&mesh.positions, &mesh.indices, &mesh.influences).map_err(js)?;
                self.cor_centres[m] = Some(c);
            }
            let (Some(cs), Some(palette)) = (&self.cor_centres[m], self.frame.palettes.get(s))
            else {
                continue;
            };
            deform_cor(
                1,
                palette,
                &mesh.influences,
                cs,
                &mesh.positions,
                &mesh.normals,
                &mut self.frame.positions[m],
                &mut self.frame.normals[m],
            )
            .map_err(js)?;
        }
        Ok(())
    }

    /// The weight skeleton joint `joint` has on each vertex of `mesh` (0 where it has none, and
    /// on a mesh without a skin or whose skin leaves the joint out).
    pub fn bone_weights(&self, mesh: usize, joint: usize) -> Result<Vec<f32>, JsError> {
        self.check_mesh(mesh)?;
        if joint >= self.asset.skeleton.len() {
            return Err(js(Error::invalid(
                format!("joint {joint}"),
                format!("the skeleton has {} joints", self.asset.skeleton.len()),
            )));
        }
        let m = &self.asset.meshes[mesh];
        let mut out = vec![0.0f32; m.positions.len()];
        let Some(skin) = m.skin.and_then(|s| self.asset.skins.get(s)) else {
            return Ok(out);
        };
        let k = m.influences.width();
        let (js_, ws) = (m.influences.joints(), m.influences.weights());
        for (v, w) in out.iter_mut().enumerate() {
            for s in v * k..(v + 1) * k {
                if skin.joints.get(js_[s] as usize).copied() == Some(joint as u32) {
                    *w += ws[s];
                }
            }
        }
        Ok(out)
    }
}
