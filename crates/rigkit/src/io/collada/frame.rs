//! `<asset>`'s up axis and unit, and the change of basis to rigkit's Y-up metres.
//!
//! Every matrix is converted (`K M K⁻¹` with `K` = up-axis rotation × unit scale) rather than a
//! rotation being put above the roots: the skeleton then has the file's joints and no extra one,
//! local rotations stay rotations, and node, animation, inverse-bind and vertex data all go
//! through the same map.

use glam::{Mat3, Mat4, Vec3};
use roxmltree::Node;

use super::doc::{child, Doc};
use crate::error::Result;

#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    /// File axes to Y-up axes.
    rotation: Mat3,
    /// File units to metres.
    scale: f32,
}

impl Frame {
    /// Reads `<asset><unit meter>` (default 1) and `<asset><up_axis>` (default Y_UP).
    pub fn read(doc: &Doc, root: Node) -> Result<Frame> {
        let Some(asset) = child(root, "asset") else {
            return Ok(Frame {
                rotation: Mat3::IDENTITY,
                scale: 1.0,
            });
        };
        let scale = match child(asset, "unit").and_then(|u| u.attribute("meter").map(|m| (u, m))) {
            None => 1.0,
            Some((unit, m)) => match m.trim().parse::<f32>() {
                Ok(s) if s.is_finite() && s > 0.0 => s,
                _ => return Err(doc.err(unit, format!("meter='{m}' is not a positive number"))),
            },
        };
        let axis = child(asset, "up_axis").map(|n| (n, n.text().unwrap_or("").trim()));
        let rotation = match axis {
            None | Some((_, "Y_UP")) => Mat3::IDENTITY,
            // (x, y, z) -> (x, z, -y): -90° about X, written exactly.
            Some((_, "Z_UP")) => Mat3::from_cols(Vec3::X, -Vec3::Z, Vec3::Y),
            // (x, y, z) -> (-y, x, z): +90° about Z.
            Some((_, "X_UP")) => Mat3::from_cols(Vec3::Y, -Vec3::X, Vec3::Z),
            Some((n, other)) => {
                return Err(doc.err(n, format!("'{other}' is not X_UP, Y_UP or Z_UP")))
            }
        };
        Ok(Frame { rotation, scale })
    }

    /// A transform matrix in file space to the same transform in Y-up metres.
    pub fn matrix(&self, m: Mat4) -> Mat4 {
        let mut scaled = m;
        scaled.w_axis = (m.w_axis.truncate() * self.scale).extend(m.w_axis.w);
        let k = Mat4::from_mat3(self.rotation);
        k * scaled * k.transpose()
    }

    pub fn point(&self, p: Vec3) -> Vec3 {
        self.rotation * (p * self.scale)
    }

    pub fn direction(&self, v: Vec3) -> Vec3 {
        self.rotation * v
    }
}
