//! What a joint's name says about its humanoid role, across the common naming conventions:
//! CMU/MotionBuilder (`LeftUpLeg`, `LHipJoint`), Mixamo (`mixamorig:LeftForeArm`), 3ds Max Biped
//! (`Bip01 L Thigh`), Blender and Rigify (`upper_arm.L`, `DEF-thigh.R`, `_l`/`_r`), Unreal
//! (`thigh_l`, `calf_r`, `ball_l`, `spine_01`), Unity Humanoid (`LeftUpperLeg`, `UpperChest`) and
//! numbered game rigs (`leg_joint_L_2`).

use super::{Role, Side};

/// Words that carry no meaning for the role (rig prefixes, "joint", "skeleton").
const NOISE: [&str; 8] = [
    "bip",
    "def",
    "org",
    "mixamorig",
    "skeleton",
    "joint",
    "b",
    "jnt",
];

/// Part words that may carry a glued side letter (`lhand`, `rfingers`).
const GLUED: [&str; 8] = [
    "hand", "fingers", "thumb", "hipjoint", "foot", "toe", "arm", "leg",
];

/// Lower-case words of a name: camelCase, digits and punctuation split; namespace (`a:b`) and a
/// loader's disambiguation suffix (`Head.12`, `Bone.001`) dropped. Returns the side, the other
/// words and whether a number was among them.
pub(crate) fn words(name: &str) -> (Option<Side>, Vec<String>, bool) {
    let name = name.rsplit(':').next().unwrap_or(name);
    let name = match name.rsplit_once('.') {
        Some((stem, digits))
            if !stem.is_empty()
                && !digits.is_empty()
                && digits.bytes().all(|b| b.is_ascii_digit()) =>
        {
            stem
        }
        _ => name,
    };
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    let chars: Vec<char> = name.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        let boundary = if !c.is_alphanumeric() {
            true
        } else if let Some(&p) = i.checked_sub(1).and_then(|k| chars.get(k)) {
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_lowercase());
            (p.is_lowercase() && c.is_uppercase())
                || (p.is_ascii_digit() != c.is_ascii_digit())
                || (p.is_uppercase() && c.is_uppercase() && next_lower)
        } else {
            false
        };
        if boundary && !cur.is_empty() {
            out.push(std::mem::take(&mut cur).to_lowercase());
        }
        if c.is_alphanumeric() {
            cur.push(c);
        }
    }
    if !cur.is_empty() {
        out.push(cur.to_lowercase());
    }
    let mut side = None;
    let mut numbered = false;
    let mut kept = Vec::new();
    for w in out {
        match w.as_str() {
            "l" | "left" => side = Some(Side::Left),
            "r" | "right" => side = Some(Side::Right),
            _ if w.chars().all(|c| c.is_ascii_digit()) => numbered = true,
            _ if NOISE.contains(&w.as_str()) => {}
            _ => match w.split_at(1) {
                ("l", rest) if GLUED.contains(&rest) => {
                    side = Some(Side::Left);
                    kept.push(rest.to_string())
                }
                ("r", rest) if GLUED.contains(&rest) => {
                    side = Some(Side::Right);
                    kept.push(rest.to_string())
                }
                _ => kept.push(w),
            },
        }
    }
    (side, kept, numbered)
}

/// A limb of a numbered chain.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub(crate) enum Limb {
    Leg,
    Arm,
}

/// What a name alone says: a role, membership of a numbered limb chain (`leg_joint_L_2`), or
/// a joint of the spine between hips and head.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Guess {
    Role(Role),
    Chain(Limb, Side),
    Spine,
}

/// The guess for one name; `has_collar(side)`: the skeleton has a collar/clavicle joint on
/// that side (then a "shoulder" is the upper arm, as in 3ds Max Biped rigs).
pub(crate) fn guess(name: &str, has_collar: &dyn Fn(Side) -> bool) -> Option<Guess> {
    let lower = name.to_ascii_lowercase();
    if lower.contains("hipjoint")
        || lower.contains("ik")
        || lower.contains("control")
        || lower.contains("slot")
        || lower.contains("pole")
        || lower.contains("target")
    {
        return None;
    }
    let (side, w, numbered) = words(name);
    let key = w.join("");
    use Role::*;
    let Some(s) = side else {
        return match key.as_str() {
            "hips" | "pelvis" | "hip" => Some(Guess::Role(Hips)),
            "head" => Some(Guess::Role(Head)),
            "neck" if !numbered => Some(Guess::Role(Neck)),
            "spine" | "lowerback" | "torso" | "chest" | "neck" | "upperchest" | "abdomen"
            | "belly" => Some(Guess::Spine),
            _ => None,
        };
    };
    let role = match key.as_str() {
        "upleg" | "upperleg" | "thigh" | "hip" => UpperLeg(s),
        "leg" | "arm" if numbered => {
            return Some(Guess::Chain(
                if key == "leg" { Limb::Leg } else { Limb::Arm },
                s,
            ))
        }
        "leg" | "knee" | "lowerleg" | "calf" | "shin" => LowerLeg(s),
        "foot" | "ankle" => Foot(s),
        "toebase" | "toe" | "toes" | "ball" => Toes(s),
        "collar" | "clavicle" => Shoulder(s),
        "shoulder" if has_collar(s) => UpperArm(s),
        "shoulder" => Shoulder(s),
        "arm" | "upperarm" => UpperArm(s),
        "forearm" | "lowerarm" | "elbow" => LowerArm(s),
        "hand" | "wrist" => Hand(s),
        _ => return None,
    };
    Some(Guess::Role(role))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn role(n: &str) -> Option<Role> {
        match guess(n, &|_| false) {
            Some(Guess::Role(r)) => Some(r),
            _ => None,
        }
    }

    #[test]
    fn names_of_common_rigs_get_roles() {
        use Role::*;
        use Side::*;
        // CMU / MotionBuilder
        assert_eq!(role("LeftUpLeg"), Some(UpperLeg(Left)));
        assert_eq!(role("LHipJoint"), None);
        assert_eq!(role("lhand"), Some(Hand(Left)));
        // Mixamo
        assert_eq!(role("mixamorig:RightForeArm"), Some(LowerArm(Right)));
        assert_eq!(role("mixamorig:LeftToeBase"), Some(Toes(Left)));
        // 3ds Max Biped
        assert_eq!(role("Bip01 L Thigh"), Some(UpperLeg(Left)));
        assert_eq!(role("Bip01 R Toe0"), Some(Toes(Right)));
        // Blender / Rigify, with and without a loader's suffix
        assert_eq!(role("DEF-upper_arm.L"), Some(UpperArm(Left)));
        assert_eq!(role("upperleg.r"), Some(UpperLeg(Right)));
        assert_eq!(role("Arm.L.26"), Some(UpperArm(Left)));
        assert_eq!(role("shin.R"), Some(LowerLeg(Right)));
        assert_eq!(role("kneeIK.l"), None);
        assert_eq!(role("PoleTarget.L"), None);
        // Unreal
        assert_eq!(role("calf_l"), Some(LowerLeg(Left)));
        assert_eq!(role("ball_r"), Some(Toes(Right)));
        assert_eq!(role("clavicle_l"), Some(Shoulder(Left)));
        assert!(matches!(guess("spine_01", &|_| false), Some(Guess::Spine)));
        // Unity Humanoid
        assert_eq!(role("LeftUpperLeg"), Some(UpperLeg(Left)));
        assert_eq!(role("RightLowerArm"), Some(LowerArm(Right)));
        assert_eq!(role("LeftToes"), Some(Toes(Left)));
        assert!(matches!(
            guess("UpperChest", &|_| false),
            Some(Guess::Spine)
        ));
        assert!(matches!(
            guess("leg_joint_L_2", &|_| false),
            Some(Guess::Chain(Limb::Leg, Left))
        ));
        assert!(matches!(
            guess("LeftShoulder", &|_| true),
            Some(Guess::Role(UpperArm(Left)))
        ));
    }
}
