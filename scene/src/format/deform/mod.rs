//! Deformations in scene and spec files (issue 5): `[animation]` (the master clock),
//! `[[functions]]` (the thesis' time functions), and `deform = [...]` lists of Barr
//! deformations, extended non-linear transformations, point drags and free-form deformations,
//! converted to `imsynth_kernel::deform::anim` stacks and hierarchies.
//!
//! Every number of a deformation or control function is a constant or the name of a time
//! function (a string), whose value at the frame's time is used (thesis 2.4.3). A control
//! function is a number or name (a constant function) or a table with a `shape`. The formulas
//! are those of `imsynth_kernel::deform` (course V.3 to V.6, thesis 2.4 and A.3); the README
//! documents every field with an example.
//!
//! `params`: numbers (constants or time-function names); `functions`: time and control
//! functions and the master clock; `entries`: `deform` lists and their load-time check;
//! `lattices`: FFD and cylindrical FFD lattices; `hierarchy`: parents and children.

mod entries;
mod functions;
mod hierarchy;
mod lattices;
mod params;

pub use entries::{
    build_entries, check_stack, frames_to_check, DeformEntry, DeformKind, EnltName, FalloffName,
    CHECK_BUDGET, MAX_ENTRIES,
};
pub use functions::{
    build_clock, build_functions, AnimationSection, ExtensionName, FunctionEntry, FunctionTable,
    ShapeName, TimeFunctionEntry, MAX_FRAMES,
};
pub use hierarchy::{build_hierarchy, NodeEntry};
pub use lattices::{MoveEntry, MAX_LATTICE_POINTS};
pub use params::{Names, ParamEntry};
