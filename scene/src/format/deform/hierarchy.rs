//! The hierarchy of a scene's objects (thesis 2.4.2): each object's deformations after its
//! parent's, built from `parent` and `extension`.

use std::collections::HashMap;

use imsynth_kernel::deform::anim::{Node, TimeFunction};
use imsynth_kernel::deform::{Hierarchy, Stack};

use super::super::check::{invalid, Invalid};
use super::super::locate::FieldPath;
use super::entries::{build_entries, DeformEntry};
use super::functions::ExtensionName;
use super::params::Names;

/// One object's part of a hierarchy: its deformations, its parent's name and how it extends
/// its ancestors' functions.
pub struct NodeEntry<'a> {
    /// The object's name.
    pub name: &'a str,
    /// `deform`.
    pub deform: &'a [DeformEntry],
    /// `parent`.
    pub parent: Option<&'a str>,
    /// `extension`.
    pub extension: Option<ExtensionName>,
    /// The object's field path (`objects[i]`).
    pub path: FieldPath,
}

/// The hierarchy of the scene's objects (thesis 2.4.2): one node per object, each stack with
/// every time function.
///
/// # Errors
/// A bad deformation, an unknown or self parent, or parents in a cycle.
pub fn build_hierarchy(
    nodes: &[NodeEntry<'_>],
    functions: &[TimeFunction],
    names: &Names,
) -> Result<Hierarchy, Invalid> {
    // A name given to two objects maps to `None`: it cannot be a parent.
    let mut index: HashMap<&str, Option<usize>> = HashMap::new();
    for (i, n) in nodes.iter().enumerate() {
        index
            .entry(n.name)
            .and_modify(|e| *e = None)
            .or_insert(Some(i));
    }
    let mut out = Vec::with_capacity(nodes.len());
    for (i, n) in nodes.iter().enumerate() {
        let parent = match n.parent {
            None => None,
            Some(p) => match index.get(p) {
                Some(&Some(j)) if j != i => Some(j),
                Some(Some(_)) => {
                    return invalid(&n.path.key("parent"), "an object cannot follow itself")
                }
                Some(None) => {
                    return invalid(
                        &n.path.key("parent"),
                        format!("several objects are named '{p}'"),
                    )
                }
                None => return invalid(&n.path.key("parent"), format!("no object is named '{p}'")),
            },
        };
        if n.extension.is_some() && parent.is_none() {
            return invalid(&n.path.key("extension"), "needs a `parent`");
        }
        out.push(Node {
            stack: Stack {
                functions: functions.to_vec(),
                entries: build_entries(n.deform, names, &n.path.key("deform"))?,
            },
            parent,
            extension: n.extension.map(Into::into),
        });
    }
    for (i, n) in nodes.iter().enumerate() {
        let (mut at, mut hops) = (out[i].parent, 0);
        while let Some(p) = at {
            hops += 1;
            if hops > out.len() {
                return invalid(&n.path.key("parent"), "parent links form a cycle");
            }
            at = out[p].parent;
        }
    }
    Ok(Hierarchy { nodes: out })
}
