//! A resolved stack of deformations (all numbers known) applied with the thesis' initial and
//! final vertex lists (thesis 2.4.1, figure 2.10), and the mesh deformation with Barr's
//! normals.
//!
//! Each vertex carries its final position `p` (initially the mesh's) and its initial-list
//! position `r` (initially `p`). A step with a selection axis computes `s = r[sel]` and moves
//! `p` to `T(p; s)`; other steps (point drag, FFDs) move `p` to `F(p)`. A step marked
//! `actualize` then copies `p` into `r` (thesis A.4, "actualization": the initial list is
//! updated with the final one). With every step actualized this is Barr's composition
//! `F_n o ... o F_1`.
//!
//! The Jacobian with respect to the mesh's coordinates `p0` follows both lists:
//! `J_p <- dT/dp J_p + (dT/ds) (e_sel^T J_r)`, and `J_r <- J_p` on actualization; the normal
//! is `normalize(cof(J_p) n)` (course V.3.1).

use glam::{DMat3, DVec3, Vec3};

use super::barr::{Bend, Pinch, Taper, Translation, Twist};
use super::cylindrical::CylindricalFfd;
use super::drag::{outer, PointDrag};
use super::enlt::Enlt;
use super::error::DeformError;
use super::ffd::Ffd;
use super::{cofactor, Axis, Deform, Extension, SelectionMap};
use crate::mesh::{Mesh, MeshError};

/// One deformation of the course or the thesis, with all its numbers.
#[derive(Clone, Debug, PartialEq)]
pub enum Deformation {
    /// Course V.3.2.1.
    Taper(Taper),
    /// Course V.3.2.2.
    Twist(Twist),
    /// Course V.3.2.3.
    Bend(Bend),
    /// Course V.3.2.4.
    Translation(Translation),
    /// Course V.3.2.5.
    Pinch(Pinch),
    /// Thesis 2.4.1.
    Enlt(Enlt),
    /// Course V.3.2.6.
    PointDrag(PointDrag),
    /// Course V.4.
    Ffd(Ffd),
    /// Course V.5.
    CylindricalFfd(CylindricalFfd),
}

impl Deformation {
    /// The deformation as a [`SelectionMap`], if it has a selection axis.
    #[must_use]
    pub fn as_selection_map(&self) -> Option<&dyn SelectionMap> {
        match self {
            Self::Taper(d) => Some(d),
            Self::Twist(d) => Some(d),
            Self::Bend(d) => Some(d),
            Self::Translation(d) => Some(d),
            Self::Pinch(d) => Some(d),
            Self::Enlt(d) => Some(d),
            Self::PointDrag(_) | Self::Ffd(_) | Self::CylindricalFfd(_) => None,
        }
    }

    fn as_deform(&self) -> &dyn Deform {
        match self {
            Self::Taper(d) => d,
            Self::Twist(d) => d,
            Self::Bend(d) => d,
            Self::Translation(d) => d,
            Self::Pinch(d) => d,
            Self::Enlt(d) => d,
            Self::PointDrag(d) => d,
            Self::Ffd(d) => d,
            Self::CylindricalFfd(d) => d,
        }
    }

    /// Checks every number.
    ///
    /// # Errors
    /// The first bad parameter.
    pub fn validate(&self) -> Result<(), DeformError> {
        match self {
            Self::Taper(d) => d.validate(),
            Self::Twist(d) => d.validate(),
            Self::Bend(d) => d.validate(),
            Self::Translation(d) => d.validate(),
            Self::Pinch(d) => d.validate(),
            Self::Enlt(d) => d.validate(),
            Self::PointDrag(d) => d.validate(),
            Self::Ffd(d) => d.frame().validate("FFD lattice"),
            Self::CylindricalFfd(d) => d.frame().validate("cylindrical FFD"),
        }
    }

    /// The same deformation with every control function's domain extended by `extension`
    /// (thesis 2.4.2: how a child object extends its parent's functions). Regions of bends and
    /// pinches and the lattices are unchanged.
    #[must_use]
    pub fn extended(&self, extension: Extension) -> Self {
        let mut d = self.clone();
        match &mut d {
            Self::Taper(t) => {
                t.f = t.f.extended(extension);
                t.g = t.g.extended(extension);
            }
            Self::Translation(t) => {
                t.f = t.f.extended(extension);
                t.g = t.g.extended(extension);
            }
            Self::Twist(t) => t.f = t.f.extended(extension),
            Self::Pinch(t) => t.f = t.f.extended(extension),
            Self::Enlt(t) => t.f = t.f.extended(extension),
            Self::Bend(_) | Self::PointDrag(_) | Self::Ffd(_) | Self::CylindricalFfd(_) => {}
        }
        d
    }

    /// One step on the two lists: the new final point, `dT/dp`, and for a selection map its
    /// axis and `dT/ds` (with `s = r[sel]`).
    #[must_use]
    pub fn step(&self, p: DVec3, r: DVec3) -> (DVec3, DMat3, Option<(Axis, DVec3)>) {
        match self.as_selection_map() {
            Some(t) => {
                let sel = t.selection();
                let s = r[sel.index()];
                let (jp, js) = t.partials(p, s);
                (t.apply(p, s), jp, Some((sel, js)))
            }
            None => {
                let d = self.as_deform();
                (d.map(p), d.jacobian(p), None)
            }
        }
    }
}

impl Deform for Deformation {
    fn map(&self, p: DVec3) -> DVec3 {
        self.as_deform().map(p)
    }

    fn jacobian(&self, p: DVec3) -> DMat3 {
        self.as_deform().jacobian(p)
    }

    fn inverse(&self, p: DVec3) -> Option<DVec3> {
        self.as_deform().inverse(p)
    }
}

/// A deformation in a stack.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The deformation.
    pub deformation: Deformation,
    /// Copy the final list into the initial list after this step (thesis A.4).
    pub actualize: bool,
}

/// A list of deformations applied in order with the thesis' initial and final lists.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ResolvedStack {
    steps: Vec<Step>,
}

impl ResolvedStack {
    /// A stack of `steps`, applied first to last.
    ///
    /// # Errors
    /// A step with a bad parameter.
    pub fn new(steps: Vec<Step>) -> Result<Self, DeformError> {
        steps.iter().try_for_each(|s| s.deformation.validate())?;
        Ok(Self { steps })
    }

    /// Barr's composition `F_n o ... o F_1` of `deformations` (every step actualized).
    ///
    /// # Errors
    /// A deformation with a bad parameter.
    pub fn composition(deformations: Vec<Deformation>) -> Result<Self, DeformError> {
        Self::new(
            deformations
                .into_iter()
                .map(|deformation| Step {
                    deformation,
                    actualize: true,
                })
                .collect(),
        )
    }

    /// The steps.
    #[must_use]
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }

    /// Appends the steps of `other` after a reset of the initial list (the last step of
    /// `self` is actualized), as a child follows its parent in a hierarchy.
    #[must_use]
    pub fn then(mut self, other: ResolvedStack) -> Self {
        if let Some(last) = self.steps.last_mut() {
            last.actualize = true;
        }
        self.steps.extend(other.steps);
        self
    }

    /// The stack with every control function's domain extended by `extension` (see
    /// [`Deformation::extended`]).
    #[must_use]
    pub fn extended(&self, extension: Extension) -> Self {
        let steps = self
            .steps
            .iter()
            .map(|s| Step {
                deformation: s.deformation.extended(extension),
                actualize: s.actualize,
            })
            .collect();
        Self { steps }
    }

    /// The deformed point and the Jacobian `dp/dp0` of the whole stack.
    #[must_use]
    pub fn apply(&self, p0: DVec3) -> (DVec3, DMat3) {
        let (mut p, mut r) = (p0, p0);
        let (mut jp, mut jr) = (DMat3::IDENTITY, DMat3::IDENTITY);
        for step in &self.steps {
            let (q, dp, ds) = step.deformation.step(p, r);
            jp = dp * jp;
            if let Some((sel, ds)) = ds {
                jp += outer(ds, jr.row(sel.index()));
            }
            p = q;
            if step.actualize {
                (r, jr) = (p, jp);
            }
        }
        (p, jp)
    }

    /// The mesh deformed: positions by the stack, normals by `normalize(cof(J) n)` (zero where
    /// `J` is singular along `n`), computed in `f64` and rounded to `f32`; uvs, triangles and
    /// materials kept. A mesh without normals keeps none.
    ///
    /// # Errors
    /// [`DeformError::Mesh`] when the normals do not match the positions or a position or
    /// normal is not finite.
    pub fn deform_mesh(&self, mesh: &Mesh) -> Result<Mesh, DeformError> {
        check_mesh(mesh)?;
        let mut positions = Vec::with_capacity(mesh.positions.len());
        let mut normals = Vec::with_capacity(mesh.normals.len());
        for (i, p) in mesh.positions.iter().enumerate() {
            let (q, j) = self.apply(p.as_dvec3());
            positions.push(q.as_vec3());
            if let Some(n) = mesh.normals.get(i) {
                normals.push((cofactor(j) * n.as_dvec3()).normalize_or_zero().as_vec3());
            }
        }
        Ok(Mesh {
            positions,
            normals,
            uvs: mesh.uvs.clone(),
            triangles: mesh.triangles.clone(),
            materials: mesh.materials.clone(),
        })
    }
}

/// Checks what deforming a mesh relies on: normals absent or one per position, finite
/// positions and normals.
///
/// # Errors
/// The first problem, as a [`MeshError`].
pub fn check_mesh(mesh: &Mesh) -> Result<(), DeformError> {
    let (n, normals) = (mesh.positions.len(), mesh.normals.len());
    if normals != 0 && normals != n {
        return Err(MeshError::AttributeCount {
            attribute: "normals",
            found: normals,
            expected: n,
            per: "position",
        }
        .into());
    }
    let bad = |v: &[Vec3]| v.iter().position(|p| !p.is_finite());
    if let Some(index) = bad(&mesh.positions) {
        return Err(MeshError::NonFinite {
            attribute: "position",
            index,
        }
        .into());
    }
    if let Some(index) = bad(&mesh.normals) {
        return Err(MeshError::NonFinite {
            attribute: "normal",
            index,
        }
        .into());
    }
    Ok(())
}

impl Deform for ResolvedStack {
    fn map(&self, p: DVec3) -> DVec3 {
        self.apply(p).0
    }

    fn jacobian(&self, p: DVec3) -> DMat3 {
        self.apply(p).1
    }

    /// Barr's composition (every step but the last actualized) is inverted step by step in
    /// reverse order; with initial-list steps there is no inverse.
    fn inverse(&self, p: DVec3) -> Option<DVec3> {
        if !self.steps.iter().rev().skip(1).all(|s| s.actualize) {
            return None;
        }
        self.steps
            .iter()
            .rev()
            .try_fold(p, |q, s| s.deformation.inverse(q))
    }
}
