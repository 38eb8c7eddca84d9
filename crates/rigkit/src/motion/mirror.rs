//! Left/right mirroring: joints paired by name, poses reflected through the YZ plane (x → -x).

use glam::{Quat, Vec3};

use crate::math::Transform;
use crate::skeleton::Skeleton;

/// The name of the joint on the other side, by the usual conventions: `Left`/`Right` anywhere
/// (any case), an `L`/`R` prefix before a capital (`LHipJoint`), and `_L`/`.L`/`_l`/`.l`
/// suffixes or prefixes like `L_`. Names without a side map to themselves.
pub fn opposite_name(name: &str) -> String {
    for (a, b) in [
        ("Left", "Right"),
        ("left", "right"),
        ("LEFT", "RIGHT"),
        ("Right", "Left"),
        ("right", "left"),
        ("RIGHT", "LEFT"),
    ] {
        if name.contains(a) {
            return name.replacen(a, b, 1);
        }
    }
    let bytes = name.as_bytes();
    if bytes.len() >= 2 && (bytes[0] == b'L' || bytes[0] == b'R') {
        let next = bytes[1];
        if next.is_ascii_uppercase() || next == b'_' || next == b'.' {
            let side = if bytes[0] == b'L' { "R" } else { "L" };
            return format!("{side}{}", &name[1..]);
        }
    }
    for (a, b) in [
        ("_L", "_R"),
        ("_R", "_L"),
        (".L", ".R"),
        (".R", ".L"),
        ("_l", "_r"),
        ("_r", "_l"),
        (".l", ".r"),
        (".r", ".l"),
    ] {
        if let Some(stem) = name.strip_suffix(a) {
            return format!("{stem}{b}");
        }
    }
    name.to_string()
}

/// For each joint, the joint on the other side (itself when unpaired or when its pair is missing).
pub fn mirror_map(skeleton: &Skeleton) -> Vec<usize> {
    (0..skeleton.len())
        .map(|j| skeleton.find(&opposite_name(skeleton.name(j))).unwrap_or(j))
        .collect()
}

/// Reflects a translation through the YZ plane.
pub fn reflect_vector(v: Vec3) -> Vec3 {
    Vec3::new(-v.x, v.y, v.z)
}

/// Reflects a rotation through the YZ plane: `M R M` with `M = diag(-1, 1, 1)`, whose axis is
/// `(x, -y, -z)` for the same angle.
pub fn reflect_rotation(q: Quat) -> Quat {
    Quat::from_xyzw(q.x, -q.y, -q.z, q.w)
}

/// Writes the mirror of `local` into `out`: joint `j` takes the reflected transform of its pair.
pub fn mirror_pose(map: &[usize], local: &[Transform], out: &mut [Transform]) {
    for (j, o) in out.iter_mut().enumerate() {
        let s = &local[map[j]];
        *o = Transform {
            translation: reflect_vector(s.translation),
            rotation: reflect_rotation(s.rotation),
            scale: s.scale,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_pair_up() {
        for (a, b) in [
            ("LeftUpLeg", "RightUpLeg"),
            ("LHipJoint", "RHipJoint"),
            ("mixamorig:LeftHand", "mixamorig:RightHand"),
            ("hand_l", "hand_r"),
            ("Thigh.R", "Thigh.L"),
            ("Hips", "Hips"),
            ("LowerBack", "LowerBack"),
        ] {
            assert_eq!(opposite_name(a), b);
            assert_eq!(opposite_name(b), a);
        }
    }

    #[test]
    fn reflected_rotation_is_m_r_m() {
        let q = Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let m = glam::Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0));
        let expected = m * glam::Mat3::from_quat(q) * m;
        let got = glam::Mat3::from_quat(reflect_rotation(q));
        assert!((expected - got)
            .abs()
            .to_cols_array()
            .iter()
            .all(|&d| d < 1e-6));
    }
}
