//! The planar path (`n = 2`, `A` invertible, `U` a box):
//! `Pre(S) ∩ X = A⁻¹(S ⊕ (−B U)) ∩ X` on exact polygons, with `−BU` a 2-D zonotope.
//!
//! Each step runs the fused kernels of [`stmpc_geometry::planar::fused`] on reused
//! buffers, linear in the edge counts: `T ⊖ D` is `T`'s rows offset by `h_D` and
//! intersected without a sort (they are a polygon's rows, in angle order), and
//! `A⁻¹(S ⊕ (−BU)) ∩ X` is one edge merge, one map and a clipping pass per row of `X`
//! that cuts. The composition of the general polygon operations is kept as the
//! reference ([`PlanarPre::step_polygon_reference`],
//! [`FamilySettings::planar_reference`](super::FamilySettings::planar_reference)).

use super::{PreStep, Shape};
use crate::system::LtiSystem;
use crate::{EngineError, Result};
use stmpc_geometry::ops::pontryagin::pontryagin_rhs;
use stmpc_geometry::planar::fused::{self, HalfplaneScratch, PlanarScratch, PlanarZonotope};
use stmpc_geometry::planar::{self, ConvexPolygon, PlanarCut};
use stmpc_geometry::{GeometryError, HPolytope, Support, Tolerance};

/// The exact 2-D path, reusable across steps: build once with [`PlanarPre::new`], then
/// call [`PlanarPre::step_polygon`] (or [`one_step`](super::one_step)) for each target.
pub struct PlanarPre {
    sys: LtiSystem,
    a_inv: [[f64; 2]; 2],
    bu_center: [f64; 2],
    bu_gens: Vec<[f64; 2]>,
    zonotope: PlanarZonotope,
    x_rows: Vec<([f64; 2], f64)>,
    tol: Tolerance,
    last: Option<ConvexPolygon>,
    scratch: PlanarScratch,
    cut: HalfplaneScratch,
    rhs: Vec<f64>,
    reference: bool,
}

impl PlanarPre {
    /// `n = 2`, `A` invertible and `U` a box.
    pub fn applicable(sys: &LtiSystem) -> bool {
        let a = sys.a();
        sys.n() == 2
            && (a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)]).abs() > 1e-12
            && u_is_box(sys)
    }

    /// Precomputes `A⁻¹`, `−BU` and the rows of `X`.
    ///
    /// # Errors
    /// When `U` has no bounding box (empty or unbounded).
    pub fn new(sys: &LtiSystem, tol: &Tolerance) -> Result<Self> {
        let a = sys.a();
        let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
        let a_inv = [
            [a[(1, 1)] / det, -a[(0, 1)] / det],
            [-a[(1, 0)] / det, a[(0, 0)] / det],
        ];
        let (center, gens) = minus_bu(sys)?;
        let bu_center = [center[0], center[1]];
        let bu_gens: Vec<[f64; 2]> = gens.iter().map(|g| [g[0], g[1]]).collect();
        let x_rows = sys
            .x_set()
            .halfspaces()
            .map(|(a, b)| ([a[0], a[1]], b))
            .collect();
        Ok(PlanarPre {
            sys: sys.clone(),
            a_inv,
            bu_center,
            zonotope: PlanarZonotope::from_generators(bu_center, &bu_gens),
            bu_gens,
            x_rows,
            tol: *tol,
            last: None,
            scratch: PlanarScratch::default(),
            cut: HalfplaneScratch::default(),
            rhs: Vec::new(),
            reference: false,
        })
    }

    /// The same path with the reference kernel ([`PlanarPre::step_polygon_reference`]) in
    /// its steps when `reference` is true.
    pub fn with_reference(self, reference: bool) -> Self {
        PlanarPre { reference, ..self }
    }

    /// `A⁻¹(S ⊕ (−BU)) ∩ X` for a polygon `S`, by the general polygon operations.
    fn pre(&self, s: &ConvexPolygon) -> Result<ConvexPolygon> {
        let sum = s
            .minkowski_sum_zonotope(self.bu_center, &self.bu_gens, &self.tol)
            .ok_or_else(flat)?;
        let mut p = sum.mapped(self.a_inv, [0.0, 0.0]).ok_or_else(flat)?;
        for (a, b) in &self.x_rows {
            p = p.into_clipped(*a, *b, &self.tol).ok_or_else(flat)?;
        }
        Ok(p)
    }
}

/// `U` equals its bounding box.
pub(super) fn u_is_box(sys: &LtiSystem) -> bool {
    sys.u_set()
        .bounding_box()
        .is_ok_and(|bb| sys.u_set().contains_set(&bb).unwrap_or(false))
}

/// `−B U = −B c + Σⱼ [−rⱼ bⱼ, rⱼ bⱼ]` for the box `U = c + Πⱼ[−rⱼ, rⱼ]`, as its centre
/// `−B c` and generators `rⱼ bⱼ` (the segments' sign does not matter).
///
/// # Errors
/// When `U` has no bounding box (empty or unbounded).
pub(super) fn minus_bu(sys: &LtiSystem) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let ub = sys.u_set().bounding_box()?;
    let (c, r) = (ub.center(), ub.radii());
    let (b, n, m) = (sys.b(), sys.n(), sys.m());
    let center = (0..n)
        .map(|i| -(0..m).map(|j| b[(i, j)] * c[j]).sum::<f64>())
        .collect();
    let gens = (0..m)
        .map(|j| (0..n).map(|i| b[(i, j)] * r[j]).collect())
        .collect();
    Ok((center, gens))
}

/// The error of a `Pre` result without area.
fn flat() -> EngineError {
    EngineError::Geometry(GeometryError::Flat {
        what: "one-step set",
        radius: 0.0,
    })
}

/// The error of an empty or flat `Tˡ⁻¹ ⊖ D`.
fn no_room() -> EngineError {
    EngineError::NoInvariantSet {
        region: "Tˡ⁻¹ ⊖ D",
        explanation: "the disturbance set does not fit inside the previous set".into(),
    }
}

impl PlanarPre {
    /// `(T ⊖ D, Pre(T ⊖ D) ∩ X)` for a 2-D `T`, the second as its exact polygon, by the
    /// fused kernels on the path's buffers: `T ⊖ D`'s rows are `T`'s rows with the
    /// right-hand sides of
    /// [`pontryagin_rhs`] (the same inner approximation as the reference), intersected
    /// without a sort when they are in angle order
    /// ([`fused::intersect_sorted_halfplanes`]), and `Pre` is
    /// [`fused::sum_mapped_clipped`]. The same sets as
    /// [`PlanarPre::step_polygon_reference`] up to rounding (the target keeps `T`'s unit
    /// rows instead of recomputing them from the vertices).
    ///
    /// # Errors
    /// An empty or flat `T ⊖ D` or result.
    pub fn step_polygon(&mut self, prev: &HPolytope) -> Result<(HPolytope, ConvexPolygon)> {
        if self.reference {
            return self.step_polygon_reference(prev);
        }
        let d = self.sys.disturbance();
        if d.is_closed_form() && d.dim() == prev.dim() {
            // pontryagin_rhs's right-hand sides, into the path's buffer
            let eps = self.tol.distance(prev.scale());
            self.rhs.clear();
            for (a, b) in prev.halfspaces() {
                self.rhs.push(b - d.support_value(a)? - eps);
            }
        } else {
            self.rhs = pontryagin_rhs(prev, d, &self.tol)?;
        }
        let rhs = &self.rhs;
        let cut =
            fused::intersect_sorted_halfplanes(prev.rows_flat(), rhs, &self.tol, &mut self.cut)?;
        let (poly, edges) = match cut {
            PlanarCut::Polygon { polygon, edges } => (polygon, edges),
            PlanarCut::Empty | PlanarCut::Flat => return Err(no_room()),
        };
        let targets = fused::rows_of_edges(prev, &edges, rhs).ok_or(EngineError::Shape {
            what: "Tˡ⁻¹ (planar path)",
            expected_rows: 2,
            expected_cols: 1,
            rows: prev.dim(),
            cols: 1,
        })?;
        let next = fused::sum_mapped_clipped(
            &poly,
            self.cut.edge_angles(),
            &self.zonotope,
            self.a_inv,
            &self.x_rows,
            &self.tol,
            &mut self.scratch,
        )
        .ok_or_else(flat)?;
        Ok((targets, next))
    }

    /// [`PlanarPre::step_polygon`] by the general polygon operations (the reference):
    /// [`planar::pontryagin_polygon`], [`ConvexPolygon::minkowski_sum_zonotope`],
    /// [`ConvexPolygon::mapped`] and [`ConvexPolygon::into_clipped`] per row of `X`.
    ///
    /// # Errors
    /// An empty or flat `T ⊖ D` or result.
    pub fn step_polygon_reference(&self, prev: &HPolytope) -> Result<(HPolytope, ConvexPolygon)> {
        let poly = match planar::pontryagin_polygon(prev, self.sys.disturbance(), &self.tol) {
            Ok((poly, _)) => poly,
            Err(GeometryError::EmptySet { .. }) | Err(GeometryError::Flat { .. }) => {
                return Err(no_room())
            }
            Err(e) => return Err(e.into()),
        };
        let targets = planar::hpolytope_of(&poly);
        Ok((targets, self.pre(&poly)?))
    }
}

impl PreStep for PlanarPre {
    fn step(&mut self, prev: &HPolytope, _l: usize) -> Result<(HPolytope, HPolytope)> {
        let (targets, next) = self.step_polygon(prev)?;
        let h = planar::hpolytope_of(&next);
        self.last = Some(next);
        Ok((targets, h))
    }
    fn last_shape(&mut self) -> Option<Shape> {
        self.last.take().map(Shape::Polygon)
    }
}
