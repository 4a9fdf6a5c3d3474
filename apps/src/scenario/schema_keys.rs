//! The keys a scenario file accepts, read from the schema types themselves: the test of
//! the annotated templates ([`crate::scenario::template`]) and of `docs/scenarios.md`
//! compares them with this list, so a field added to a schema and not documented fails.
//!
//! Every table of a schema denies unknown keys, and serde's error for an unknown key
//! lists the keys the table accepts (`unknown field `__probe__`, expected one of `lo`,
//! `hi``), as its error for an unknown variant lists the variants. [`keys`] feeds the
//! loader a probe key at the root and then inside every key it found (as a table, and as
//! an array of tables), so it walks the whole schema without a hand-written list.
//!
//! Entry point: [`keys`].

use serde::de::DeserializeOwned;

/// The probe key (no schema has a key of that name).
const PROBE: &str = "__probe__";

/// Tables nest at most this deep in any schema (a bound on the walk).
const MAX_DEPTH: usize = 8;

/// One key of a schema: where it stands and its name.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Key {
    /// The table it stands in, dotted, `[]` marking an array of tables
    /// (`fleet.vehicles[].waypoints`); empty for the top level.
    pub table: String,
    /// The key (or, for an enumeration, one of its variants: `sine`, `"vertex"`).
    pub name: String,
}

impl Key {
    /// `table.name`, or `name` at the top level.
    pub fn path(&self) -> String {
        if self.table.is_empty() {
            self.name.clone()
        } else {
            format!("{}.{}", self.table, self.name)
        }
    }
}

/// A step down from a table: into the value of a key, or into the first table of an
/// array of tables.
#[derive(Clone)]
enum Step {
    Key(String),
    Array(String),
}

/// The TOML document with `inner` (an inline table) at `path`.
fn document(path: &[Step], inner: &str) -> String {
    let mut value = inner.to_string();
    for step in path.iter().rev() {
        value = match step {
            Step::Key(k) => format!("{{ {k} = {value} }}"),
            Step::Array(k) => format!("{{ {k} = [{value}] }}"),
        };
    }
    // the outermost inline table is the document itself
    value
        .strip_prefix('{')
        .and_then(|v| v.strip_suffix('}'))
        .unwrap_or(&value)
        .to_string()
}

/// The keys (or variants) the loader of `T` lists when it meets the probe at `path`, or
/// nothing when the value at `path` is not a table (or no schema path leads there).
fn accepted<T: DeserializeOwned>(path: &[Step]) -> Vec<String> {
    let doc = document(path, &format!("{{ {PROBE} = 0 }}"));
    let Err(e) = toml::from_str::<T>(&doc) else {
        return Vec::new();
    };
    let message = e.message();
    let unknown = [
        format!("unknown field `{PROBE}`"),
        format!("unknown variant `{PROBE}`"),
    ];
    let Some(rest) = unknown
        .iter()
        .find_map(|u| message.find(u.as_str()).map(|i| &message[i + u.len()..]))
    else {
        return Vec::new();
    };
    // `, expected one of `a`, `b`` / `, expected `a` or `b``: the backticked names
    rest.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

fn table_name(path: &[Step]) -> String {
    path.iter()
        .map(|s| match s {
            Step::Key(k) => k.clone(),
            Step::Array(k) => format!("{k}[]"),
        })
        .collect::<Vec<_>>()
        .join(".")
}

fn walk<T: DeserializeOwned>(path: &mut Vec<Step>, names: Vec<String>, out: &mut Vec<Key>) {
    for name in names {
        out.push(Key {
            table: table_name(path),
            name: name.clone(),
        });
        if path.len() >= MAX_DEPTH {
            continue;
        }
        for step in [Step::Key(name.clone()), Step::Array(name.clone())] {
            path.push(step);
            let inner = accepted::<T>(path);
            if !inner.is_empty() {
                walk::<T>(path, inner, out);
                path.pop();
                break;
            }
            path.pop();
        }
    }
}

/// Every key (and enumeration variant) a file of schema `T` accepts, table by table, in
/// the order the schema declares them.
pub fn keys<T: DeserializeOwned>() -> Vec<Key> {
    let mut out = Vec::new();
    walk::<T>(&mut Vec::new(), accepted::<T>(&[]), &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::single::Scenario;

    #[test]
    fn the_walk_finds_nested_tables_arrays_of_tables_and_variants() {
        let grid: Vec<String> = keys::<Scenario>().iter().map(Key::path).collect();
        for k in [
            "name",
            "system.A_c",
            "system.X.lo",
            "system.D.hi",
            "family.facet_cap",
            "study.runs",
            "limits.max_memory_mb",
        ] {
            assert!(grid.contains(&k.to_string()), "{k} not in {grid:?}");
        }
        let fleet: Vec<String> = keys::<crate::scenario::vehicles::FleetScenario>()
            .iter()
            .map(Key::path)
            .collect();
        for k in [
            "fleet.model.K_target",
            "fleet.classes[].model.pos",
            "fleet.vehicles[].waypoints.sine.offset",
            "fleet.vehicles[].waypoints.walk.turn",
            "fleet.disturbance.uniform",
        ] {
            assert!(fleet.contains(&k.to_string()), "{k} not in {fleet:?}");
        }
    }
}
