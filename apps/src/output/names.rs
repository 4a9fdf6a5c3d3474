//! Names from scenario files (scenario, class and case names), made safe to show.
//!
//! A name may hold any text, including control characters (an escape sequence that
//! recolours or clears the terminal, a carriage return that overwrites a line). The
//! terminal gets [`terminal`] (control characters escaped the way `char::escape_debug`
//! writes them, everything else as is); file names get [`file_component`] (only
//! `[A-Za-z0-9._-]`, the rest replaced by `_`). JSON output needs neither: serde_json
//! escapes control characters itself.
//!
//! Every name is at most [`MAX_NAME_CHARS`] characters ([`check_name`], run by the
//! scenario validators): a name is drawn into figures, file names and terminal lines, at
//! a cost per character.

/// The longest scenario, class or case name, in characters (Unicode scalar values).
pub const MAX_NAME_CHARS: usize = 200;

/// `Ok` for a name of at most [`MAX_NAME_CHARS`] characters; otherwise the error names
/// `path`, the length and the limit.
///
/// # Errors
/// A name over the limit.
pub fn check_name(path: &str, name: &str) -> Result<(), crate::scenario::single::ScenarioError> {
    // counting stops past the limit: a name of 10⁹ characters costs no more than one of 201
    let chars = name.chars().take(MAX_NAME_CHARS + 1).count();
    if chars <= MAX_NAME_CHARS {
        return Ok(());
    }
    Err(crate::scenario::single::ScenarioError {
        path: path.to_string(),
        reason: format!(
            "{} characters, above the limit of {MAX_NAME_CHARS} (names are drawn into figures, file names and terminal lines)",
            name.chars().count()
        ),
    })
}

/// `s` with every control character escaped (`\u{1b}`, `\n`, `\r`, `\t`, …).
pub fn terminal(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_control() {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    out
}

/// `s` as one safe file-name component: ASCII letters, digits, `.`, `_` and `-` kept,
/// everything else (path separators, control characters, spaces, non-ASCII) replaced
/// by `_`; an empty name becomes `_`.
pub fn file_component(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.chars().all(|c| c == '.') {
        format!("_{out}")
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_for_the_terminal() {
        assert_eq!(terminal("UV1"), "UV1");
        assert_eq!(terminal("δ-fleet ✓"), "δ-fleet ✓");
        assert_eq!(terminal("a\u{1b}[2Jb"), "a\\u{1b}[2Jb");
        assert_eq!(terminal("x\ry\nz\t"), "x\\ry\\nz\\t");
        assert_eq!(terminal("\u{7f}\u{9b}"), "\\u{7f}\\u{9b}");
        assert!(!terminal("\u{0}\u{7}\u{1b}").chars().any(char::is_control));
    }

    #[test]
    fn file_components_hold_no_separator_or_control_character() {
        assert_eq!(file_component("impulse_g39"), "impulse_g39");
        assert_eq!(file_component("../../etc/x"), ".._.._etc_x");
        assert_eq!(file_component("a\u{1b}b c/δ"), "a_b_c__");
        assert_eq!(file_component(""), "_");
        assert_eq!(file_component(".."), "_..");
    }
}
