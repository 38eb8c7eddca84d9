//! The skinning palette: each skin joint's model matrix times its inverse bind matrix.

use glam::Affine3A;

use crate::error::{check_len, Error, Result};

/// The joints that deform a mesh and their inverse bind matrices (glTF's `skin`).
#[derive(Clone, Debug)]
pub struct Skin {
    /// Name of the skin.
    pub name: String,
    /// Skeleton joint of each palette entry.
    pub joints: Vec<u32>,
    /// Inverse bind matrix of each palette entry (identity where the file gives none).
    pub inverse_binds: Vec<Affine3A>,
}

impl Skin {
    /// Validates lengths and finiteness; `joint_count` is the skeleton's.
    pub fn new(
        name: impl Into<String>,
        joints: Vec<u32>,
        inverse_binds: Vec<Affine3A>,
        joint_count: usize,
    ) -> Result<Skin> {
        let name = name.into();
        let element = || format!("skin '{name}'");
        check_len(&element(), inverse_binds.len(), joints.len()).map_err(|_| {
            Error::invalid(
                element(),
                format!(
                    "{} joints but {} inverse bind matrices",
                    joints.len(),
                    inverse_binds.len()
                ),
            )
        })?;
        if let Some(i) = joints.iter().position(|&j| j as usize >= joint_count) {
            return Err(Error::invalid(
                element(),
                format!("joint {i} is node {} of {joint_count}", joints[i]),
            ));
        }
        if let Some(i) = inverse_binds.iter().position(|m| !m.is_finite()) {
            return Err(Error::invalid(
                element(),
                format!("inverse bind matrix {i} is not finite"),
            ));
        }
        Ok(Skin {
            name,
            joints,
            inverse_binds,
        })
    }

    /// Number of joints of the skin.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether the skin has no joints.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }
}

/// `out[i] = model[skin.joints[i]] * skin.inverse_binds[i]`: what the deformers consume.
pub fn palette(skin: &Skin, model: &[Affine3A], out: &mut [Affine3A]) -> Result<()> {
    check_len("palette", out.len(), skin.len())?;
    if let Some(&j) = skin.joints.iter().find(|&&j| j as usize >= model.len()) {
        return Err(Error::invalid(
            "model pose",
            format!(
                "has {} joints, skin '{}' uses joint {j}",
                model.len(),
                skin.name
            ),
        ));
    }
    for ((o, &j), ib) in out.iter_mut().zip(&skin.joints).zip(&skin.inverse_binds) {
        *o = model[j as usize] * *ib;
    }
    Ok(())
}
