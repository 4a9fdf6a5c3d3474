//! Reading a scenario file's TOML into its typed schema, with errors that give the field
//! path, the line and the column: `system.X.lo: invalid type: floating point `-200.0`,
//! expected a sequence (line 5, column 16)`.
//!
//! The path comes from [`serde_path_to_error`] (the table keys and array indices down to
//! the value that failed), the position from the span of [`toml::de::Error`]. A syntax
//! error, which has no field yet, is reported at `scenario`. No schema uses
//! `#[serde(flatten)]`, so an unknown key lists the keys its table accepts.
//!
//! Entry point: [`from_toml`].

use crate::scenario::single::{err, ScenarioError};
use serde::de::DeserializeOwned;

/// 1-based line and column of byte `offset` in `text` (columns count characters).
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// The longest error message kept whole, in characters: a message quoting a long value
/// (`invalid type: string "xxx…"`) keeps its start and says how long it was.
const MAX_MESSAGE_CHARS: usize = 300;

/// `message`, cut to [`MAX_MESSAGE_CHARS`] characters when longer.
fn shortened(message: &str) -> String {
    let total = message.chars().count();
    if total <= MAX_MESSAGE_CHARS {
        return message.to_string();
    }
    let head: String = message.chars().take(MAX_MESSAGE_CHARS).collect();
    format!("{head}… (a message of {total} characters, cut)")
}

/// `message (line L, column C)`, or the message alone when the error has no position.
fn located(text: &str, e: &toml::de::Error) -> String {
    let message = shortened(e.message().trim_end());
    let message = message.as_str();
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            format!("{message} (line {line}, column {column})")
        }
        None => message.to_string(),
    }
}

/// Parses `text` as the schema `T`; the error names the field path (`scenario` for a
/// syntax error or a missing top-level table), the reason, the line and the column.
///
/// # Errors
/// The first value that does not fit the schema, or the first syntax error.
pub fn from_toml<T: DeserializeOwned>(text: &str) -> Result<T, ScenarioError> {
    let de = toml::Deserializer::parse(text).map_err(|e| err("scenario", located(text, &e)))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { "scenario".into() } else { path };
        err(&path, located(text, e.inner()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::single::Scenario;

    const GRID: &str = crate::scenario::GRID_DEFAULT;

    #[test]
    fn a_wrong_type_names_the_path_line_and_column() {
        let text = GRID.replace("lo = [-200.0, -60.0]", "lo = -200.0");
        let e = from_toml::<Scenario>(&text).unwrap_err();
        let line = 1 + text[..text.find("lo = -200.0").unwrap()]
            .matches('\n')
            .count();
        assert_eq!(e.path, "system.X.lo", "{e}");
        assert!(
            e.reason.contains("expected a sequence")
                && e.reason.contains(&format!("(line {line}, column ")),
            "{e}"
        );
    }

    #[test]
    fn an_unquoted_string_is_a_syntax_error_with_its_position() {
        let text = GRID.replace("name = \"grid-generator", "name = grid-generator");
        let e = from_toml::<Scenario>(&text).unwrap_err();
        assert_eq!(e.path, "scenario");
        let line = 1 + text[..text.find("name = grid").unwrap()]
            .matches('\n')
            .count();
        assert!(
            e.reason.contains(&format!("(line {line}, column 8)")),
            "{e}"
        );
    }

    #[test]
    fn an_unknown_key_in_the_system_table_lists_the_accepted_keys() {
        let text = GRID.replacen("\nT_s = 0.2\n", "\nT_s = 0.2\nTs = 0.2\n", 1);
        let e = from_toml::<Scenario>(&text).unwrap_err();
        assert_eq!(e.path, "system.Ts", "{e}");
        assert!(
            e.reason.contains("unknown field `Ts`, expected one of")
                && e.reason.contains("`A_c`")
                && e.reason.contains("`U`"),
            "{e}"
        );
    }

    #[test]
    fn an_entry_of_an_array_of_tables_is_named_by_its_index() {
        let text = crate::scenario::FLEET_DEFAULT.replacen("id = 2", "id = \"two\"", 1);
        let e = from_toml::<crate::scenario::vehicles::FleetScenario>(&text).unwrap_err();
        assert_eq!(e.path, "fleet.vehicles[1].id", "{e}");
        assert!(e.reason.contains("line "), "{e}");
    }

    #[test]
    fn line_and_column_count_characters_from_one() {
        assert_eq!(line_column("a = 1\nδω = x", 6), (2, 1));
        assert_eq!(line_column("a = 1\nδω = x", "a = 1\nδω".len()), (2, 3));
        assert_eq!(line_column("", 10), (1, 1));
    }
}
