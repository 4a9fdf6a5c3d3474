//! Degenerate and malformed input gets a typed error, never a panic.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use stmpc_geometry::ops::{minimize, projection};
use stmpc_geometry::{
    AxisBox, Ball, GeometryError as E, HPolytope, Support, Tolerance, VPolytope, Zonotope,
};

const TOL: Tolerance = Tolerance::DEFAULT;

fn square() -> HPolytope {
    HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap()
}

#[test]
fn non_finite_entries() {
    assert!(matches!(
        HPolytope::from_halfspaces(&[vec![f64::NAN, 0.0]], &[1.0]),
        Err(E::NonFinite {
            what: "A",
            row: 0,
            col: 0,
            ..
        })
    ));
    assert!(matches!(
        HPolytope::from_box(&[0.0], &[f64::INFINITY]),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        Ball::new(&[0.0], f64::NAN),
        Err(E::InvalidArgument {
            what: "ball radius",
            ..
        })
    ));
    assert!(matches!(
        Zonotope::new(&[0.0], &[vec![f64::NAN]]),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        VPolytope::from_points(&[vec![f64::NEG_INFINITY]]),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        square().translated(&[f64::NAN, 0.0]),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        square().support(&[0.0, f64::NAN]),
        Err(E::NonFinite {
            what: "LP objective",
            ..
        })
    ));
}

#[test]
fn dimension_mismatches() {
    let p = square();
    let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
    assert!(matches!(
        p.intersection(&cube),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        p.pontryagin_difference(&cube),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        p.contains_set(&cube),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        p.support(&[1.0]),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        AxisBox::new(&[0.0], &[1.0, 2.0]),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        HPolytope::from_vertices(&[vec![0.0, 1.0], vec![1.0]]),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(!p.contains(&[0.0]));
}

#[test]
fn zero_rows_and_zero_dimension() {
    assert!(matches!(
        HPolytope::from_halfspaces(&[vec![0.0, 0.0]], &[-2.0]),
        Err(E::InfeasibleZeroRow { row: 0, .. })
    ));
    assert_eq!(
        HPolytope::from_halfspaces(&[vec![0.0, 0.0]], &[2.0])
            .unwrap()
            .n_rows(),
        0
    );
    assert!(matches!(
        HPolytope::from_halfspaces(&[vec![]], &[1.0]),
        Err(E::ZeroDimension { .. })
    ));
    assert!(matches!(
        AxisBox::new(&[], &[]),
        Err(E::ZeroDimension { .. })
    ));
}

#[test]
fn inverted_bounds_name_the_coordinate() {
    let e = AxisBox::new(&[0.0, 20.0], &[1.0, 10.0]).unwrap_err();
    assert_eq!(
        e,
        E::InvertedBounds {
            what: "box",
            index: 1,
            lo: 20.0,
            hi: 10.0
        }
    );
    assert_eq!(e.to_string(), "box[1]: lower bound 20 above upper bound 10");
}

#[test]
fn empty_sets_are_reported() {
    let p = HPolytope::from_halfspaces(
        &[
            vec![1.0, 0.0],
            vec![-1.0, 0.0],
            vec![0.0, 1.0],
            vec![0.0, -1.0],
        ],
        &[-1.0, 0.0, 1.0, 1.0],
    )
    .unwrap();
    assert!(p.is_empty().unwrap());
    assert!(matches!(p.minimized(), Err(E::EmptySet { .. })));
    assert!(matches!(p.vertices(), Err(E::EmptySet { .. })));
    assert!(matches!(p.support(&[1.0, 0.0]), Err(E::EmptySet { .. })));
    let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3])
        .unwrap()
        .pontryagin_difference(&AxisBox::symmetric(&[0.6; 3]).unwrap())
        .unwrap();
    assert!(cube.is_empty().unwrap());
    assert!(matches!(cube.minimized(), Err(E::EmptySet { .. })));
}

#[test]
fn unbounded_polyhedra_are_reported() {
    let half = HPolytope::from_halfspaces(
        &[vec![1.0, 0.0], vec![0.0, 1.0], vec![0.0, -1.0]],
        &[1.0, 1.0, 1.0],
    )
    .unwrap();
    assert!(!half.is_bounded().unwrap());
    assert!(matches!(half.minimized(), Err(E::Unbounded { .. })));
    assert!(matches!(
        half.support(&[-1.0, 0.0]),
        Err(E::Unbounded { .. })
    ));
    let slab3 =
        HPolytope::from_halfspaces(&[vec![1.0, 0.0, 0.0], vec![-1.0, 0.0, 0.0]], &[1.0, 1.0])
            .unwrap();
    assert!(matches!(slab3.minimized(), Err(E::Unbounded { .. })));
    assert!(matches!(slab3.vertices(), Err(E::Unbounded { .. })));
    assert!(HPolytope::universe(2)
        .unwrap()
        .is_bounded()
        .is_ok_and(|b| !b));
}

#[test]
fn flat_sets_are_refused_clearly() {
    // the segment {0 ≤ x ≤ 1, y = 0}
    let seg = HPolytope::from_halfspaces(
        &[
            vec![1.0, 0.0],
            vec![-1.0, 0.0],
            vec![0.0, 1.0],
            vec![0.0, -1.0],
        ],
        &[1.0, 0.0, 0.0, 0.0],
    )
    .unwrap();
    assert!(!seg.is_empty().unwrap());
    let r = seg.minimized();
    assert!(matches!(r, Err(E::Flat { .. })), "{r:?}");
    let flat3 = HPolytope::from_box(&[0.0, 0.0, 0.0], &[1.0, 1.0, 0.0]).unwrap();
    assert!(matches!(
        minimize::minimized(&flat3, &TOL),
        Err(E::Flat { .. })
    ));
    assert!(matches!(
        HPolytope::from_vertices(&[
            vec![0.0, 0.0, 0.0],
            vec![1.0, 0.0, 0.0],
            vec![0.0, 1.0, 0.0]
        ]),
        Err(E::Flat { .. })
    ));
    assert!(matches!(
        Zonotope::new(&[0.0, 0.0], &[vec![1.0, 1.0]])
            .unwrap()
            .to_hpolytope(&Tolerance::DEFAULT),
        Err(E::Flat { .. })
    ));
    assert!(matches!(
        square().scaled(0.0),
        Err(E::InvalidArgument { .. })
    ));
}

#[test]
fn bad_coordinates_and_singular_maps() {
    let cube = HPolytope::from_box(&[0.0; 3], &[1.0; 3]).unwrap();
    assert!(matches!(
        projection::projection(&cube, &[0, 3], &TOL),
        Err(E::InvalidCoordinate { index: 3, .. })
    ));
    assert!(matches!(
        projection::projection(&cube, &[1, 1], &TOL),
        Err(E::InvalidCoordinate {
            reason: "repeated",
            ..
        })
    ));
    assert!(matches!(
        projection::projection(&cube, &[], &TOL),
        Err(E::ZeroDimension { .. })
    ));
    let singular = faer::mat![[1.0, 2.0], [2.0, 4.0]];
    assert!(matches!(
        square().affine_image(&singular, None),
        Err(E::Singular { .. })
    ));
}

#[test]
fn bad_json_is_an_error_not_a_panic() {
    for text in [
        "{}",
        "{\"A\": [[1.0]], \"b\": []}",
        "{\"A\": [[1.0, \"x\"]], \"b\": [1.0]}",
        "{\"A\": [[0.0]], \"b\": [-1.0]}",
        "[1,2]",
        "{\"A\": [[]], \"b\": [1.0]}",
    ] {
        assert!(serde_json::from_str::<HPolytope>(text).is_err(), "{text}");
    }
    let p: HPolytope = serde_json::from_str("{\"A\": [], \"b\": [], \"dim\": 3}").unwrap();
    assert_eq!(p.dim(), 3);
}
