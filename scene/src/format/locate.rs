//! Where things are in a scene file: field paths (`objects[2].transforms[0].scale`), a tree of
//! the byte spans of every value (parsed once with `toml::Spanned`), and byte offset to
//! 1-based line and column.
//!
//! The typed scene structs stay plain serde structs; errors found while converting them name
//! a [`FieldPath`], and the span tree turns it into a position. toml's own errors come with a
//! byte span, and the tree turns that into the field path.

use std::fmt;
use std::ops::Range;

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use toml::Spanned;

/// One step of a field path.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// A path to a value in the scene file, displayed as `objects[2].transforms[0].scale`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FieldPath(Vec<Segment>);

impl FieldPath {
    /// The path of the document itself (displays as the empty string).
    #[must_use]
    pub fn root() -> Self {
        Self::default()
    }

    /// This path followed by the table key `key`.
    #[must_use]
    pub fn key(&self, key: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Segment::Key(key.to_string()));
        p
    }

    /// This path followed by the array index `i`.
    #[must_use]
    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Segment::Index(i));
        p
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A parsed TOML value reduced to its structure; every child carries its byte span.
#[derive(Debug)]
enum Node {
    Leaf,
    Table(Vec<(String, Spanned<Node>)>),
    Array(Vec<Spanned<Node>>),
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any TOML value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<Node, E> {
        Ok(Node::Leaf)
    }

    fn visit_i64<E>(self, _: i64) -> Result<Node, E> {
        Ok(Node::Leaf)
    }

    fn visit_u64<E>(self, _: u64) -> Result<Node, E> {
        Ok(Node::Leaf)
    }

    fn visit_f64<E>(self, _: f64) -> Result<Node, E> {
        Ok(Node::Leaf)
    }

    fn visit_str<E>(self, _: &str) -> Result<Node, E> {
        Ok(Node::Leaf)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element::<Spanned<Node>>()? {
            items.push(item);
        }
        Ok(Node::Array(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut entries = Vec::new();
        while let Some(key) = map.next_key::<String>()? {
            entries.push((key, map.next_value::<Spanned<Node>>()?));
        }
        Ok(Node::Table(entries))
    }
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Node, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

/// The spans of every value of a TOML document.
#[derive(Debug)]
pub struct SpanTree {
    root: Node,
}

impl SpanTree {
    /// Parses `text` as TOML, keeping only structure and spans.
    ///
    /// # Errors
    /// toml's syntax error (duplicate keys, bad headers, ...), with its span.
    pub fn parse(text: &str) -> Result<Self, toml::de::Error> {
        Ok(Self {
            root: toml::from_str(text)?,
        })
    }

    /// The span of the deepest existing value along `path` (the value itself, else its nearest
    /// existing parent), or `None` when not even the first segment exists.
    #[must_use]
    pub fn span_of(&self, path: &FieldPath) -> Option<Range<usize>> {
        let mut node = &self.root;
        let mut span = None;
        for seg in &path.0 {
            let child = match (node, seg) {
                (Node::Table(t), Segment::Key(k)) => {
                    t.iter().find(|(name, _)| name == k).map(|(_, v)| v)
                }
                (Node::Array(a), Segment::Index(i)) => a.get(*i),
                _ => None,
            };
            let Some(child) = child else { break };
            span = Some(child.span());
            node = child.get_ref();
        }
        span
    }

    /// The path of the innermost value whose span contains byte `offset`. A table's own span
    /// need not cover its children (`[[objects.deform]]` after `[[objects]]`), so every
    /// child is searched, not only those whose parent's span contains `offset`.
    #[must_use]
    pub fn path_at(&self, offset: usize) -> FieldPath {
        let mut path = FieldPath::root();
        descend(&self.root, offset, &mut path);
        path
    }
}

/// Extends `path` to the innermost value under `node` whose span contains `offset`; whether
/// one was found (`path` is left as it was otherwise).
fn descend(node: &Node, offset: usize, path: &mut FieldPath) -> bool {
    let children: Vec<(Segment, &Spanned<Node>)> = match node {
        Node::Table(t) => t
            .iter()
            .map(|(k, v)| (Segment::Key(k.clone()), v))
            .collect(),
        Node::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, v)| (Segment::Index(i), v))
            .collect(),
        Node::Leaf => return false,
    };
    for (seg, child) in children {
        path.0.push(seg);
        if descend(child.get_ref(), offset, path) || child.span().contains(&offset) {
            return true;
        }
        path.0.pop();
    }
    false
}

/// 1-based line and column (in characters) of byte `offset` in `text`; an offset past the end
/// or inside a character is moved back to the nearest character boundary.
#[must_use]
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "[image]\nwidth = 3\n\n[[objects]]\nname = \"a\"\ntransforms = [ { translate = [1, 2, 3] }, { rotate_x_deg = 4 } ]\n\n[[objects]]\nname = \"é\"\n";

    #[test]
    fn field_path_displays_keys_and_indices() {
        let p = FieldPath::root()
            .key("objects")
            .index(2)
            .key("transforms")
            .index(0)
            .key("scale");
        assert_eq!(p.to_string(), "objects[2].transforms[0].scale");
        assert_eq!(FieldPath::root().to_string(), "");
    }

    #[test]
    fn span_tree_finds_nested_values_and_parents() {
        let tree = SpanTree::parse(DOC).unwrap();
        let at = |p: &FieldPath| tree.span_of(p).map(|s| &DOC[s]);
        let objects = FieldPath::root().key("objects");
        assert_eq!(
            at(&objects.index(0).key("transforms").index(0).key("translate")),
            Some("[1, 2, 3]")
        );
        assert_eq!(
            at(&objects
                .index(0)
                .key("transforms")
                .index(1)
                .key("rotate_x_deg")),
            Some("4")
        );
        // A missing field falls back to its table.
        let missing = tree.span_of(&objects.index(1).key("radius")).unwrap();
        assert!(DOC[missing].starts_with("[[objects]]\nname = \"é\""));
        assert_eq!(tree.span_of(&FieldPath::root().key("camera")), None);
    }

    #[test]
    fn span_tree_maps_offsets_back_to_paths() {
        let tree = SpanTree::parse(DOC).unwrap();
        let offset = DOC.find("4 }").unwrap();
        assert_eq!(
            tree.path_at(offset).to_string(),
            "objects[0].transforms[1].rotate_x_deg"
        );
        assert_eq!(
            tree.path_at(DOC.find("width").unwrap()).to_string(),
            "image"
        );
        assert_eq!(tree.path_at(0).to_string(), "image");
    }

    #[test]
    fn line_column_counts_lines_and_characters() {
        assert_eq!(line_column(DOC, 0), (1, 1));
        assert_eq!(line_column(DOC, DOC.find("width").unwrap()), (2, 1));
        assert_eq!(line_column(DOC, DOC.find("= 3").unwrap()), (2, 7));
        // Columns count characters: 'é' is two bytes but one column.
        let after = DOC.find('é').unwrap() + 'é'.len_utf8();
        assert_eq!(line_column(DOC, after), (9, 10));
        assert_eq!(line_column(DOC, after - 1), (9, 9));
        assert_eq!(line_column(DOC, usize::MAX).0, DOC.lines().count() + 1);
    }
}
