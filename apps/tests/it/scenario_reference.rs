//! The scenario reference against the schemas: every key a loader accepts (walked from
//! the types by `stmpc_apps::scenario::schema_keys::keys`, not listed by hand) appears
//! in its annotated template (`stmpc scenario template …`) and in `docs/scenarios.md`;
//! each template loads through its loader as it is.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use stmpc_apps::scenario::network::Ieee39Scenario;
use stmpc_apps::scenario::schema_keys::{keys, Key};
use stmpc_apps::scenario::single::Scenario;
use stmpc_apps::scenario::template::Template;
use stmpc_apps::scenario::vehicles::FleetScenario;

fn reference() -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/scenarios.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn schema(t: Template) -> Vec<Key> {
    match t {
        Template::Grid => keys::<Scenario>(),
        Template::Fleet => keys::<FleetScenario>(),
        Template::Ieee39 => keys::<Ieee39Scenario>(),
    }
}

/// Whether `word` stands in `text` as a whole word (not inside a longer identifier).
fn has_word(text: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    text.match_indices(word).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + word.len()..].chars().next();
        !before.is_some_and(ident) && !after.is_some_and(ident)
    })
}

#[test]
fn the_schema_walk_finds_every_table() {
    // a sanity check of the walk itself: nested tables, arrays of tables, enumerations
    let grid = schema(Template::Grid);
    assert!(grid.len() > 40, "{grid:?}");
    let fleet: Vec<String> = schema(Template::Fleet).iter().map(Key::path).collect();
    assert!(fleet.contains(&"fleet.vehicles[].waypoints.walk.step_max".to_string()));
    let ieee: Vec<String> = schema(Template::Ieee39).iter().map(Key::path).collect();
    assert!(ieee.contains(&"cases[].t_clear".to_string()), "{ieee:?}");
}

#[test]
fn every_template_loads_through_its_loader() {
    Scenario::from_toml(Template::Grid.text()).unwrap();
    FleetScenario::from_toml_with(Template::Fleet.text(), &[]).unwrap();
    Ieee39Scenario::from_toml_with(Template::Ieee39.text(), &[]).unwrap();
}

#[test]
fn every_key_a_loader_accepts_is_in_its_template() {
    for t in Template::ALL {
        let text = t.text();
        let missing: Vec<String> = schema(t)
            .iter()
            .filter(|k| !has_word(text, &k.name))
            .map(Key::path)
            .collect();
        assert!(
            missing.is_empty(),
            "template {}: keys missing: {missing:?}",
            t.name()
        );
    }
}

#[test]
fn every_key_a_loader_accepts_is_in_the_reference() {
    let doc = reference();
    for t in Template::ALL {
        let missing: Vec<String> = schema(t)
            .iter()
            .filter(|k| {
                // the key's whole path, or its table's path and its name (a box's `lo`,
                // a variant's `"vertex"`), each in backticks
                // `key`, or a table's heading `[table]` / `[[table]]`
                let quoted = |w: &str| {
                    let bare = w.replace("[]", "");
                    [
                        format!("`{w}`"),
                        format!("`[{bare}]`"),
                        format!("`[[{bare}]]`"),
                    ]
                    .iter()
                    .any(|q| doc.contains(q.as_str()))
                };
                let named = quoted(&k.name) || quoted(&format!("\"{}\"", k.name));
                !(quoted(&k.path()) || (named && (k.table.is_empty() || quoted(&k.table))))
            })
            .map(Key::path)
            .collect();
        assert!(
            missing.is_empty(),
            "docs/scenarios.md ({}): keys missing: {missing:?}",
            t.name()
        );
    }
}

#[test]
fn the_reference_names_no_key_that_the_loaders_refuse() {
    // every `key = ` line of the reference's examples is a key of some schema
    let doc = reference();
    let known: Vec<String> = Template::ALL
        .iter()
        .flat_map(|t| schema(*t))
        .map(|k| k.name)
        .collect();
    let mut in_example = false;
    for line in doc.lines() {
        if line.starts_with("```") {
            in_example = line.starts_with("```toml");
            continue;
        }
        let Some((key, _)) = line.split_once(" = ") else {
            continue;
        };
        let key = key.trim().trim_start_matches('#').trim();
        if in_example && !key.contains(' ') && !key.is_empty() {
            assert!(
                known.contains(&key.to_string()),
                "unknown key {key} in: {line}"
            );
        }
    }
}
