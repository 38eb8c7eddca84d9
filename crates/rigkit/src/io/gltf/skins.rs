//! Skins: joints as skeleton joints, inverse bind matrices checked to be finite and affine.

use glam::{Affine3A, Mat4};
use gltf::json::accessor::Type;

use super::accessor::Floats;
use super::nodes::is_affine;
use super::Doc;
use crate::error::Result;
use crate::skeleton::Skeleton;
use crate::skin::Skin;

pub(super) fn skins(doc: &Doc, skeleton: &Skeleton) -> Result<Vec<Skin>> {
    let mut out = Vec::with_capacity(doc.root.skins.len());
    for (k, skin) in doc.root.skins.iter().enumerate() {
        let mut joints = Vec::with_capacity(skin.joints.len());
        for (i, node) in skin.joints.iter().enumerate() {
            let n = node.value();
            if n >= skeleton.len() {
                return Err(doc.err(
                    format!("skin {k} joint {i}"),
                    format!("node {n} is out of range (the file has {})", skeleton.len()),
                ));
            }
            joints.push(skeleton.joint_of_source(n) as u32);
        }
        let inverse_binds = match skin.inverse_bind_matrices {
            None => vec![Affine3A::IDENTITY; joints.len()],
            Some(a) => {
                let what = format!("skin {k} inverseBindMatrices");
                let m = doc.read_f32(a.value(), &what, Type::Mat4, Floats::F32)?;
                if m.len() / 16 < joints.len() {
                    return Err(doc.err(
                        format!("skin {k}"),
                        format!(
                            "accessor {} has {} inverse bind matrices for {} joints",
                            a.value(),
                            m.len() / 16,
                            joints.len()
                        ),
                    ));
                }
                let mut binds = Vec::with_capacity(joints.len());
                for (i, c) in m.chunks_exact(16).take(joints.len()).enumerate() {
                    let c: &[f32; 16] = c.try_into().map_err(|_| doc.err(&what, "short matrix"))?;
                    let element = || format!("skin {k} joint {i}");
                    if let Some(x) = c.iter().find(|x| !x.is_finite()) {
                        return Err(doc.err(
                            element(),
                            format!("inverse bind matrix has a non-finite entry ({x})"),
                        ));
                    }
                    if !is_affine(c) {
                        return Err(doc.err(
                            element(),
                            format!(
                                "inverse bind matrix is not affine (bottom row {:?})",
                                [c[3], c[7], c[11], c[15]]
                            ),
                        ));
                    }
                    binds.push(Affine3A::from_mat4(Mat4::from_cols_array(c)));
                }
                binds
            }
        };
        let name = skin.name.clone().unwrap_or_else(|| format!("skin{k}"));
        out.push(
            Skin::new(name, joints, inverse_binds, skeleton.len())
                .map_err(|e| doc.within(format!("skin {k}"), e))?,
        );
    }
    Ok(out)
}
