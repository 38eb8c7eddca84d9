//! The parsed XML document: id look-ups, element paths for error messages, number arrays,
//! `<source>` accessors and `<input>`s, all returning errors that name the file and the element.

use std::collections::HashMap;

use glam::Mat4;
use roxmltree::{Document, Node};

use crate::error::{Error, Result};

/// A Collada XML tree and the index of its `id` attributes.
pub(super) struct Doc<'a, 'i> {
    pub file: &'a str,
    ids: HashMap<&'a str, Node<'a, 'i>>,
}

/// `<source>` data, `stride` values per element, `count` elements.
pub(super) struct Source<T> {
    pub stride: usize,
    pub values: Vec<T>,
}

impl<T: Copy> Source<T> {
    pub fn count(&self) -> usize {
        self.values.len() / self.stride
    }

    /// Element `i` (`stride` values), or `None` when out of range.
    pub fn get(&self, i: usize) -> Option<&[T]> {
        self.values.get(i * self.stride..(i + 1) * self.stride)
    }
}

/// An `<input semantic source offset set>`.
pub(super) struct Input<'a, 'i> {
    pub semantic: &'a str,
    /// The element the `source` attribute points to.
    pub source: Node<'a, 'i>,
    pub offset: usize,
}

impl<'a, 'i> Doc<'a, 'i> {
    pub fn new(file: &'a str, xml: &'a Document<'i>) -> Result<Self> {
        let root = xml.root_element();
        if root.tag_name().name() != "COLLADA" {
            return Err(Error::format(
                file,
                format!("<{}>", root.tag_name().name()),
                "the root element is not <COLLADA>",
            ));
        }
        let mut ids = HashMap::new();
        for n in xml.descendants().filter(Node::is_element) {
            if let Some(id) = n.attribute("id") {
                ids.entry(id).or_insert(n);
            }
        }
        Ok(Doc { file, ids })
    }

    /// An error about `node`, named by its path from the nearest ancestor with an id.
    pub fn err(&self, node: Node, problem: impl Into<String>) -> Error {
        Error::format(self.file, path(node), problem)
    }

    /// The element a `#id` reference names, or an error naming `from` and the dangling reference.
    pub fn resolve(&self, from: Node<'a, 'i>, url: &str) -> Result<Node<'a, 'i>> {
        let id = url.strip_prefix('#').ok_or_else(|| {
            self.err(
                from,
                format!(
                    "reference '{url}' is not a '#id' reference (external files are not supported)"
                ),
            )
        })?;
        self.ids
            .get(id)
            .copied()
            .ok_or_else(|| self.err(from, format!("reference '{url}' names no element")))
    }

    /// Like [`Doc::resolve`], also checking the element's tag.
    pub fn resolve_tag(&self, from: Node<'a, 'i>, url: &str, tag: &str) -> Result<Node<'a, 'i>> {
        let n = self.resolve(from, url)?;
        if n.tag_name().name() != tag {
            return Err(self.err(
                from,
                format!(
                    "reference '{url}' names a <{}>, expected a <{tag}>",
                    n.tag_name().name()
                ),
            ));
        }
        Ok(n)
    }

    pub fn by_id(&self, id: &str) -> Option<Node<'a, 'i>> {
        self.ids.get(id).copied()
    }

    pub fn attr(&self, node: Node<'a, 'i>, name: &str) -> Result<&'a str> {
        node.attribute(name)
            .ok_or_else(|| self.err(node, format!("has no '{name}' attribute")))
    }

    /// A non-negative integer attribute, `default` when absent.
    pub fn usize_attr(&self, node: Node<'a, 'i>, name: &str, default: usize) -> Result<usize> {
        match node.attribute(name) {
            None => Ok(default),
            Some(s) => s.trim().parse().map_err(|_| {
                self.err(
                    node,
                    format!("attribute {name}='{s}' is not a non-negative integer"),
                )
            }),
        }
    }

    pub fn child(&self, node: Node<'a, 'i>, tag: &str) -> Result<Node<'a, 'i>> {
        child(node, tag).ok_or_else(|| self.err(node, format!("has no <{tag}>")))
    }

    /// The whitespace-separated numbers of an element's text.
    pub fn floats(&self, node: Node<'a, 'i>) -> Result<Vec<f32>> {
        tokens(node)
            .enumerate()
            .map(|(k, t)| {
                t.parse::<f32>()
                    .map_err(|_| self.err(node, format!("value {k} '{t}' is not a number")))
            })
            .collect()
    }

    /// The whitespace-separated integers of an element's text.
    pub fn ints(&self, node: Node<'a, 'i>) -> Result<Vec<i64>> {
        tokens(node)
            .enumerate()
            .map(|(k, t)| {
                t.parse::<i64>()
                    .map_err(|_| self.err(node, format!("value {k} '{t}' is not an integer")))
            })
            .collect()
    }

    /// Indices (non-negative integers below 2^32).
    pub fn indices(&self, node: Node<'a, 'i>) -> Result<Vec<u32>> {
        tokens(node)
            .enumerate()
            .map(|(k, t)| {
                t.parse::<u32>().map_err(|_| {
                    self.err(
                        node,
                        format!("index {k} '{t}' is not a non-negative integer"),
                    )
                })
            })
            .collect()
    }

    /// Exactly `n` numbers, e.g. a `<matrix>` or a `<translate>`.
    pub fn fixed_floats(&self, node: Node<'a, 'i>, n: usize) -> Result<Vec<f32>> {
        let v = self.floats(node)?;
        if v.len() != n {
            return Err(self.err(node, format!("has {} numbers, expected {n}", v.len())));
        }
        Ok(v)
    }

    /// The array a `<source>`'s accessor reads, checked against the accessor's count and stride.
    fn accessor<T>(
        &self,
        source: Node<'a, 'i>,
        parse: impl Fn(Node<'a, 'i>) -> Result<Vec<T>>,
    ) -> Result<Source<T>> {
        if source.tag_name().name() != "source" {
            return Err(self.err(source, "is not a <source>"));
        }
        let accessor = child(source, "technique_common")
            .and_then(|t| child(t, "accessor"))
            .ok_or_else(|| self.err(source, "has no <technique_common><accessor>"))?;
        let count = self.usize_attr(accessor, "count", 0)?;
        let stride = self.usize_attr(accessor, "stride", 1)?;
        let offset = self.usize_attr(accessor, "offset", 0)?;
        if stride == 0 {
            return Err(self.err(accessor, "stride is 0"));
        }
        let array = match accessor.attribute("source") {
            Some(url) => self.resolve(accessor, url)?,
            None => source
                .children()
                .find(|c| c.tag_name().name().ends_with("_array"))
                .ok_or_else(|| self.err(source, "has no array"))?,
        };
        let mut values = parse(array)?;
        let needed = count
            .checked_mul(stride)
            .and_then(|n| n.checked_add(offset));
        match needed {
            Some(n) if n <= values.len() => {
                values.truncate(n);
                values.drain(..offset);
                Ok(Source { stride, values })
            }
            _ => Err(self.err(
                accessor,
                format!("reads {count} elements of stride {stride} from offset {offset}, but the array has {} values", values.len()),
            )),
        }
    }

    pub fn float_source(&self, source: Node<'a, 'i>) -> Result<Source<f32>> {
        self.accessor(source, |a| self.floats(a))
    }

    /// A `Name_array`, `IDREF_array` or `SIDREF_array` source.
    pub fn name_source(&self, source: Node<'a, 'i>) -> Result<Source<&'a str>> {
        self.accessor(source, |a| Ok(tokens(a).collect()))
    }

    /// The `<input>` children of `node`.
    pub fn inputs(&self, node: Node<'a, 'i>) -> Result<Vec<Input<'a, 'i>>> {
        children(node, "input")
            .map(|n| {
                Ok(Input {
                    semantic: self.attr(n, "semantic")?,
                    source: self.resolve(n, self.attr(n, "source")?)?,
                    offset: self.usize_attr(n, "offset", 0)?,
                })
            })
            .collect()
    }
}

pub(super) fn child<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|c| c.tag_name().name() == tag)
}

pub(super) fn children<'a, 'i>(
    node: Node<'a, 'i>,
    tag: &'static str,
) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(move |c| c.tag_name().name() == tag)
}

/// The whitespace-separated tokens of all of an element's text.
fn tokens<'a>(node: Node<'a, '_>) -> impl Iterator<Item = &'a str> {
    node.children()
        .filter_map(|c| c.text())
        .flat_map(str::split_ascii_whitespace)
}

/// `geometry[@id='m']/mesh/polylist[2]`: the path from the nearest ancestor with an id (XPath-like,
/// positions counted from 1 among siblings of the same tag).
fn path(node: Node) -> String {
    let mut parts = Vec::new();
    for n in node.ancestors().filter(Node::is_element) {
        let tag = n.tag_name().name();
        if let Some(id) = n.attribute("id") {
            parts.push(format!("{tag}[@id='{id}']"));
            break;
        }
        let same = |s: &Node| s.is_element() && s.tag_name().name() == tag;
        // Both sibling axes start at `n` itself.
        let position = n.prev_siblings().filter(same).count();
        let many = position > 1 || n.next_siblings().skip(1).any(|s| same(&s));
        parts.push(if many {
            format!("{tag}[{position}]")
        } else {
            tag.to_string()
        });
    }
    parts.reverse();
    parts.join("/")
}

/// A Collada matrix: 16 numbers, row-major (`v` has at least 16).
pub(super) fn row_major(v: &[f32]) -> Mat4 {
    let mut a = [0.0; 16];
    a.copy_from_slice(&v[..16]);
    Mat4::from_cols_array(&a).transpose()
}
