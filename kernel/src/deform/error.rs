//! Errors of `kernel::deform`: each says which parameter or which function is wrong and how.

use crate::mesh::MeshError;

/// What is wrong with a deformation, a control function, a stack or a mesh to deform.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DeformError {
    /// A real parameter is not finite or out of its range.
    #[error("{what} must be {requirement}, got {value}")]
    InvalidParameter {
        /// Which parameter.
        what: String,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// A count (lattice size, B-spline order, number of values) is out of its range.
    #[error("{what} must be {requirement}, got {value}")]
    InvalidCount {
        /// Which count.
        what: String,
        /// What it must be.
        requirement: String,
        /// The value given.
        value: usize,
    },
    /// The edges of a lattice's parallelepiped are coplanar (zero volume).
    #[error("the frame edges S, T, U of {what} are coplanar (S . (T x U) = {volume})")]
    DegenerateFrame {
        /// Which lattice.
        what: &'static str,
        /// The triple product.
        volume: f64,
    },
    /// A parameter refers to a time function that does not exist.
    #[error("{what} refers to time function {index}, but the stack has {count}")]
    UnknownFunction {
        /// Who refers to it.
        what: String,
        /// The index given.
        index: usize,
        /// Number of time functions.
        count: usize,
    },
    /// Time functions depend on each other in a cycle.
    #[error(
        "time function {index} is on a dependency cycle (its input or parameters lead back to it)"
    )]
    FunctionCycle {
        /// A function on the cycle.
        index: usize,
    },
    /// A hierarchy's parent links are wrong (out of range or a cycle).
    #[error("hierarchy node {node}: {reason}")]
    Hierarchy {
        /// The node.
        node: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The stack does not fit the GPU record format.
    #[error("GPU encoding: {0}")]
    Encoding(String),
    /// The mesh cannot be deformed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// `Ok(value)` when it is finite.
pub(crate) fn finite(what: &str, value: f64) -> Result<f64, DeformError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(DeformError::InvalidParameter {
            what: what.into(),
            requirement: "finite",
            value,
        })
    }
}

/// `Ok(value)` when it is finite and strictly positive.
pub(crate) fn positive(what: &str, value: f64) -> Result<f64, DeformError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(DeformError::InvalidParameter {
            what: what.into(),
            requirement: "finite and positive",
            value,
        })
    }
}
