//! The dynamics a scenario gives, `x⁺ = A x + B u + d` with `x ∈ X`: one spec and one
//! validation for the single system's `[system]` and for every fleet model
//! (`[fleet.model]`, `fleet.classes[i].model`).
//!
//! The pair is given either discretely (`A`, `B`) or continuously (`A_c`, `B_c`, sampled
//! at `T_s` with a zero-order hold, eq. (28)); `X` is the state constraint box. The input
//! bounds `U` and the disturbance box `D` sit next to the dynamics in `[system]` and in
//! the fleet's class, so they are checked by [`BoxSpec::validate`] and
//! [`BoxSpec::validate_disturbance`] with their own paths, and joined to the dynamics by
//! [`DynamicsSpec::system`].
//!
//! Entry points: [`DynamicsSpec`] ([`DynamicsSpec::validate`], [`DynamicsSpec::system`]),
//! [`mat`].

use crate::scenario::single::{err, matrix, BoxSpec, ScenarioError};
use faer::Mat;
use stmpc_engine::disturbance::Disturbance;
use stmpc_engine::LtiSystem;
use stmpc_geometry::{AxisBox, HPolytope};

/// Defines a table whose first keys are the dynamics' (`A`, `B`, `A_c`, `B_c`, `T_s`, `X`,
/// `states`), followed by its own fields: [`DynamicsSpec`] itself, and the tables as they
/// stand in a file around it (`[system]`, `[fleet.model]`), flat structs rather than
/// `#[serde(flatten)]` so that an unknown key is reported with the list of the keys the
/// table accepts. With `=> Spec`, also the conversions between the table and
/// `Spec { dynamics, own fields… }`.
macro_rules! dynamics_table {
    (
        $(#[$meta:meta])*
        pub struct $table:ident => $spec:ident {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty, )*
        }
    ) => {
        $crate::scenario::dynamics::dynamics_table! {
            $(#[$meta])*
            pub struct $table {
                $( $(#[$fmeta])* pub $field: $ty, )*
            }
        }
        impl From<$table> for $spec {
            fn from(t: $table) -> Self {
                $spec {
                    dynamics: $crate::scenario::dynamics::DynamicsSpec {
                        A: t.A,
                        B: t.B,
                        A_c: t.A_c,
                        B_c: t.B_c,
                        T_s: t.T_s,
                        X: t.X,
                        states: t.states,
                    },
                    $( $field: t.$field, )*
                }
            }
        }
        impl From<$spec> for $table {
            fn from(s: $spec) -> Self {
                let d = s.dynamics;
                $table {
                    A: d.A,
                    B: d.B,
                    A_c: d.A_c,
                    B_c: d.B_c,
                    T_s: d.T_s,
                    X: d.X,
                    states: d.states,
                    $( $field: s.$field, )*
                }
            }
        }
    };
    (
        $(#[$meta:meta])*
        pub struct $table:ident {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty, )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(non_snake_case)]
        pub struct $table {
            /// Discrete `A`.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub A: Option<Vec<Vec<f64>>>,
            /// Discrete `B`.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub B: Option<Vec<Vec<f64>>>,
            /// Continuous `A_c`.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub A_c: Option<Vec<Vec<f64>>>,
            /// Continuous `B_c`.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub B_c: Option<Vec<Vec<f64>>>,
            /// Sampling time of the continuous form, seconds.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub T_s: Option<f64>,
            /// State constraints (for a fleet model: relative to the waypoint's
            /// equilibrium).
            pub X: $crate::scenario::single::BoxSpec,
            /// Names of the states with their units, e.g. `["δ [deg]", "ω [rad/s]"]`, for
            /// the axes of the figures (default: `state 1`, `state 2`, …).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub states: Option<Vec<String>>,
            $( $(#[$fmeta])* pub $field: $ty, )*
        }
    };
}
pub(crate) use dynamics_table;

dynamics_table! {
    /// The dynamics `(A, B)` or `(A_c, B_c, T_s)` and the state constraints `X`.
    ///
    /// In a file its fields stand directly in the table that holds it (`[system]`,
    /// `[fleet.model]`): the tables as written
    /// ([`SystemTable`](crate::scenario::single::SystemTable),
    /// [`ModelTable`](crate::scenario::vehicles::ModelTable)) repeat its keys
    /// (all three defined by one macro, `dynamics_table`).
    pub struct DynamicsSpec {}
}

/// Which of the two forms a [`DynamicsSpec`] gives, with the names of its matrices.
struct Form<'a> {
    a: (&'static str, &'a [Vec<f64>]),
    b: (&'static str, &'a [Vec<f64>]),
    ts: Option<f64>,
}

impl DynamicsSpec {
    /// The form given, or the error at `path` when it is neither or both.
    fn form(&self, path: &str) -> Result<Form<'_>, ScenarioError> {
        match (&self.A, &self.B, &self.A_c, &self.B_c, self.T_s) {
            (Some(a), Some(b), None, None, None) => Ok(Form {
                a: ("A", a),
                b: ("B", b),
                ts: None,
            }),
            (None, None, Some(a), Some(b), Some(ts)) => Ok(Form {
                a: ("A_c", a),
                b: ("B_c", b),
                ts: Some(ts),
            }),
            _ => Err(err(path, "give either A and B, or A_c, B_c and T_s")),
        }
    }

    /// `(n, m)`, checking the form, the shapes and finiteness of the matrices, `T_s > 0`
    /// and `X`; errors name the field under `path`, e.g. `fleet.classes[2].model.A_c[0][1]`.
    ///
    /// # Errors
    /// The first field that is wrong, with its path.
    pub fn validate(&self, path: &str) -> Result<(usize, usize), ScenarioError> {
        let f = self.form(path)?;
        let (an, bn) = (format!("{path}.{}", f.a.0), format!("{path}.{}", f.b.0));
        let (n, _) = matrix(&an, f.a.1, None, None)?;
        matrix(&an, f.a.1, Some(n), Some(n))?;
        let (_, m) = matrix(&bn, f.b.1, Some(n), None)?;
        if let Some(ts) = f.ts.filter(|ts| !(ts.is_finite() && *ts > 0.0)) {
            return Err(err(
                &format!("{path}.T_s"),
                format!("sampling time {ts} must be positive"),
            ));
        }
        // the zero-order hold's cost is bounded, its result may still not be a double
        if let Some(ts) = f.ts {
            if let Err(e @ stmpc_engine::EngineError::SamplingTimeTooLong { .. }) =
                LtiSystem::discretize(&mat(f.a.1), &mat(f.b.1), ts)
            {
                return Err(err(&format!("{path}.T_s"), e.to_string()));
            }
        }
        self.X.validate(&format!("{path}.X"), n)?;
        if let Some(names) = &self.states {
            if names.len() != n {
                return Err(err(
                    &format!("{path}.states"),
                    format!("{} names for {n} states", names.len()),
                ));
            }
            if let Some(k) = names.iter().position(|s| s.trim().is_empty()) {
                return Err(err(&format!("{path}.states[{k}]"), "a state name is empty"));
            }
        }
        Ok((n, m))
    }

    /// The name of state `i` (`states[i]`, or `state i+1`).
    pub fn state_name(&self, i: usize) -> String {
        self.states
            .as_ref()
            .and_then(|s| s.get(i).cloned())
            .unwrap_or_else(|| format!("state {}", i + 1))
    }

    /// The system `x⁺ = A x + B u + d`, `x ∈ X`, `u ∈ U`, `d ∈ D` (the continuous form
    /// discretised with a zero-order hold, the system then knowing its `T_s`; the
    /// discrete form has none); `path` names the dynamics in the error.
    ///
    /// # Errors
    /// Invalid dynamics (as [`DynamicsSpec::validate`]), or the engine refusing the
    /// system.
    pub fn system(&self, path: &str, u: &BoxSpec, d: &BoxSpec) -> anyhow::Result<LtiSystem> {
        let f = self.form(path)?;
        let (a, b) = match f.ts {
            None => (mat(f.a.1), mat(f.b.1)),
            Some(ts) => LtiSystem::discretize(&mat(f.a.1), &mat(f.b.1), ts)?,
        };
        let dist = Disturbance::Box(AxisBox::new(&d.lo, &d.hi)?);
        let sys = LtiSystem::new(a, b, self.X.polytope()?, u.polytope()?, dist)?;
        Ok(match f.ts {
            Some(ts) => sys.with_sampling_time(ts)?,
            None => sys,
        })
    }
}

impl BoxSpec {
    /// Checks a disturbance box: `dim` bounds as [`BoxSpec::validate`], and `0 ∈ D`.
    ///
    /// # Errors
    /// As [`BoxSpec::validate`], or `path: the disturbance set must contain 0`.
    pub fn validate_disturbance(&self, path: &str, dim: usize) -> Result<(), ScenarioError> {
        self.validate(path, dim)?;
        if self.lo.iter().any(|v| *v > 0.0) || self.hi.iter().any(|v| *v < 0.0) {
            return Err(err(path, "the disturbance set must contain 0"));
        }
        Ok(())
    }

    /// The box as an H-polytope.
    ///
    /// # Errors
    /// Bounds the geometry refuses (validation rules them out).
    pub fn polytope(&self) -> anyhow::Result<HPolytope> {
        Ok(HPolytope::from_box(&self.lo, &self.hi)?)
    }
}

/// A validated matrix (rows of equal length, at least one) as a dense matrix.
pub fn mat(rows: &[Vec<f64>]) -> Mat<f64> {
    let cols = rows.first().map_or(0, Vec::len);
    Mat::from_fn(rows.len(), cols, |i, j| rows[i][j])
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn spec() -> DynamicsSpec {
        DynamicsSpec {
            A: None,
            B: None,
            A_c: Some(vec![vec![0.0, 1.0], vec![0.0, 0.0]]),
            B_c: Some(vec![vec![0.0], vec![1.0]]),
            T_s: Some(0.1),
            X: BoxSpec {
                lo: vec![-1.0, -1.0],
                hi: vec![1.0, 1.0],
            },
            states: None,
        }
    }

    #[test]
    fn state_names_are_one_per_state_and_not_empty() {
        let mut s = spec();
        assert_eq!(s.state_name(1), "state 2");
        s.states = Some(vec!["p [m]".into()]);
        assert_eq!(
            s.validate("system").unwrap_err().to_string(),
            "system.states: 1 names for 2 states"
        );
        s.states = Some(vec!["p [m]".into(), " ".into()]);
        assert_eq!(
            s.validate("system").unwrap_err().to_string(),
            "system.states[1]: a state name is empty"
        );
        s.states = Some(vec!["p [m]".into(), "v [m/s]".into()]);
        assert_eq!(s.validate("system").unwrap(), (2, 1));
        assert_eq!(s.state_name(1), "v [m/s]");
    }

    #[test]
    fn errors_name_the_field_under_the_given_path() {
        assert_eq!(spec().validate("fleet.classes[2].model").unwrap(), (2, 1));
        let mut s = spec();
        s.A_c.as_mut().unwrap()[0][1] = f64::NAN;
        let e = s.validate("fleet.classes[2].model").unwrap_err();
        assert_eq!(
            e.to_string(),
            "fleet.classes[2].model.A_c[0][1]: entry is not finite"
        );
        let mut s = spec();
        s.T_s = Some(0.0);
        assert_eq!(
            s.validate("system").unwrap_err().to_string(),
            "system.T_s: sampling time 0 must be positive"
        );
        // a hold double precision cannot compute: refused at once, naming T_s
        for ts in [1e308, f64::MAX] {
            s.T_s = Some(ts);
            let e = s.validate("system").unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("system.T_s: T_s = {ts:?}: the zero-order hold")),
                "{e}"
            );
        }
        s.T_s = Some(0.0);
        s.A = s.A_c.clone();
        assert_eq!(
            s.validate("system").unwrap_err().to_string(),
            "system: give either A and B, or A_c, B_c and T_s"
        );
        let mut s = spec();
        s.X.lo.pop();
        assert_eq!(s.validate("fleet.model").unwrap_err().path, "fleet.model.X");
    }

    #[test]
    fn a_disturbance_box_must_hold_the_origin() {
        let d = BoxSpec {
            lo: vec![0.1],
            hi: vec![0.2],
        };
        assert_eq!(
            d.validate_disturbance("system.D", 1)
                .unwrap_err()
                .to_string(),
            "system.D: the disturbance set must contain 0"
        );
    }
}
