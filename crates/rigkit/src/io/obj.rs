//! Wavefront OBJ export of triangle meshes (positions, normals, faces), for looking at results in
//! any 3D tool.

use std::io::Write;
use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};

/// One named mesh: positions, normals (same length, or empty) and triangle indices.
pub type ObjMesh<'a> = (&'a str, &'a [Vec3], &'a [Vec3], &'a [u32]);

/// Writes the meshes as objects of one OBJ file.
pub fn write(path: &Path, meshes: &[ObjMesh]) -> Result<()> {
    let io = |e| Error::io(path, e);
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    write_to(&mut out, meshes).map_err(io)?;
    out.flush().map_err(io)
}

/// Writes OBJ text to any writer. Indices beyond a mesh's vertices are an error.
pub fn write_to(out: &mut impl Write, meshes: &[ObjMesh]) -> std::io::Result<()> {
    let mut base = 1usize;
    for (name, positions, normals, indices) in meshes {
        if let Some(&i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(std::io::Error::other(format!(
                "mesh '{name}': index {i} beyond {} vertices",
                positions.len()
            )));
        }
        writeln!(out, "o {name}")?;
        for p in positions.iter() {
            writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
        }
        let with_normals = normals.len() == positions.len();
        if with_normals {
            for n in normals.iter() {
                writeln!(out, "vn {} {} {}", n.x, n.y, n.z)?;
            }
        }
        for t in indices.chunks_exact(3) {
            let [a, b, c] = [
                t[0] as usize + base,
                t[1] as usize + base,
                t[2] as usize + base,
            ];
            if with_normals {
                writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")?;
            } else {
                writeln!(out, "f {a} {b} {c}")?;
            }
        }
        base += positions.len();
    }
    Ok(())
}
