//! The README's "Using the engine" snippet is the body of `engine/examples/design.rs`
//! (which is compiled, run as a doctest of `stmpc_engine::design`, and built by `cargo test`).

fn readme_snippet(readme: &str) -> Option<Vec<String>> {
    let start = readme.find("## Using the engine")?;
    let code = &readme[start..];
    let open = code.find("```rust\n")? + "```rust\n".len();
    let close = code[open..].find("```")? + open;
    Some(
        code[open..close]
            .lines()
            .filter(|l| !l.starts_with("use ") && !l.trim().is_empty())
            .map(|l| l.trim_end().to_string())
            .collect(),
    )
}

fn example_body(example: &str) -> Option<Vec<String>> {
    let begin = example.find("// README: begin\n")? + "// README: begin\n".len();
    let end = example.find("    // README: end")?;
    Some(
        example[begin..end]
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.strip_prefix("    ").unwrap_or(l).trim_end().to_string())
            .collect(),
    )
}

#[test]
fn readme_engine_example_is_the_compiled_example() {
    let readme = include_str!("../../../README.md");
    let example = include_str!("../../examples/design.rs");
    let snippet = readme_snippet(readme).expect("README has a «Using the engine» rust block");
    let body = example_body(example).expect("the example has README markers");
    assert_eq!(
        snippet, body,
        "README «Using the engine» and engine/examples/design.rs differ"
    );
    for line in readme[readme.find("## Using the engine").unwrap_or(0)..]
        .lines()
        .skip_while(|l| !l.starts_with("```rust"))
        .skip(1)
        .take_while(|l| !l.starts_with("```"))
        .filter(|l| l.starts_with("use "))
    {
        assert!(
            example.contains(line),
            "README import not in the example: {line}"
        );
    }
}
