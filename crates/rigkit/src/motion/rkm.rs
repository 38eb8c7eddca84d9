//! The `.rkm` file: one motion [`Database`] in a documented little-endian binary layout.
//!
//! ```text
//! offset  size             field
//! 0       8                magic "RIGKITMD"
//! 8       4   u32          version (1)
//! 12      4   u32          frames F
//! 16      4   u32          joints J (the simulation bone included)
//! 20      4   f32          frame rate, frames per second
//! 24      4   u32          length L of the JSON header in bytes
//! 28      4   u32          reserved (0)
//! 32      L'               JSON header (UTF-8), zero-padded to L' = L rounded up to 16:
//!                          {"joints": [{"name", "parent" (null for the root), "rest": [tx, ty, tz,
//!                           qx, qy, qz, qw, sx, sy, sz]}], "ranges": [{"name", "start", "end",
//!                           "mirrored", "tags"}], "roles": {"hips", "legs": [[up, knee, ankle,
//!                           toe] left, [...] right]}}
//! then, each array row-major, f32 unless said:
//!         F*J*3*4          local translations [F][J][3]
//!         F*J*4*4          local rotations [F][J][4], quaternions x, y, z, w
//!         F*J*3*4          local scales [F][J][3]
//!         F*J*3*4          world positions [F][J][3]
//!         F*J*3*4          world velocities [F][J][3], m/s
//!         F*2     u8       contacts [F][2] (left, right), 0 or 1
//! ```
//!
//! Joint 0 is the simulation bone; `parent` indexes the same list, which is parents-first.

use std::io::Write;
use std::path::Path;

use glam::{Quat, Vec3};
use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::math::Transform;
use crate::motion::database::{Database, Range, Roles};
use crate::skeleton::{JointDef, Skeleton};

/// First eight bytes of every `.rkm` file.
pub const MAGIC: &[u8; 8] = b"RIGKITMD";
/// The layout version this code writes and reads.
pub const VERSION: u32 = 1;

/// The file's bytes for `db`.
pub fn to_bytes(db: &Database) -> Vec<u8> {
    let joints: Vec<Value> = (0..db.joints())
        .map(|j| {
            let r = db.skeleton.rest_pose()[j];
            json!({
                "name": db.skeleton.name(j),
                "parent": db.skeleton.parent(j),
                "rest": [r.translation.x, r.translation.y, r.translation.z,
                         r.rotation.x, r.rotation.y, r.rotation.z, r.rotation.w,
                         r.scale.x, r.scale.y, r.scale.z],
            })
        })
        .collect();
    let ranges: Vec<Value> = db
        .ranges
        .iter()
        .map(|r| json!({"name": r.name, "start": r.start, "end": r.end, "mirrored": r.mirrored, "tags": r.tags}))
        .collect();
    let header = json!({
        "joints": joints,
        "ranges": ranges,
        "roles": {"hips": db.roles.hips, "legs": db.roles.legs},
    })
    .to_string();
    let padded = header.len().div_ceil(16) * 16;
    let mut out = Vec::with_capacity(32 + padded + db.local.len() * 64 + db.frames() * 2);
    out.extend_from_slice(MAGIC);
    for v in [VERSION, db.frames() as u32, db.joints() as u32] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&db.frame_rate.to_le_bytes());
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.resize(32 + padded, 0);
    let mut put = |v: &[f32]| {
        for x in v {
            out.extend_from_slice(&x.to_le_bytes());
        }
    };
    for t in &db.local {
        put(&t.translation.to_array());
    }
    for t in &db.local {
        put(&t.rotation.to_array());
    }
    for t in &db.local {
        put(&t.scale.to_array());
    }
    for p in &db.positions {
        put(&p.to_array());
    }
    for v in &db.velocities {
        put(&v.to_array());
    }
    for c in &db.contacts {
        out.push(c[0] as u8);
        out.push(c[1] as u8);
    }
    out
}

/// Writes `db` to `path` (through a temporary file beside it, renamed when complete).
pub fn save(path: &Path, db: &Database) -> Result<()> {
    let bytes = to_bytes(db);
    let tmp = path.with_extension("rkm.partial");
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// Reads a database from a file.
pub fn load(path: &Path) -> Result<Database> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    from_bytes(&bytes, &path.display().to_string())
}

/// Parses the bytes of a `.rkm` file; `file` names it in errors.
pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Database> {
    let bad = |element: &str, problem: String| Error::format(file, element, problem);
    if bytes.len() < 32 || &bytes[..8] != MAGIC {
        return Err(bad(
            "header",
            "not a rigkit motion database (magic RIGKITMD missing)".into(),
        ));
    }
    let u32_at =
        |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let version = u32_at(8);
    if version != VERSION {
        return Err(bad(
            "header",
            format!("version {version}, this reader knows {VERSION}"),
        ));
    }
    let (frames, joints) = (u32_at(12) as usize, u32_at(16) as usize);
    let frame_rate = f32::from_bits(u32_at(20));
    let json_len = u32_at(24) as usize;
    let padded = json_len.div_ceil(16) * 16;
    let fj = frames
        .checked_mul(joints)
        .ok_or_else(|| bad("header", "frame and joint counts overflow".into()))?;
    let expected = 32 + padded + fj * 16 * 4 + frames * 2;
    if bytes.len() != expected {
        return Err(bad(
            "file size",
            format!("{} bytes, the header announces {expected}", bytes.len()),
        ));
    }
    if frames == 0 {
        return Err(bad("header", "no frames (empty database)".into()));
    }
    if !(frame_rate.is_finite() && frame_rate > 0.0) {
        return Err(bad("header", format!("frame rate {frame_rate}")));
    }
    let header: Value = serde_json::from_slice(&bytes[32..32 + json_len])
        .map_err(|e| bad("JSON header", e.to_string()))?;
    let num = |v: &Value, what: &str| -> Result<usize> {
        v.as_u64()
            .map(|x| x as usize)
            .ok_or_else(|| bad("JSON header", format!("{what} is not a count")))
    };
    let jv = header["joints"]
        .as_array()
        .ok_or_else(|| bad("JSON header", "no joints".into()))?;
    if jv.len() != joints {
        return Err(bad(
            "JSON header",
            format!("{} joints, the header says {joints}", jv.len()),
        ));
    }
    let mut defs = Vec::with_capacity(joints);
    for (i, j) in jv.iter().enumerate() {
        let r: Vec<f32> = j["rest"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|x| x.as_f64())
                    .map(|x| x as f32)
                    .collect()
            })
            .unwrap_or_default();
        if r.len() != 10 {
            return Err(bad(&format!("joint {i}"), "rest is not 10 numbers".into()));
        }
        defs.push(JointDef {
            name: j["name"].as_str().unwrap_or("").to_string(),
            parent: if j["parent"].is_null() {
                None
            } else {
                Some(num(&j["parent"], "parent")?)
            },
            rest: Transform {
                translation: Vec3::new(r[0], r[1], r[2]),
                rotation: Quat::from_xyzw(r[3], r[4], r[5], r[6]),
                scale: Vec3::new(r[7], r[8], r[9]),
            },
        });
    }
    let skeleton = Skeleton::new(defs).map_err(|e| e.in_file(file))?;
    if (0..joints).any(|j| skeleton.source_index(j) != j) {
        return Err(bad("JSON header", "joints are not parents-first".into()));
    }
    let mut ranges = Vec::new();
    for r in header["ranges"].as_array().into_iter().flatten() {
        let range = Range {
            name: r["name"].as_str().unwrap_or("").to_string(),
            start: num(&r["start"], "range start")?,
            end: num(&r["end"], "range end")?,
            mirrored: r["mirrored"].as_bool().unwrap_or(false),
            tags: r["tags"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|t| t.as_str().map(str::to_string))
                .collect(),
        };
        if range.start >= range.end || range.end > frames {
            return Err(bad(
                "range",
                format!(
                    "'{}' {}..{} outside 0..{frames}",
                    range.name, range.start, range.end
                ),
            ));
        }
        ranges.push(range);
    }
    let role = |v: &Value| -> Result<usize> {
        let j = num(v, "role")?;
        if j < joints {
            Ok(j)
        } else {
            Err(bad("roles", format!("joint {j} out of range")))
        }
    };
    let roles = header["roles"].clone();
    let mut legs = [[0usize; 4]; 2];
    for (s, leg) in legs.iter_mut().enumerate() {
        for (k, l) in leg.iter_mut().enumerate() {
            *l = role(&roles["legs"][s][k])?;
        }
    }
    let roles = Roles {
        hips: role(&roles["hips"])?,
        legs,
    };

    let mut o = 32 + padded;
    let mut floats = |count: usize| -> Vec<f32> {
        let v = bytes[o..o + count * 4]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        o += count * 4;
        v
    };
    let t = floats(fj * 3);
    let r = floats(fj * 4);
    let s = floats(fj * 3);
    let p = floats(fj * 3);
    let v = floats(fj * 3);
    let local: Vec<Transform> = (0..fj)
        .map(|i| Transform {
            translation: Vec3::from_slice(&t[i * 3..]),
            rotation: Quat::from_slice(&r[i * 4..]),
            scale: Vec3::from_slice(&s[i * 3..]),
        })
        .collect();
    let vec3s = |x: &[f32]| {
        (0..fj)
            .map(|i| Vec3::from_slice(&x[i * 3..]))
            .collect::<Vec<_>>()
    };
    let c0 = 32 + padded + fj * 64;
    let contacts = (0..frames)
        .map(|f| [bytes[c0 + 2 * f] != 0, bytes[c0 + 2 * f + 1] != 0])
        .collect();
    if local.iter().any(|t| !t.is_finite()) {
        return Err(bad("local transforms", "a value is not finite".into()));
    }
    Ok(Database {
        skeleton,
        frame_rate,
        local,
        positions: vec3s(&p),
        velocities: vec3s(&v),
        contacts,
        ranges,
        roles,
    })
}
