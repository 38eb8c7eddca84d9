//! Bounds-checked accessor reading. The `gltf` crate's readers index buffer views without checking
//! them against the buffer (and panic on bad ones), so rigkit reads accessors itself: every byte
//! range, stride and sparse index is checked first, and errors name the accessor and its use.

use std::fmt::{self, Display};

use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;

use super::Doc;
use crate::error::Result;

/// What a file may make the loader decode, in components: at least this many, and otherwise
/// [`BUDGET_PER_BUFFER_BYTE`] per buffer byte. Accessors without a buffer view (zero-filled) and
/// accessors shared by many mesh instances could otherwise make a tiny file allocate gigabytes.
pub(super) const MIN_DECODE_BUDGET: u64 = 1 << 24;
pub(super) const BUDGET_PER_BUFFER_BYTE: u64 = 16;

/// "accessor 3 (mesh 0 primitive 0 POSITION)", formatted only when an error needs it.
struct Named<'a> {
    index: usize,
    what: &'a dyn Display,
    sparse: bool,
}

impl Display for Named<'_> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "accessor {} ({})", self.index, self.what)?;
        if self.sparse {
            f.write_str(" sparse")?;
        }
        Ok(())
    }
}

/// The bytes one accessor reads: element `i` starts at `data[i * stride..]`.
struct Layout<'a> {
    data: &'a [u8],
    stride: usize,
    count: usize,
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// Converts one component to f32, applying the specification's normalisation rule when asked.
fn to_f32(c: ComponentType, normalized: bool, b: &[u8]) -> f32 {
    match (c, normalized) {
        (ComponentType::F32, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        (ComponentType::I8, false) => b[0] as i8 as f32,
        (ComponentType::I8, true) => (b[0] as i8 as f32 / 127.0).max(-1.0),
        (ComponentType::U8, false) => b[0] as f32,
        (ComponentType::U8, true) => b[0] as f32 / 255.0,
        (ComponentType::I16, false) => i16::from_le_bytes([b[0], b[1]]) as f32,
        (ComponentType::I16, true) => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
        (ComponentType::U16, false) => u16::from_le_bytes([b[0], b[1]]) as f32,
        (ComponentType::U16, true) => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
        (ComponentType::U32, false) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        (ComponentType::U32, true) => {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32 / u32::MAX as f32
        }
    }
}

fn to_u32(c: ComponentType, b: &[u8]) -> u32 {
    match c {
        ComponentType::U8 | ComponentType::I8 => b[0] as u32,
        ComponentType::U16 | ComponentType::I16 => u16::from_le_bytes([b[0], b[1]]) as u32,
        ComponentType::U32 | ComponentType::F32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    }
}

/// How a use of an accessor wants its components.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Floats {
    /// Floats, or integers (normalised if the accessor says so), as KHR_mesh_quantization allows.
    Any,
    /// Floats or normalised integers only (weights, rotations).
    Normalized,
    /// 32-bit floats only (key times, matrices).
    F32,
}

impl Doc<'_> {
    fn accessor_json(&self, index: usize, what: &dyn Display) -> Result<&gltf::json::Accessor> {
        self.root.accessors.get(index).ok_or_else(|| {
            self.err(
                what,
                format!(
                    "accessor {index} is out of range (the file has {})",
                    self.root.accessors.len()
                ),
            )
        })
    }

    /// The component type and element type of an accessor, checked against what the use expects.
    fn kinds(
        &self,
        index: usize,
        what: &dyn Display,
        expected: Type,
    ) -> Result<(ComponentType, usize)> {
        let a = self.accessor_json(index, what)?;
        let element = || format!("accessor {index} ({what})");
        let (Checked::Valid(ty), Checked::Valid(c)) = (a.type_, a.component_type) else {
            return Err(self.err(element(), "invalid type or componentType"));
        };
        if ty != expected {
            return Err(self.err(
                element(),
                format!(
                    "type is {}, expected {}",
                    type_name(ty),
                    type_name(expected)
                ),
            ));
        }
        Ok((c.0, ty.multiplicity()))
    }

    /// Finds and checks the byte range of `count` elements of `elem_size` bytes read from buffer
    /// view `view` from `offset`: with the view's byteStride if `use_view_stride` (attributes),
    /// else tightly packed (sparse index and value arrays).
    fn layout(
        &self,
        element: &dyn Display,
        view: usize,
        offset: u64,
        count: u64,
        elem_size: usize,
        use_view_stride: bool,
    ) -> Result<Layout<'_>> {
        let v = self.root.buffer_views.get(view).ok_or_else(|| {
            self.err(
                element,
                format!(
                    "buffer view {view} is out of range (the file has {})",
                    self.root.buffer_views.len()
                ),
            )
        })?;
        let b = v.buffer.value();
        let buffer = self.buffers.get(b).ok_or_else(|| {
            self.err(
                format!("buffer view {view}"),
                format!(
                    "buffer {b} is out of range (the file has {})",
                    self.buffers.len()
                ),
            )
        })?;
        let (v_off, v_len) = (v.byte_offset.map_or(0, |o| o.0), v.byte_length.0);
        if v_off
            .checked_add(v_len)
            .is_none_or(|end| end > buffer.len() as u64)
        {
            return Err(self.err(
                format!("buffer view {view}"),
                format!(
                    "bytes {v_off}..{} are beyond buffer {b}'s {} bytes",
                    v_off.saturating_add(v_len),
                    buffer.len()
                ),
            ));
        }
        let view_data = &buffer[v_off as usize..(v_off + v_len) as usize];
        let stride = match v.byte_stride {
            Some(s) if use_view_stride && s.0 != 0 => s.0,
            _ => elem_size,
        };
        if stride < elem_size {
            return Err(self.err(element, format!("buffer view {view} has byteStride {stride}, smaller than the {elem_size}-byte element")));
        }
        if count > 0 {
            let end = (count - 1)
                .checked_mul(stride as u64)
                .and_then(|x| x.checked_add(offset))
                .and_then(|x| x.checked_add(elem_size as u64));
            if end.is_none_or(|end| end > v_len) {
                return Err(self.err(
                    element,
                    format!(
                        "{count} elements of {elem_size} bytes (stride {stride}) from byte {offset} overrun buffer view {view} ({v_len} bytes)"
                    ),
                ));
            }
        }
        let data = &view_data[(offset as usize).min(view_data.len())..];
        Ok(Layout {
            data,
            stride,
            count: count as usize,
        })
    }

    /// Reads an accessor's components, flat (`count * multiplicity`), through `convert`, with
    /// sparse substitution applied.
    fn read_with<T: Copy + Default>(
        &self,
        index: usize,
        what: &dyn Display,
        expected: Type,
        convert: impl Fn(&[u8]) -> T,
    ) -> Result<Vec<T>> {
        let (c, comps) = self.kinds(index, what, expected)?;
        let a = self.accessor_json(index, what)?;
        let element = &Named {
            index,
            what,
            sparse: false,
        };
        let csize = component_size(c);
        let elem_size = csize * comps;
        let count = a.count.0;
        let total = count.saturating_mul(comps as u64);
        let left = self.budget.get();
        if total > left {
            return Err(self.err(
                element,
                format!(
                    "{total} components exceed what is left of the file's decoding budget ({left})"
                ),
            ));
        }
        self.budget.set(left - total);
        let mut out = match a.buffer_view {
            Some(view) => {
                let l = self.layout(
                    element,
                    view.value(),
                    a.byte_offset.map_or(0, |o| o.0),
                    count,
                    elem_size,
                    true,
                )?;
                let mut out = Vec::with_capacity(l.count * comps);
                if l.stride == elem_size {
                    let packed = &l.data[..l.count * elem_size];
                    out.extend(packed.chunks_exact(csize).map(&convert));
                } else {
                    for i in 0..l.count {
                        let e = &l.data[i * l.stride..i * l.stride + elem_size];
                        out.extend(e.chunks_exact(csize).map(&convert));
                    }
                }
                out
            }
            None => vec![T::default(); total as usize],
        };
        if let Some(sparse) = &a.sparse {
            let element = &Named {
                index,
                what,
                sparse: true,
            };
            let n = sparse.count.0;
            if n > count {
                return Err(self.err(
                    element,
                    format!("count {n} is more than the accessor's {count}"),
                ));
            }
            let Checked::Valid(ic) = sparse.indices.component_type else {
                return Err(self.err(element, "invalid indices componentType"));
            };
            let ic = ic.0;
            if !matches!(
                ic,
                ComponentType::U8 | ComponentType::U16 | ComponentType::U32
            ) {
                return Err(self.err(element, "indices must be unsigned byte, short or int"));
            }
            let isize = component_size(ic);
            let il = self.layout(
                element,
                sparse.indices.buffer_view.value(),
                sparse.indices.byte_offset.0,
                n,
                isize,
                false,
            )?;
            let vl = self.layout(
                element,
                sparse.values.buffer_view.value(),
                sparse.values.byte_offset.0,
                n,
                elem_size,
                false,
            )?;
            let mut previous = None;
            for k in 0..il.count {
                let target = to_u32(ic, &il.data[k * isize..(k + 1) * isize]) as u64;
                if target >= count || previous.is_some_and(|p| target <= p) {
                    return Err(self.err(
                        element,
                        format!("index {k} is {target}: indices must increase and stay below the count {count}"),
                    ));
                }
                previous = Some(target);
                let e = &vl.data[k * elem_size..(k + 1) * elem_size];
                let dst = target as usize * comps;
                for (o, b) in out[dst..dst + comps].iter_mut().zip(e.chunks_exact(csize)) {
                    *o = convert(b);
                }
            }
        }
        Ok(out)
    }

    /// Number of elements of an accessor (checked to exist).
    pub(super) fn count(&self, index: usize, what: &dyn Display) -> Result<usize> {
        Ok(self.accessor_json(index, what)?.count.0 as usize)
    }

    /// Reads float components (see [`Floats`] for which component types are accepted).
    pub(super) fn read_f32(
        &self,
        index: usize,
        what: &dyn Display,
        expected: Type,
        accept: Floats,
    ) -> Result<Vec<f32>> {
        let (c, _) = self.kinds(index, what, expected)?;
        let normalized = self.accessor_json(index, what)?.normalized;
        let ok = match accept {
            Floats::Any => true,
            Floats::Normalized => {
                c == ComponentType::F32 || (normalized && c != ComponentType::U32)
            }
            Floats::F32 => c == ComponentType::F32,
        };
        if !ok {
            let want = if accept == Floats::F32 {
                "float"
            } else {
                "float or normalised integer"
            };
            return Err(self.err(
                format!("accessor {index} ({what})"),
                format!(
                    "componentType {c:?}{} is not allowed here (expected {want})",
                    if normalized { " normalised" } else { "" }
                ),
            ));
        }
        if c == ComponentType::F32 {
            // The common case, without a per-component match.
            return self.read_with(index, what, expected, |b| {
                f32::from_le_bytes([b[0], b[1], b[2], b[3]])
            });
        }
        self.read_with(index, what, expected, |b| to_f32(c, normalized, b))
    }

    /// Reads unsigned integer components of one of the `allowed` types (indices, joints).
    pub(super) fn read_u32(
        &self,
        index: usize,
        what: &dyn Display,
        expected: Type,
        allowed: &[ComponentType],
    ) -> Result<Vec<u32>> {
        let (c, _) = self.kinds(index, what, expected)?;
        if !allowed.contains(&c) {
            return Err(self.err(
                format!("accessor {index} ({what})"),
                format!("componentType {c:?} is not allowed here (expected one of {allowed:?})"),
            ));
        }
        self.read_with(index, what, expected, |b| to_u32(c, b))
    }
}
