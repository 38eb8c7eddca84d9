//! From the file's axes and unit to rigkit's Y-up metres: a rotation that permutes axes and a
//! uniform scale, applied by conjugation so that every local transform stays a local transform.

use glam::{Affine3A, Mat3, Quat, Vec3};
use ufbx::{CoordinateAxis, Scene};

use super::{FbxOptions, UpAxis};
use crate::error::{Error, Result};
use crate::math::Transform;

/// How the file's coordinates map to rigkit's: `p' = scale * rotation * p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Metres per file unit.
    pub unit_meters: f32,
    /// Which file axis is up (as stated by the file or given by the caller).
    pub up: UpAxis,
    /// Where each source of the two above came from: `true` when the file stated it.
    pub unit_from_file: bool,
    /// Whether the file stated the up axis.
    pub up_from_file: bool,
    rotation: Mat3,
    /// `rotation` with its entries' signs dropped: how scale components move between axes.
    permutation: Mat3,
    quat: Quat,
}

fn axis_vector(a: CoordinateAxis) -> Option<Vec3> {
    Some(match a {
        CoordinateAxis::PositiveX => Vec3::X,
        CoordinateAxis::NegativeX => Vec3::NEG_X,
        CoordinateAxis::PositiveY => Vec3::Y,
        CoordinateAxis::NegativeY => Vec3::NEG_Y,
        CoordinateAxis::PositiveZ => Vec3::Z,
        CoordinateAxis::NegativeZ => Vec3::NEG_Z,
        CoordinateAxis::Unknown => return None,
    })
}

impl Frame {
    /// Reads `GlobalSettings` (`UnitScaleFactor`, `UpAxis`/`FrontAxis`/`CoordAxis` and their signs);
    /// `options` overrides either. A file that states neither a unit nor an up axis, with no
    /// override, is refused rather than guessed.
    pub fn read(file: &str, scene: &Scene, options: &FbxOptions) -> Result<Frame> {
        let props = &scene.settings.props;
        let stated = |name: &str| props.props.iter().any(|p| p.name == name);
        let unit_from_file = stated("UnitScaleFactor");
        let unit_meters = match options.unit_meters {
            Some(u) => u,
            None if unit_from_file => scene.settings.unit_meters as f32,
            None => {
                return Err(Error::format(
                    file,
                    "GlobalSettings",
                    "states no UnitScaleFactor; give the unit (--units METRES_PER_UNIT)",
                ))
            }
        };
        if !(unit_meters.is_finite() && unit_meters > 0.0) {
            return Err(Error::format(
                file,
                "GlobalSettings: UnitScaleFactor",
                format!("{unit_meters} metres per unit is not a positive number"),
            ));
        }
        let up_from_file = stated("UpAxis");
        let axes = scene.settings.axes;
        let (right, up_v, front, up) = match options.up {
            Some(UpAxis::Y) => (Vec3::X, Vec3::Y, Vec3::Z, UpAxis::Y),
            Some(UpAxis::Z) => (Vec3::X, Vec3::Z, Vec3::NEG_Y, UpAxis::Z),
            Some(UpAxis::X) => {
                return Err(Error::invalid(
                    "up axis",
                    "X up is read from files only; give y or z",
                ))
            }
            None if up_from_file => {
                let (Some(r), Some(u), Some(f)) = (
                    axis_vector(axes.right),
                    axis_vector(axes.up),
                    axis_vector(axes.front),
                ) else {
                    return Err(Error::format(
                        file,
                        "GlobalSettings",
                        "coordinate axes are incomplete; give the up axis (--up y|z)",
                    ));
                };
                let up = if u.y.abs() > 0.5 {
                    UpAxis::Y
                } else if u.z.abs() > 0.5 {
                    UpAxis::Z
                } else {
                    UpAxis::X
                };
                (r, u, f, up)
            }
            None => {
                return Err(Error::format(
                    file,
                    "GlobalSettings",
                    "states no UpAxis; give the up axis (--up y|z)",
                ))
            }
        };
        // Rows: the file's right, up and front directions become +X, +Y and +Z.
        let rotation = Mat3::from_cols(right, up_v, front).transpose();
        let det = rotation.determinant();
        if (det - 1.0).abs() > 1e-4 {
            return Err(Error::format(
                file,
                "GlobalSettings",
                if (det + 1.0).abs() < 1e-4 {
                    "the coordinate system is left-handed, which is not supported".to_string()
                } else {
                    "the coordinate axes repeat an axis".to_string()
                },
            ));
        }
        Ok(Frame {
            unit_meters,
            up,
            unit_from_file: unit_from_file && options.unit_meters.is_none(),
            up_from_file: up_from_file && options.up.is_none(),
            rotation,
            permutation: Mat3::from_cols(
                rotation.x_axis.abs(),
                rotation.y_axis.abs(),
                rotation.z_axis.abs(),
            ),
            quat: Quat::from_mat3(&rotation).normalize(),
        })
    }

    /// A point in file coordinates, in rigkit's.
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.unit_meters * (self.rotation * p)
    }

    /// A direction (normal) in file coordinates, in rigkit's.
    pub fn direction(&self, d: Vec3) -> Vec3 {
        self.rotation * d
    }

    /// A local transform: translation converted as a point, rotation conjugated, scale permuted.
    pub fn transform(&self, t: Transform) -> Transform {
        Transform {
            translation: self.point(t.translation),
            rotation: (self.quat * t.rotation * self.quat.conjugate()).normalize(),
            scale: self.permutation * t.scale,
        }
    }

    /// A matrix between two file spaces (e.g. an inverse bind matrix), conjugated.
    pub fn matrix(&self, m: Affine3A) -> Affine3A {
        let to =
            Affine3A::from_mat3(self.rotation * Mat3::from_diagonal(Vec3::splat(self.unit_meters)));
        to * m * to.inverse()
    }
}
