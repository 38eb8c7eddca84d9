//! From bytes to the glTF JSON document and its buffers: GLB chunks, JSON, data URIs and external
//! buffer files.
//!
//! The `gltf` crate parses the JSON into typed structs and decodes data URIs. Its `Document`
//! validation is not used: it indexes accessors before range-checking them (gltf-json 1.4.1
//! panics on a POSITION accessor index out of range), so every index is checked by the readers
//! in this module's siblings instead, with errors in rigkit's terms.

use std::borrow::Cow;
use std::path::Path;

use gltf::json;

use crate::error::{Error, Result};

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// The parsed document and the bytes of each of its buffers, in file order.
pub(super) struct Container<'a> {
    pub root: json::Root,
    /// The GLB BIN chunk is borrowed from the file's bytes, not copied.
    pub buffers: Vec<Cow<'a, [u8]>>,
    /// The arrays kept raw in [`super::Extras`], untyped.
    pub raw: RawArrays,
}

/// The document's arrays that an export passes through unchanged. Only these are read untyped:
/// a whole-document `serde_json::Value` took ~10 bytes of memory per byte of JSON (KayKit_Knight:
/// 1.97 MB of JSON, most of it accessors and animation channels).
#[derive(Default, serde::Deserialize)]
pub(super) struct RawArrays {
    #[serde(default)]
    pub materials: Vec<serde_json::Value>,
    #[serde(default)]
    pub textures: Vec<serde_json::Value>,
    #[serde(default)]
    pub samplers: Vec<serde_json::Value>,
    #[serde(default)]
    pub images: Vec<serde_json::Value>,
}

/// Parses a `.gltf` (JSON) or `.glb` (binary) file. `expect_glb` is set when the file name says
/// `.glb`, so that a wrong magic is reported as such rather than as bad JSON.
pub(super) fn parse<'a>(
    bytes: &'a [u8],
    file: &str,
    external: &External,
    expect_glb: bool,
) -> Result<Container<'a>> {
    let (json_bytes, blob) = if bytes.starts_with(GLB_MAGIC) {
        let (json, blob) = split_glb(bytes, file)?;
        (json, blob)
    } else if expect_glb || bytes.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        let head: Vec<String> = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
        let expected = if expect_glb {
            "a .glb file starts with 'glTF' (glTF JSON belongs in a .gltf file)"
        } else {
            "neither GLB (starts with 'glTF') nor glTF JSON (starts with '{')"
        };
        return Err(Error::format(
            file,
            "header",
            format!(
                "wrong magic: {expected}; first bytes are [{}]",
                head.join(" ")
            ),
        ));
    } else {
        (bytes, None)
    };
    let root: json::Root = json::deserialize::from_slice(json_bytes)
        .map_err(|e| Error::format(file, "JSON", e.to_string()))?;
    check_required_extensions(&root, file)?;
    let raw: RawArrays = serde_json::from_slice(json_bytes)
        .map_err(|e| Error::format(file, "JSON", e.to_string()))?;
    let buffers = load_buffers(&root, file, external, blob)?;
    Ok(Container { root, buffers, raw })
}

/// Extensions that do not change what rigkit reads (materials, textures, lights), or that it
/// handles (KHR_mesh_quantization: integer attributes are accepted).
fn extension_is_supported(name: &str) -> bool {
    name == "KHR_mesh_quantization"
        || name == "KHR_lights_punctual"
        || ["KHR_materials_", "KHR_texture_", "EXT_texture_"]
            .iter()
            .any(|p| name.starts_with(p))
}

/// A required extension that rigkit does not understand (Draco, meshopt) is an error, as the
/// specification asks, rather than silently wrong geometry.
fn check_required_extensions(root: &json::Root, file: &str) -> Result<()> {
    match root
        .extensions_required
        .iter()
        .find(|e| !extension_is_supported(e))
    {
        Some(e) => Err(Error::format(
            file,
            "extensionsRequired",
            format!("extension {e} is not supported"),
        )),
        None => Ok(()),
    }
}

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB into its JSON chunk and optional BIN chunk, checking every length.
fn split_glb<'a>(bytes: &'a [u8], file: &str) -> Result<(&'a [u8], Option<&'a [u8]>)> {
    let err = |element: &str, problem: String| Error::format(file, element, problem);
    let (Some(version), Some(length)) = (read_u32(bytes, 4), read_u32(bytes, 8)) else {
        return Err(err(
            "GLB header",
            format!(
                "truncated GLB: {} bytes, shorter than the 12-byte header",
                bytes.len()
            ),
        ));
    };
    if version != 2 {
        return Err(err(
            "GLB header",
            format!("version {version} is not supported (expected 2)"),
        ));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(err(
            "GLB header",
            format!(
                "truncated GLB: header says {length} bytes, the file has {}",
                bytes.len()
            ),
        ));
    }
    if length < 12 {
        return Err(err(
            "GLB header",
            format!("total length {length} is shorter than the 12-byte header"),
        ));
    }
    let bytes = &bytes[..length];
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    let mut index = 0;
    while at < bytes.len() {
        let element = format!("GLB chunk {index}");
        let (Some(chunk_len), Some(kind)) = (read_u32(bytes, at), read_u32(bytes, at + 4)) else {
            return Err(err(
                &element,
                format!(
                    "truncated GLB: chunk header at byte {at} runs past the end ({length} bytes)"
                ),
            ));
        };
        let start = at + 8;
        let end = start.saturating_add(chunk_len as usize);
        if end > bytes.len() {
            return Err(err(
                &element,
                format!("truncated GLB: chunk of {chunk_len} bytes at byte {start} runs past the end ({length} bytes)"),
            ));
        }
        let data = &bytes[start..end];
        match (index, kind) {
            (0, CHUNK_JSON) => json = Some(data),
            (0, _) => {
                return Err(err(
                    &element,
                    format!(
                        "first chunk has type 0x{kind:08x}, expected JSON (0x{CHUNK_JSON:08x})"
                    ),
                ))
            }
            (_, CHUNK_BIN) if bin.is_none() => bin = Some(data),
            (_, CHUNK_BIN) => {
                return Err(err(
                    &element,
                    "second BIN chunk (at most one is allowed)".to_string(),
                ))
            }
            _ => {} // Unknown chunk types are skipped, as the specification asks.
        }
        at = end.next_multiple_of(4);
        index += 1;
    }
    let json = json.ok_or_else(|| err("GLB", "truncated GLB: no JSON chunk".to_string()))?;
    Ok((json, bin))
}

/// The bytes of every buffer: the GLB BIN chunk, a data URI, or a file beside the document.
fn load_buffers<'a>(
    root: &json::Root,
    file: &str,
    external: &External,
    blob: Option<&'a [u8]>,
) -> Result<Vec<Cow<'a, [u8]>>> {
    let mut out = Vec::with_capacity(root.buffers.len());
    for (i, buffer) in root.buffers.iter().enumerate() {
        let element = format!("buffer {i}");
        let data = match buffer.uri.as_deref() {
            None => match blob {
                Some(b) if i == 0 => Cow::Borrowed(b),
                _ => return Err(Error::format(file, element, "has no uri and is not the GLB BIN chunk (only buffer 0 of a GLB with a BIN chunk may omit it)")),
            },
            Some(uri) if uri.starts_with("data:") => gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), None)
                .map_err(|e| Error::format(file, &element, format!("data URI: {e}")))?
                .0
                .into(),
            Some(uri) => external.read(uri).map_err(|problem| Error::format(file, &element, problem))?.into(),
        };
        let expected = buffer.byte_length.0;
        if (data.len() as u64) < expected {
            return Err(Error::format(
                file,
                element,
                format!("has {} bytes, but byteLength is {expected}", data.len()),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// Where the files a document names by URI (buffers, images) come from.
pub(super) enum External<'a> {
    /// Nowhere: a document read from memory without its files.
    None,
    /// The directory of the document (relative URIs; `file:` URIs are absolute).
    Dir(&'a Path),
    /// Files handed over by name with the document, as a browser gives picked or dropped files
    /// (names only, no directories): a URI matches the file named like its last path segment.
    Named(&'a [(String, Vec<u8>)]),
}

impl External<'_> {
    /// Reads the file a relative URI (percent-encoded) or a `file:` URI names.
    pub(super) fn read(&self, uri: &str) -> Result<Vec<u8>, String> {
        let decoded =
            || percent_decode(uri).ok_or_else(|| format!("uri '{uri}' has a bad percent-encoding"));
        match self {
            External::None => Err(format!(
                "refers to the external file '{uri}', but no base directory was given to resolve it"
            )),
            External::Dir(base) => {
                let decoded = decoded()?;
                let path = match decoded
                    .strip_prefix("file://")
                    .or_else(|| decoded.strip_prefix("file:"))
                {
                    Some(p) => Path::new(p).to_path_buf(),
                    None if decoded.contains(':') => {
                        return Err(format!("uri '{uri}' has an unsupported scheme"))
                    }
                    None => base.join(&decoded),
                };
                std::fs::read(&path).map_err(|e| format!("cannot read '{}': {e}", path.display()))
            }
            External::Named(files) => {
                let decoded = decoded()?;
                let name = decoded.rsplit(['/', '\\']).next().unwrap_or(&decoded);
                match files.iter().find(|(n, _)| n == name) {
                    Some((_, bytes)) => Ok(bytes.clone()),
                    None => {
                        let given: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
                        Err(format!(
                            "refers to the external file '{uri}', which is not among the files opened with it ([{}])",
                            given.join(", ")
                        ))
                    }
                }
            }
        }
    }
}

/// `%XX` escapes to bytes; `None` for a malformed escape or a result that is not UTF-8.
pub fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The relative URIs a `.gltf` document's buffers and images name (not `data:` URIs),
/// percent-decoded and with dot segments removed, as a browser resolves them against the
/// document's URL; sorted, without repeats. URIs with a scheme, absolute ones and ones that climb
/// out of the directory are left out; bytes that are not a JSON document name none.
pub fn external_uris(json: &[u8]) -> Vec<String> {
    let Ok(doc) = serde_json::from_slice::<serde_json::Value>(json) else {
        return Vec::new();
    };
    let mut out: Vec<String> = ["buffers", "images"]
        .iter()
        .filter_map(|list| doc.get(list)?.as_array())
        .flatten()
        .filter_map(|item| item.get("uri")?.as_str())
        .filter(|uri| {
            !uri.get(..5)
                .is_some_and(|s| s.eq_ignore_ascii_case("data:"))
        })
        .filter_map(|uri| relative(&percent_decode(uri)?))
        .collect();
    out.sort();
    out.dedup();
    out
}

/// `uri` with `.` and `..` segments removed as in URL resolution, or `None` if it has a scheme
/// or a backslash, is absolute, or climbs above its directory.
fn relative(uri: &str) -> Option<String> {
    if uri.starts_with('/') || uri.contains(['\\', ':', '\0']) {
        return None;
    }
    let mut parts: Vec<&str> = Vec::new();
    for segment in uri.split('/') {
        match segment {
            "." => {}
            ".." => {
                parts.pop()?;
            }
            s => parts.push(s),
        }
    }
    Some(parts.join("/"))
}
