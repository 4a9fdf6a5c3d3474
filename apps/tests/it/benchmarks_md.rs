//! BENCHMARKS.md has the structure `benches/scripts/benchmarks.sh` generates: a header
//! naming the machine, commit, date and mode; every section of
//! `benches/tools/benchmarks.py`'s `SECTIONS` between its markers, in order; a target
//! beside every table; and no wording of a log (what the before-stop hook flags).
#![allow(clippy::unwrap_used)]

use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The section names of `SECTIONS` in the generator's formatter, in order.
fn generated_sections() -> Vec<String> {
    let py = std::fs::read_to_string(root().join("benches/tools/benchmarks.py")).unwrap();
    let block = py
        .split("SECTIONS = [")
        .nth(1)
        .unwrap()
        .split("\n]")
        .next()
        .unwrap();
    block
        .lines()
        .filter_map(|l| l.trim().strip_prefix("(\"")?.split('"').next())
        .map(str::to_string)
        .collect()
}

/// The text between `<!-- section: NAME -->` and its end marker, and where it starts.
fn section<'a>(text: &'a str, name: &str) -> Option<(usize, &'a str)> {
    let open = format!("<!-- section: {name} -->");
    let close = format!("<!-- end section: {name} -->");
    let at = text.find(&open)?;
    let len = text[at..].find(&close)?;
    (text.matches(&open).count() == 1).then_some((at, &text[at + open.len()..at + len]))
}

/// The problems of `text` as a generated BENCHMARKS.md (empty when it is one).
fn structure_problems(text: &str, sections: &[String]) -> Vec<String> {
    let mut problems = Vec::new();
    match section(text, "header") {
        None => problems.push("no header section".to_string()),
        Some((_, h)) => {
            for key in [
                "| Machine |",
                "| Rust |",
                "| Commit |",
                "| Date |",
                "| Mode |",
            ] {
                if !h.contains(key) {
                    problems.push(format!("the header has no row {key}"));
                }
            }
        }
    }
    let mut last = 0;
    for name in sections {
        let Some((at, body)) = section(text, name) else {
            problems.push(format!(
                "section {name}: markers missing, unclosed or repeated"
            ));
            continue;
        };
        if at < last {
            problems.push(format!("section {name}: out of order"));
        }
        last = at;
        let lines: Vec<&str> = body.lines().collect();
        for (i, pair) in lines.windows(2).enumerate() {
            let (head, rule) = (pair[0], pair[1]);
            if !(head.starts_with('|') && rule.starts_with("|---")) {
                continue;
            }
            let beside = head.to_lowercase().contains("target")
                || lines[i..].iter().any(|l| l.starts_with("Target"));
            if !beside {
                problems.push(format!(
                    "section {name}: the table `{head}` has no target column or line"
                ));
            }
        }
    }
    problems.extend(log_wording(text));
    problems
}

/// Lines that read as a log: the before-stop hook's patterns (`this session`, `previous
/// session`, `first/second/third session`, `clean clone of` a hash, a commit hash of 7–12
/// hex digits in backticks).
fn log_wording(text: &str) -> Vec<String> {
    let hexes = |s: &str| s.len() >= 7 && s.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'));
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let low = line.to_lowercase();
        let session = ["this", "previous", "first", "second", "third"]
            .iter()
            .any(|w| low.contains(&format!("{w} session")));
        let clone = low
            .split("clean clone of ")
            .skip(1)
            .any(|rest| hexes(&rest[..rest.len().min(7)]));
        let hash = line
            .split('`')
            .skip(1)
            .step_by(2)
            .any(|s| hexes(s) && s.len() <= 12);
        if session || clone || hash {
            out.push(format!("line {}: reads as a log: {line}", i + 1));
        }
    }
    out
}

#[test]
fn benchmarks_md_has_the_generated_structure() {
    let sections = generated_sections();
    assert!(sections.len() >= 10, "SECTIONS read as {sections:?}");
    let text = std::fs::read_to_string(root().join("BENCHMARKS.md")).unwrap();
    let problems = structure_problems(&text, &sections);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_structure_check_finds_what_it_looks_for() {
    let sections = vec!["a".to_string(), "b".to_string()];
    let good = "<!-- section: header -->\n| Machine | x |\n| Rust | r |\n| Commit | c |\n\
                | Date | d |\n| Mode | full |\n<!-- end section: header -->\n\
                <!-- section: a -->\n| x | target |\n|---|---|\n| 1 | yes |\n<!-- end section: a -->\n\
                <!-- section: b -->\n| x |\n|---|\n| 1 |\n\nTargets: 1 < 2.\n<!-- end section: b -->\n";
    assert_eq!(structure_problems(good, &sections), Vec::<String>::new());
    for (bad, what) in [
        (good.replace("\nTargets: 1 < 2.", ""), "no target"),
        (
            good.replace("<!-- end section: b -->", ""),
            "markers missing",
        ),
        (good.replace("| Commit | c |", ""), "no row | Commit |"),
        (
            good.replace("| 1 | yes |", "| measured in this session |"),
            "reads as a log",
        ),
        (
            good.replace("| 1 | yes |", "| 3 ms at `a1b2c3d` |"),
            "reads as a log",
        ),
    ] {
        let p = structure_problems(&bad, &sections);
        assert!(p.iter().any(|p| p.contains(what)), "{what}: {p:?}");
    }
}
