//! The `stmpc` binary on good and bad scenario files.
#![allow(missing_docs, clippy::unwrap_used)]

use std::process::Command;
use stmpc_geometry::{Deadline, Tolerance};

fn stmpc(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_stmpc"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scenario_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

#[test]
fn grid_default_scenario_runs_and_writes_its_outputs() {
    let out = std::env::temp_dir().join(format!("stmpc-grid-{}", std::process::id()));
    let (ok, stdout, stderr) =
        stmpc(&["grid", "--quiet", "--json", "--out", out.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["n_sets"], 198);
    assert!(v["x0_index"].as_u64().is_some());
    assert!(v["t_s_stmpc"].as_f64().unwrap() <= v["t_s_bound"].as_f64().unwrap());
    assert!(out.join("grid_timeseries.csv").exists() && out.join("grid_summary.json").exists());
}

#[test]
fn seed_literal_bounds_are_refused_in_words() {
    let f = scenario_dir().join("grid_seed_literal.toml");
    let (ok, _, stderr) = stmpc(&["grid", "--quiet", "--scenario", f.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        stderr.contains("no robust control invariant set exists"),
        "{stderr}"
    );
    assert!(
        stderr.contains("0.600000")
            && stderr.contains("0.451710")
            && stderr.contains("at most 0.454110"),
        "{stderr}"
    );
}

#[test]
fn family_command_certifies_and_exports() {
    let out = std::env::temp_dir().join(format!("stmpc-fam-{}", std::process::id()));
    let f = scenario_dir().join("grid.toml");
    let (ok, stdout, stderr) = stmpc(&[
        "family",
        "--quiet",
        "--json",
        "--certify",
        "--scenario",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["certificate"]["certified"], true);
    let text = std::fs::read_to_string(out.join("family.json")).unwrap();
    let stored: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(stored["family"]["sets"][0]["A"].is_array());
    // the certificate is recorded in the file: the verifier's policy and method
    let recorded = &stored["certificate"];
    assert_eq!(recorded["certified"], true, "{recorded}");
    assert_eq!(recorded["method"], "fast");
    assert_eq!(recorded["eps"], 1e-9);
    assert_eq!(recorded["failures"], serde_json::json!([]));
    assert!(recorded["seconds"].as_f64().is_some_and(|s| s > 0.0));
}

#[test]
fn bad_scenarios_name_the_field() {
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let cases = [
        (
            "U = { lo = [-6.0], hi = [6.0] }",
            "U = { lo = [20.0], hi = [10.0] }",
            "system.U: lower bound 20 above upper bound 10",
        ),
        (
            "R = [[1.0]]",
            "R = [[1.0, 0.0]]",
            "lqr.R: expected 1×1, found 1×2",
        ),
        (
            "T_s = 0.2",
            "T_s = -0.2",
            "system.T_s: sampling time -0.2 must be positive",
        ),
        (
            "D = { lo = [-0.05, -0.06], hi = [0.05, 0.06] }",
            "D = { lo = [0.01, -0.06], hi = [0.05, 0.06] }",
            "system.D: the disturbance set must contain 0",
        ),
        (
            "alpha = 0.1",
            "alpha = 1.5",
            "terminal.alpha: 1.5 must lie in (0, 1)",
        ),
        (
            "x0 = [-50.0, 15.0]",
            "x0 = [-50.0]",
            "study.x0: expected 2 finite coordinates",
        ),
        (
            "max_sets = 219",
            "max_sets = 219\nbogus = 1",
            "unknown field `bogus`",
        ),
        (
            "max_sets = 219",
            "max_sets = 219\nvertex_budget = 100",
            "family.vertex_budget: 100 needs family.facet_budget",
        ),
        (
            "max_sets = 219",
            "max_sets = 219\nfacet_budget = 40\nvertex_budget = 2",
            "family.vertex_budget: 2 is below n + 1 = 3",
        ),
    ];
    for (from, to, expect) in cases {
        assert!(base.contains(from), "{from}");
        let path = std::env::temp_dir().join(format!(
            "stmpc-bad-{}-{}.toml",
            std::process::id(),
            expect.len()
        ));
        std::fs::write(&path, base.replace(from, to)).unwrap();
        let (ok, _, stderr) = stmpc(&["family", "--quiet", "--system", path.to_str().unwrap()]);
        assert!(
            !ok && stderr.contains(expect),
            "expected «{expect}», got «{stderr}»"
        );
    }
}

/// The arguments that replay fixture `name` of the catalogue (its prefix names the
/// command, see the header of `EXPECTED.tsv`).
fn catalogue_args(dir: &std::path::Path, name: &str) -> Vec<String> {
    let tmp = |d: &str| std::env::temp_dir().join(d).to_string_lossy().into_owned();
    let toml = dir
        .join(format!("{name}.toml"))
        .to_string_lossy()
        .into_owned();
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    if name == "x0_outside_doa" || name.starts_with("grid_") {
        v(&[
            "grid",
            "--quiet",
            "--json",
            "--scenario",
            &toml,
            "--out",
            &tmp("stmpc-bad-grid"),
        ])
    } else if name.starts_with("netdata_") {
        let json = dir
            .join(format!("{name}.json"))
            .to_string_lossy()
            .into_owned();
        v(&[
            "grid",
            "--network",
            "ieee39",
            "--quiet",
            "--data",
            &json,
            "--out",
            &tmp("stmpc-bad-netdata"),
        ])
    } else if name.starts_with("ieee39_") {
        v(&[
            "grid",
            "--network",
            "ieee39",
            "--quiet",
            "--scenario",
            &toml,
            "--out",
            &tmp("stmpc-bad-ieee39"),
        ])
    } else if name.starts_with("fleet_") {
        v(&[
            "fleet",
            "--quiet",
            "--scenario",
            &toml,
            "--out",
            &tmp("stmpc-bad-fleet"),
        ])
    } else {
        v(&[
            "family",
            "--quiet",
            "--system",
            &toml,
            "--out",
            &tmp("stmpc-bad"),
        ])
    }
}

/// The catalogue `apps/tests/fixtures/bad/`: every malformed scenario or network data file
/// gives its exact error, nothing panics, every file in the directory is replayed, and
/// docs/cli.md states the catalogue's size.
#[test]
fn bad_input_catalogue_gives_the_exact_errors() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bad");
    let table = std::fs::read_to_string(dir.join("EXPECTED.tsv")).unwrap();
    let mut names = Vec::new();
    for line in table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let (name, expect) = line.split_once('\t').unwrap();
        let args = catalogue_args(&dir, name);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, _, stderr) = stmpc(&args);
        assert!(!stderr.contains("panicked"), "{name} panicked: {stderr}");
        assert!(
            !ok && stderr.contains(expect),
            "{name}: expected «{expect}», got «{stderr}»"
        );
        assert!(
            !stderr.chars().any(|c| c.is_control() && c != '\n'),
            "{name}: raw control characters on the terminal: {stderr:?}"
        );
        names.push(name.to_string());
    }
    // every fixture file is in the table, and the count of docs/cli.md is true
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter_map(|f| {
            f.strip_suffix(".toml")
                .or_else(|| f.strip_suffix(".json"))
                .map(str::to_string)
        })
        .collect();
    files.sort();
    names.sort();
    assert_eq!(
        files, names,
        "fixtures without an EXPECTED.tsv line, or the reverse"
    );
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/cli.md"),
    )
    .unwrap();
    let claim = format!("holds {} malformed files", names.len());
    assert!(doc.contains(&claim), "docs/cli.md should say «{claim}»");
}

/// The thesis's fleet: every vehicle progresses (waypoint refinement breaks the initial
/// wait-for cycle), nobody collides, the outputs are written.
#[test]
fn fleet_seed_study_runs_without_collision() {
    let out = std::env::temp_dir().join(format!("stmpc-fleet-{}", std::process::id()));
    let (ok, stdout, stderr) = stmpc(&[
        "fleet",
        "--quiet",
        "--json",
        "--steps",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(v["min_distance"]["value"].as_f64().unwrap() > 0.0);
    assert!(v["weight_fit"]["gain_error"].as_f64().unwrap() < 1e-4);
    for veh in v["vehicles"].as_array().unwrap() {
        assert!(veh["waypoints_reached"].as_u64().unwrap() > 5, "{veh}");
        assert!(veh["switches"].as_u64() >= veh["waypoints_reached"].as_u64());
    }
    for f in [
        "fleet_timeseries.csv",
        "fleet_summary.json",
        "fleet_trajectories.svg",
        "fleet_index.svg",
        "fleet_conflict.svg",
        "fleet_scenario.toml",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // the written scenario reproduces the run
    let again = out.join("again");
    let (ok, stdout2, stderr) = stmpc(&[
        "fleet",
        "--quiet",
        "--json",
        "--scenario",
        out.join("fleet_scenario.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let w: serde_json::Value = serde_json::from_str(&stdout2).unwrap();
    assert_eq!(v["vehicles"], w["vehicles"]);
}

/// `--rng-seed` seeds the random fleet, and the old `--seed` is read as the same flag: the
/// written scenarios agree and carry the key `rng_seed`.
#[test]
fn random_fleet_rng_seed_flag_and_its_old_name_agree() {
    let base = std::env::temp_dir().join(format!("stmpc-rng-seed-{}", std::process::id()));
    let mut written = Vec::new();
    for flag in ["--rng-seed", "--seed"] {
        let out = base.join(flag.trim_start_matches('-'));
        let (ok, _, stderr) = stmpc(&[
            "fleet",
            "--quiet",
            "--json",
            "--random",
            "4",
            "--classes",
            "2",
            flag,
            "3",
            "--steps",
            "5",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{flag}: {stderr}");
        written.push(std::fs::read_to_string(out.join("fleet_scenario.toml")).unwrap());
    }
    assert_eq!(written[0], written[1]);
    assert!(written[0].contains("\nrng_seed = 3\n"), "{}", written[0]);
}

/// `stmpc scale` writes its CSV and SVG (small runs; the full studies are in
/// BENCHMARKS.md).
#[test]
fn scale_studies_write_csv_and_svg() {
    let out = std::env::temp_dir().join(format!("stmpc-scale-{}", std::process::id()));
    let dir = out.to_str().unwrap();
    let (ok, stdout, stderr) = stmpc(&["scale", "families", "--json", "--reps", "1", "--out", dir]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let fam = v["families"].as_array().unwrap();
    // the thesis's X: the family converges at N = 198 before 219
    assert_eq!(fam.last().unwrap()["n"], 198);
    let (ok, stdout, stderr) =
        stmpc(&["scale", "online", "--json", "--steps", "2000", "--out", dir]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for p in v["online"].as_array().unwrap() {
        let q = &p["micros"];
        assert!(q["p50"].as_f64().unwrap() <= q["p99"].as_f64().unwrap());
    }
    for f in [
        "families.csv",
        "families_per_set.csv",
        "families.svg",
        "online_histogram.csv",
        "online.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let (ok, _, stderr) = stmpc(&["scale", "families", "--x-scale", "0.5", "--out", dir]);
    assert!(!ok && stderr.contains("--x-scale must be ≥ 1"), "{stderr}");
}

/// `scale dimension --budget-s`: a budget no Duration holds runs as without a limit, one
/// that is not a positive number is refused by name; neither panics.
#[test]
fn a_scale_budget_beyond_the_clock_runs_and_a_bad_one_is_refused() {
    let out = std::env::temp_dir().join(format!("stmpc-scale-budget-{}", std::process::id()));
    let dir = out.to_str().unwrap();
    let run = |budget: &str| {
        stmpc(&[
            "--quiet",
            "scale",
            "dimension",
            &format!("--budget-s={budget}"),
            "--system",
            "chain3",
            "--steps",
            "2",
            "--no-lifted",
            "--out",
            dir,
        ])
    };
    for budget in ["1e308", "9.3e18"] {
        let (ok, _, stderr) = run(budget);
        assert!(ok && !stderr.contains("panicked"), "{budget}: {stderr}");
    }
    for budget in ["0", "-1", "nan", "inf"] {
        let (ok, _, stderr) = run(budget);
        assert!(
            !ok && stderr.contains("--budget-s must be > 0"),
            "{budget}: {stderr}"
        );
    }
    std::fs::remove_dir_all(&out).ok();
}

/// The 10-generator study: the reduced network reproduces the power flow, the
/// equilibrium holds, and ST-MPC brings every unit into Ξ in the impulse cases.
#[test]
fn ieee39_study_runs() {
    let out = std::env::temp_dir().join(format!("stmpc-ieee39-{}", std::process::id()));
    let (ok, stdout, stderr) = stmpc(&[
        "grid",
        "--network",
        "ieee39",
        "--quiet",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(v["power_flow_mismatch"].as_f64().unwrap() < 1e-5);
    assert!(v["equilibrium_residual"].as_f64().unwrap() < 1e-6);
    assert_eq!(v["generators"].as_array().unwrap().len(), 10);
    assert_eq!(v["generators"][9]["bus"], 39);
    let e39 = v["generators"][9]["omega_decay"].as_f64().unwrap();
    assert!((e39 - 0.997).abs() < 1e-9, "{e39}");
    for case in v["cases"].as_array().unwrap() {
        let (name, gens) = (
            &case["controllers"][0]["controller"],
            case["controllers"][0]["generators"].as_array().unwrap(),
        );
        assert_eq!(name, "ST-MPC");
        assert!(gens.iter().all(|g| g["t_s"].as_f64().is_some()), "{case}");
    }
    assert!(out.join("ieee39_fault_bus16_omega.svg").exists());
}

/// Starts `stmpc family` on the long fixture into `out` and kills it once more than
/// `sets` sets are checkpointed (or after 60 s); returns the checkpoint's path.
fn kill_long_family_run(out: &std::path::Path, sets: usize) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let mut child = Command::new(env!("CARGO_BIN_EXE_stmpc"))
        .args(["family", "--quiet", "--system"])
        .arg(dir.join("long_family.toml"))
        .arg("--out")
        .arg(out)
        .spawn()
        .unwrap();
    let partial = out.join("family.partial.jsonl");
    let start = std::time::Instant::now();
    while start.elapsed().as_secs() < 60 {
        // Count complete lines only: the last line may be half written when we look.
        let complete = std::fs::read(&partial)
            .map(|bytes| bytes.iter().filter(|&&b| b == b'\n').count())
            .unwrap_or(0);
        if complete > sets {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    partial
}

/// `kill -9` in the middle of a long family: every completed set is on disk in
/// `family.partial.jsonl`, parses, and nests; no half-written `family.json` exists.
#[test]
fn a_killed_family_run_leaves_every_completed_set_on_disk() {
    let out = std::env::temp_dir().join(format!("stmpc-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let partial = kill_long_family_run(&out, 60);
    assert!(
        !out.join("family.json").exists(),
        "a complete family was not expected"
    );
    let text = std::fs::read_to_string(&partial).unwrap();
    let mut lines = text.lines();
    let header: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    let mut prev: stmpc_geometry::HPolytope = serde_json::from_value(header["T0"].clone()).unwrap();
    let mut n = 0;
    for line in lines {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
            break; // a torn last line
        };
        n += 1;
        assert_eq!(v["index"], n);
        let set: stmpc_geometry::HPolytope = serde_json::from_value(v["set"].clone()).unwrap();
        let m = stmpc_geometry::ops::containment::containment_margin(&prev, &set, &Deadline::NONE)
            .unwrap();
        assert!(m <= 1e-6 * (1.0 + set.scale()), "T^{} ⊄ T^{n}: {m}", n - 1);
        prev = set;
    }
    assert!(n >= 60, "{n} sets on disk");
}

/// Writes the grid scenario with `max_sets = n` to a fresh temporary directory and runs
/// `stmpc family` on it there: `(out dir, scenario file, success, stderr)`.
fn small_grid_family(
    tag: &str,
    n: usize,
) -> (std::path::PathBuf, std::path::PathBuf, bool, String) {
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let out = std::env::temp_dir().join(format!("stmpc-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let small = out.join("small.toml");
    std::fs::write(
        &small,
        base.replace("max_sets = 219", &format!("max_sets = {n}")),
    )
    .unwrap();
    let (ok, _, stderr) = stmpc(&[
        "family",
        "--quiet",
        "--system",
        small.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    (out, small, ok, stderr)
}

/// Without a terminal (as here) `stmpc family` reports a line per set on stderr, and
/// `--quiet` silences it; the closing line gives the status in words.
#[test]
fn family_without_a_terminal_prints_a_line_per_set() {
    let (out, small, ok, stderr) = small_grid_family("lines", 5);
    assert!(ok, "{stderr}");
    assert!(!stderr.contains("T^1:"), "--quiet: {stderr}");
    let (ok, stdout, stderr) = stmpc(&[
        "family",
        "--system",
        small.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("T^")).collect();
    assert_eq!(lines.len(), 5, "{stderr}");
    for (l, line) in lines.iter().enumerate() {
        assert!(
            line.starts_with(&format!("T^{}: ", l + 1))
                && line.contains(" facets (")
                && line.ends_with(" s)"),
            "{line}"
        );
    }
    assert!(stdout.contains("N = 5 (reached N)"), "{stdout}");
    std::fs::remove_dir_all(&out).ok();
}

/// Every input file is capped by the bytes read, not by the size the file system
/// reports: `/dev/zero` (size 0) is refused at the cap, naming the path, instead of
/// filling memory.
#[cfg(unix)]
#[test]
fn endless_input_files_are_refused_at_the_cap() {
    let z = "/dev/zero";
    let out = std::env::temp_dir().join(format!("stmpc-zero-{}", std::process::id()));
    let o = out.to_str().unwrap();
    for args in [
        vec!["certify", z],
        vec!["family", "--quiet", "--scenario", z, "--out", o],
        vec![
            "family",
            "--quiet",
            "--format",
            "npz",
            "--scenario",
            z,
            "--out",
            o,
        ],
        vec!["grid", "--quiet", "--scenario", z, "--out", o],
        vec!["fleet", "--quiet", "--scenario", z, "--out", o],
        vec![
            "grid",
            "--quiet",
            "--network",
            "ieee39",
            "--data",
            z,
            "--out",
            o,
        ],
        vec![
            "grid",
            "--quiet",
            "--network",
            "ieee39",
            "--scenario",
            z,
            "--out",
            o,
        ],
    ] {
        let mut args = args;
        args.extend(["--limit", "max_memory_mb=8"]);
        let (ok, _, stderr) = stmpc(&args);
        assert!(
            !ok && stderr.contains("/dev/zero: more than ") && stderr.contains("reading stopped"),
            "{args:?}: {stderr}"
        );
    }
    // certify --scenario reads its scenario under the same cap
    let (small, _, ok, stderr) = small_grid_family("zero-cert", 3);
    assert!(ok, "{stderr}");
    let fam = small.join("family.json");
    let (ok, _, stderr) = stmpc(&[
        "certify",
        fam.to_str().unwrap(),
        "--scenario",
        z,
        "--limit",
        "max_memory_mb=64",
    ]);
    assert!(!ok && stderr.contains("/dev/zero: more than "), "{stderr}");
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_dir_all(&small).ok();
}

/// `stmpc certify` reads the compact format by content (the zip magic) or by the `.npz`
/// extension, says what it expected of a file that is neither, and prints the status in
/// words, as `stmpc family --format npz` does.
#[test]
fn certify_reads_npz_and_prints_the_status_in_words() {
    let (out, small, ok, stderr) = small_grid_family("npz-cert", 5);
    assert!(ok, "{stderr}");
    let (ok, stdout, stderr) = stmpc(&[
        "family",
        "--quiet",
        "--format",
        "npz",
        "--system",
        small.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        ok && stdout.contains("N = 5 (reached N)"),
        "{stdout}{stderr}"
    );
    let npz = out.join("family.npz");
    let renamed = out.join("family.bin");
    std::fs::copy(&npz, &renamed).unwrap();
    for f in [&npz, &renamed] {
        let (ok, stdout, stderr) = stmpc(&["certify", "--quiet", f.to_str().unwrap()]);
        assert!(ok, "{stderr}");
        assert!(
            stdout.contains("N = 5 (reached N)") && stdout.contains("certified: true"),
            "{stdout}"
        );
    }
    let (ok, stdout, _) = stmpc(&[
        "certify",
        "--quiet",
        out.join("family.json").to_str().unwrap(),
    ]);
    assert!(ok && stdout.contains("N = 5 (reached N)"), "{stdout}");
    // neither format: said in words
    let junk = out.join("junk.bin");
    std::fs::write(&junk, [0xff, 0xfe, 0x00, 0x9f]).unwrap();
    let (ok, _, stderr) = stmpc(&["certify", junk.to_str().unwrap()]);
    assert!(
        !ok && stderr.contains("junk.bin: not a family file: expected the JSON of `stmpc family`")
            && stderr.contains("or a .npz archive"),
        "{stderr}"
    );
    // named .npz but not an archive: the npz reader's error
    let fake = out.join("fake.npz");
    std::fs::write(&fake, "{}").unwrap();
    let (ok, _, stderr) = stmpc(&["certify", fake.to_str().unwrap()]);
    assert!(
        !ok && stderr.contains("fake.npz: family file: npz: archive"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&out).ok();
}

/// `stmpc certify` re-verifies a stored family and sweeps the tolerance; a family
/// stopped early (facet cap) is still written, with its status.
#[test]
fn certify_command_and_early_stops() {
    let (out, _, ok, stderr) = small_grid_family("cert", 15);
    assert!(ok, "{stderr}");
    assert!(!out.join("family.partial.jsonl").exists());
    let file = out.join("family.json");
    let (ok, stdout, stderr) = stmpc(&["certify", "--json", "--sweep", file.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["certificate"]["certified"], true);
    assert_eq!(v["sweep"].as_array().unwrap().len(), 9);
    assert!(v["smallest_certified_factor"].as_f64().unwrap() <= 1.0);
    // a corrupted file is a clear error, not a panic
    let bad = out.join("bad.json");
    std::fs::write(&bad, "{\"family\": 3}").unwrap();
    let (ok, _, stderr) = stmpc(&["certify", bad.to_str().unwrap()]);
    assert!(
        !ok && stderr.contains("bad.json") && !stderr.contains("panicked"),
        "{stderr}"
    );
    // facet cap: stops early, the sets so far are saved with the status
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let capped = out.join("capped.toml");
    std::fs::write(
        &capped,
        base.replace("max_sets = 219", "max_sets = 219\nfacet_cap = 140"),
    )
    .unwrap();
    let dir2 = out.join("capped");
    let (ok, _, stderr) = stmpc(&[
        "family",
        "--quiet",
        "--system",
        capped.to_str().unwrap(),
        "--out",
        dir2.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir2.join("family.json")).unwrap()).unwrap();
    assert_eq!(stored["family"]["status"]["status"], "facet_cap");
}

/// Issue 11, defect 2 at the command line: tampered copies of a family written by
/// `stmpc family` fail `stmpc certify` with a non-zero exit and a message naming the
/// set and the check; the untampered file certifies; `--scenario` names a changed U.
#[test]
fn certify_rejects_tampered_files_naming_the_set_and_the_check() {
    let (out, small, ok, stderr) = small_grid_family("tamper", 12);
    assert!(ok, "{stderr}");
    let file = out.join("family.json");
    let (ok, stdout, stderr) = stmpc(&["certify", file.to_str().unwrap()]);
    assert!(ok, "{stdout}{stderr}");
    assert!(stdout.contains("σ_X = 200"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let write = |name: &str, v: &serde_json::Value| {
        let p = out.join(name);
        std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
        p
    };
    // u_eq = 0.5: not an equilibrium
    let mut t = v.clone();
    t["u_eq"] = serde_json::json!([0.5]);
    let p = write("u_eq.json", &t);
    let (ok, stdout, stderr) = stmpc(&["certify", p.to_str().unwrap()]);
    assert!(!ok, "{stdout}");
    assert!(
        stderr.contains("T^0") && stderr.contains("equilibrium"),
        "{stderr}"
    );
    assert!(
        stdout.contains("FAILED") && stdout.contains("u_eq"),
        "{stdout}"
    );
    // a far redundant row in T⁰ and T⁵ shifted by 10 along x₀
    let mut t = v.clone();
    t["family"]["sets"][0]["A"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!([1.0, 0.0]));
    t["family"]["sets"][0]["b"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!(1e15));
    let set5 = t["family"]["sets"][5].clone();
    let shifted: Vec<f64> = set5["A"]
        .as_array()
        .unwrap()
        .iter()
        .zip(set5["b"].as_array().unwrap())
        .map(|(a, b)| b.as_f64().unwrap() + 10.0 * a[0].as_f64().unwrap())
        .collect();
    t["family"]["sets"][5]["b"] = serde_json::json!(shifted);
    let p = write("shifted.json", &t);
    let (ok, stdout, stderr) = stmpc(&["certify", "--json", p.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        stderr.contains("T^5") && stderr.contains("nesting"),
        "{stderr}"
    );
    let r: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(r["certificate"]["tolerance"].as_f64().unwrap(), 2e-6);
    assert_eq!(r["certificate"]["first_failure"], 5);
    // a wider U: the hash names it, and so does the scenario comparison
    let mut t = v.clone();
    t["system"]["U"]["b"] = serde_json::json!([12.0, 12.0]);
    let p = write("wide_u.json", &t);
    let (ok, stdout, _) = stmpc(&[
        "certify",
        p.to_str().unwrap(),
        "--scenario",
        small.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(stdout.contains("system.U"), "{stdout}");
    assert!(
        stdout.contains("scenario: the stored U differs"),
        "{stdout}"
    );
    // the untampered file agrees with its scenario
    let (ok, stdout, stderr) = stmpc(&[
        "certify",
        file.to_str().unwrap(),
        "--scenario",
        small.to_str().unwrap(),
    ]);
    assert!(ok, "{stdout}{stderr}");
}

/// A family file cannot loosen its own certificate: `stmpc certify` uses its own policy
/// (`--eps`, default 1e-9), reports the file's beside it, and a truncated family fails
/// against its stored settings.
#[test]
fn certify_uses_its_own_tolerance_and_the_stored_settings() {
    use stmpc_engine::stored::StoredController;
    let (out, _, ok, stderr) = small_grid_family("loosen", 12);
    assert!(ok, "{stderr}");
    let file = out.join("family.json");
    let s = StoredController::from_json_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    // eps = 1e-3 in the file (and in its settings, resealed) and T⁶'s first facet out by 0.5
    let loose = Tolerance::DEFAULT.scaled(1e6);
    let mut t = s.clone();
    t.family.numerics.tol = loose;
    let mut settings = t.design_settings.clone().unwrap();
    settings.family.numerics.tol = loose;
    let mut t = t.with_design_settings(settings);
    let mut b = t.family.sets[6].b().to_vec();
    b[0] += 0.5;
    t.family.sets[6] =
        stmpc_geometry::HPolytope::from_halfspaces(&t.family.sets[6].rows(), &b).unwrap();
    let p = out.join("loose.json");
    std::fs::write(&p, t.to_json_string().unwrap()).unwrap();
    let (ok, stdout, stderr) = stmpc(&["certify", p.to_str().unwrap()]);
    assert!(!ok, "{stdout}");
    assert!(stderr.contains("T^6") || stderr.contains("T^7"), "{stderr}");
    assert!(
        stdout.contains("verifier's eps = 1.0e-9")
            && stdout.contains("records eps = 1.0e-3 (differs"),
        "{stdout}"
    );
    // the caller may choose a loose policy on purpose
    let (ok, stdout, stderr) = stmpc(&["certify", "--eps", "1e-3", p.to_str().unwrap()]);
    assert!(ok, "{stdout}{stderr}");
    for bad in ["0", "-1e-9", "NaN", "inf", "1e308x"] {
        let arg = format!("--eps={bad}");
        let (ok, _, stderr) = stmpc(&["certify", &arg, file.to_str().unwrap()]);
        assert!(!ok && stderr.contains("eps"), "--eps {bad}: {stderr}");
    }
    // T⁰ … T⁵ of a family that reached N = 12
    let mut cut = s.clone();
    cut.family.sets.truncate(6);
    cut.family.targets.truncate(5);
    cut.family.seconds.truncate(6);
    let p = out.join("cut.json");
    std::fs::write(&p, cut.to_json_string().unwrap()).unwrap();
    let (ok, stdout, stderr) = stmpc(&["certify", p.to_str().unwrap()]);
    assert!(!ok, "{stdout}");
    assert!(stderr.contains("truncated"), "{stderr}");
    assert!(
        stdout.contains("N = 5 of the requested max_sets = 12"),
        "{stdout}"
    );
}

/// `--method fast` (the default) and `--method lp` (the reference) give the same
/// verdicts and report which path ran; other values are refused naming the method, and
/// a 10⁵-character value (a 10⁶-character argument exceeds the kernel's limit for one
/// argument) is not echoed back whole.
#[test]
fn certify_methods_give_the_same_verdicts() {
    let (out, _, ok, stderr) = small_grid_family("methods", 12);
    assert!(ok, "{stderr}");
    let file = out.join("family.json");
    let f = file.to_str().unwrap();
    let json = |args: &[&str]| {
        let (ok, stdout, stderr) = stmpc(args);
        let v: serde_json::Value =
            serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}{stderr}"));
        (ok, v["certificate"].clone())
    };
    let (ok_fast, fast) = json(&["--json", "certify", f]);
    let (ok_lp, lp) = json(&["--json", "certify", "--method", "lp", f]);
    assert!(ok_fast && ok_lp);
    assert_eq!(
        (fast["method"].as_str(), lp["method"].as_str()),
        (Some("fast"), Some("lp"))
    );
    assert_eq!(fast["vertices_checked"], lp["vertices_checked"]);
    let tol = fast["tolerance"].as_f64().unwrap();
    for key in [
        "pre_margin",
        "nesting_margin",
        "robust_margin",
        "state_margin",
    ] {
        let (a, b) = (fast[key].as_f64().unwrap(), lp[key].as_f64().unwrap());
        assert!((a - b).abs() <= tol, "{key}: {a} vs {b}");
    }
    let (ok, stdout, _) = stmpc(&["certify", f]);
    assert!(
        ok && stdout.contains("checks by the fast path in"),
        "{stdout}"
    );
    let long = "x".repeat(100_000);
    for bad in ["exact-ish", "", "FAST", long.as_str()] {
        let arg = format!("--method={bad}");
        let (ok, _, stderr) = stmpc(&["certify", &arg, f]);
        assert!(
            !ok && stderr.contains("method"),
            "--method {}: {stderr}",
            bad.len()
        );
        assert!(stderr.len() < 2_000, "{} bytes of error", stderr.len());
    }
}

/// An X that does not hold the equilibrium is refused before anything is computed or
/// saved, naming X and the margin.
#[test]
fn x_without_the_equilibrium_is_refused_up_front() {
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let out = std::env::temp_dir().join(format!("stmpc-xoff-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let f = out.join("xoff.toml");
    std::fs::write(
        &f,
        base.replace(
            "X = { lo = [-200.0, -60.0], hi = [200.0, 60.0] }",
            "X = { lo = [10.0, -60.0], hi = [200.0, 60.0] }",
        ),
    )
    .unwrap();
    let dir = out.join("fam");
    let (ok, _, stderr) = stmpc(&[
        "family",
        "--quiet",
        "--system",
        f.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("x_eq ∈ X") && stderr.contains("fails for X by 1e1"),
        "{stderr}"
    );
    assert!(!dir.join("family.json").exists() && !dir.join("family.rejected.json").exists());
}

/// A run killed in a directory that holds an earlier `family.json` leaves it renamed to
/// `family.json.prev`, never next to the new partial file under its old name.
#[test]
fn a_killed_run_moves_the_earlier_family_aside() {
    let out = std::env::temp_dir().join(format!("stmpc-prev-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("family.json"), "{\"earlier\": true}").unwrap();
    let partial = kill_long_family_run(&out, 5);
    assert!(partial.exists());
    assert!(
        !out.join("family.json").exists(),
        "the earlier family.json is still in place"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("family.json.prev")).unwrap(),
        "{\"earlier\": true}"
    );
}

/// Issue 11: `grid --network ieee39 --data` with 100,039 buses ended in an allocation
/// panic in faer (a 160 GB matrix). Now the bus count is capped and, when the cap is
/// raised, the dense model's memory is estimated and refused before anything is
/// allocated (this test parses a 28 MB file; nothing large is allocated).
#[test]
fn a_network_of_100039_buses_is_refused_before_allocation() {
    let case = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/ieee39.json"),
    )
    .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&case).unwrap();
    for k in 0..100_000usize {
        let id = 1000 + k;
        v["bus"].as_array_mut().unwrap().push(serde_json::json!({
            "id": id, "Pd": 0.0, "Qd": 0.0, "Gs": 0.0, "Bs": 0.0, "Vm": 1.0, "Va": 0.0
        }));
        v["branch"].as_array_mut().unwrap().push(serde_json::json!({
            "from": if k == 0 { 1 } else { id - 1 }, "to": id, "r": 0.001, "x": 0.01,
            "b": 0.0, "ratio": 0.0, "shift": 0.0, "status": 1
        }));
    }
    let dir = std::env::temp_dir().join(format!("stmpc-big-net-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let data = dir.join("big.json");
    std::fs::write(&data, v.to_string()).unwrap();
    let out = dir.join("out");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "grid",
            "--network",
            "ieee39",
            "--quiet",
            "--data",
            data.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        stmpc(&args)
    };
    let (ok, _, stderr) = run(&[]);
    assert!(!ok && !stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("network data: bus: 100039 buses above limits.max_buses = 2000"),
        "{stderr}"
    );
    let (ok, _, stderr) = run(&["--limit", "max_buses=200000"]);
    assert!(!ok && !stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains(
            "network data: bus: 100039 buses (dense admittance matrices and their LU factors) \
             needs ~447.4 GB"
        ) && stderr.contains("above the budget of ~2.0 GB"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing is written for a refused run");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every file and directory error names its path ("File exists (os error 17)" alone
/// does not say which).
#[test]
fn os_errors_name_the_path() {
    let dir = std::env::temp_dir().join(format!("stmpc-os-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("sub");
    let (f, u) = (file.to_str().unwrap(), under.to_str().unwrap());
    let grid = scenario_dir().join("grid.toml");
    for args in [
        vec!["grid", "--quiet", "--out", u],
        vec!["fleet", "--quiet", "--steps", "2", "--out", f],
        vec![
            "family",
            "--quiet",
            "--system",
            grid.to_str().unwrap(),
            "--out",
            f,
        ],
        vec!["scale", "online", "--steps", "10", "--out", u],
        vec!["grid", "--quiet", "--scenario", dir.to_str().unwrap()],
        vec!["fleet", "--quiet", "--scenario", u],
        vec!["grid", "--network", "ieee39", "--quiet", "--data", u],
        vec!["certify", u],
    ] {
        let (ok, _, stderr) = stmpc(&args);
        let named = [f, u, dir.to_str().unwrap()]
            .iter()
            .any(|p| stderr.contains(&format!("{p}:")));
        assert!(
            !ok && named && stderr.contains("os error"),
            "{args:?}: {stderr}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Names with control characters (an escape sequence that clears the screen, a carriage
/// return, a bell) reach the terminal escaped; the JSON output keeps them exactly
/// (serde escapes them), and nothing raw is printed.
#[test]
fn control_characters_in_names_are_escaped_on_the_terminal() {
    let raw_name = "evil\u{1b}[2J\rname";
    let dir = std::env::temp_dir().join(format!("stmpc-names-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fleet = std::fs::read_to_string(scenario_dir().join("fleet.toml"))
        .unwrap()
        .replacen(
            "name = \"fleet-seed (section 4.4)\"",
            "name = \"evil\\u001b[2J\\rname\"",
            1,
        )
        .replace("\"UV1\"", "\"UV1\\u0007\"");
    let f = dir.join("fleet.toml");
    std::fs::write(&f, fleet).unwrap();
    let out = dir.join("out");
    let raw = |s: &str| s.chars().any(|c| c.is_control() && c != '\n');
    let args = |json: bool| {
        let mut a = vec![
            "fleet",
            "--quiet",
            "--steps",
            "3",
            "--scenario",
            f.to_str().unwrap(),
        ];
        a.extend(["--out", out.to_str().unwrap()]);
        if json {
            a.push("--json");
        }
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let text = args(false);
    let (ok, stdout, stderr) = stmpc(&text.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(ok, "{stderr}");
    assert!(!raw(&stdout) && !raw(&stderr), "{stdout:?}");
    assert!(
        stdout.contains("scenario evil\\u{1b}[2J\\rname") && stdout.contains("UV1\\u{7}"),
        "{stdout}"
    );
    let json = args(true);
    let (ok, stdout, _) = stmpc(&json.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(ok && !raw(&stdout));
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["scenario"], raw_name);
    // the single-system report and an error that carries a name
    let grid = std::fs::read_to_string(scenario_dir().join("grid.toml"))
        .unwrap()
        .replacen(
            "name = \"grid-generator (seed bounds × 0.1)\"",
            "name = \"g\\u001b]0;title\\u0007\"",
            1,
        )
        .replace(
            "steps = 800\nseed = 1",
            "steps = 800\nseed = 1\nruns = 2\nborder = 2",
        );
    let g = dir.join("grid.toml");
    std::fs::write(&g, &grid).unwrap();
    let (ok, stdout, stderr) = stmpc(&[
        "grid",
        "--quiet",
        "--scenario",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(
        !raw(&stdout) && stdout.contains("scenario g\\u{1b}]0;title\\u{7}"),
        "{stdout}"
    );
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        grid.replace("max_sets = 219", "max_sets = 219\n\"k\\u001b\" = 1"),
    )
    .unwrap();
    let (ok, _, stderr) = stmpc(&["family", "--quiet", "--system", bad.to_str().unwrap()]);
    assert!(
        !ok && !raw(&stderr) && stderr.contains("k\\u{1b}"),
        "{stderr:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `stmpc fleet | true`: the reader is gone before the first line is written; the
/// program ends quietly (no panic message) and successfully.
#[test]
fn a_closed_stdout_pipe_ends_the_program_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_stmpc"))
        .args(["fleet", "--quiet", "--steps", "50", "--out"])
        .arg(std::env::temp_dir().join(format!("stmpc-pipe-{}", std::process::id())))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // close the read end now: every write to stdout hits a closed pipe
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}

#[test]
fn grid_refuses_a_three_state_scenario_before_computing_or_writing() {
    let dir = std::env::temp_dir().join(format!("stmpc-grid3-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let three = base
        .replace(
            "A_c = [[0.0, 1.0], [0.0, -0.015022556399609]]",
            "A_c = [[0.0, 1.0, 0.0], [0.0, -0.015022556399609, 0.0], [0.0, 0.0, -1.0]]",
        )
        .replace(
            "B_c = [[0.0], [0.376991118430775]]",
            "B_c = [[0.0], [0.376991118430775], [0.1]]",
        )
        .replace(
            "lo = [-200.0, -60.0], hi = [200.0, 60.0]",
            "lo = [-200.0, -60.0, -1.0], hi = [200.0, 60.0, 1.0]",
        )
        .replace("states = [\"δ [deg]\", \"ω [rad/s]\"]", "")
        .replace(
            "lo = [-0.05, -0.06], hi = [0.05, 0.06]",
            "lo = [-0.05, -0.06, -0.01], hi = [0.05, 0.06, 0.01]",
        )
        .replace(
            "Q = [[1.0, 0.0], [0.0, 1.0]]",
            "Q = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
        )
        .replace(
            "lo = [-200.0, -0.8], hi = [200.0, 0.8]",
            "lo = [-200.0, -0.8, -1.0], hi = [200.0, 0.8, 1.0]",
        )
        .replace("x0 = [-50.0, 15.0]", "x0 = [-50.0, 15.0, 0.0]");
    let file = dir.join("three.toml");
    std::fs::write(&file, three).unwrap();
    let out = dir.join("out");
    let (ok, stdout, stderr) = stmpc(&[
        "grid",
        "--quiet",
        "--scenario",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok, "{stdout}");
    assert!(
        stderr.contains("system.A_c: the grid study needs 2 states (δ, ω), found 3"),
        "{stderr}"
    );
    // refused before anything was computed or written
    assert!(!out.exists());
}

#[test]
fn a_custom_grid_scenario_prints_no_thesis_columns_and_explains_34() {
    let dir = std::env::temp_dir().join(format!("stmpc-custom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let custom = base
        .replace(
            "name = \"grid-generator (seed bounds × 0.1)\"",
            "name = \"my generator\"",
        )
        .replace(
            "x0 = [-50.0, 15.0]",
            "x0 = [-40.0, 10.0]\nruns = 20\nborder = 2",
        );
    let file = dir.join("custom.toml");
    std::fs::write(&file, custom).unwrap();
    let out = dir.join("out");
    let (ok, stdout, stderr) = stmpc(&[
        "grid",
        "--quiet",
        "--scenario",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(
        !stdout.contains("(thesis:") && !stdout.contains("thesis ST-MPC"),
        "{stdout}"
    );
    assert!(stdout.contains("[34]: the competitor"), "{stdout}");
    let svg = std::fs::read_to_string(out.join("grid_response.svg")).unwrap();
    assert!(
        !svg.contains("Fig. 3.3"),
        "a custom scenario's figure names a seed figure"
    );
    // the thesis scenario keeps its comparison
    let out = dir.join("seed");
    let (ok, stdout, stderr) = stmpc(&["grid", "--quiet", "--out", out.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("thesis ST-MPC") && stdout.contains("(thesis: N = 219)"),
        "{stdout}"
    );
    let svg = std::fs::read_to_string(out.join("grid_response.svg")).unwrap();
    assert!(svg.contains("Fig. 3.3.1"));
}

#[test]
fn toml_errors_give_the_field_path_line_and_column() {
    let dir = std::env::temp_dir().join(format!("stmpc-tomlerr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let cases = [
        (
            base.replace("lo = [-200.0, -60.0]", "lo = -200.0"),
            "system.X.lo: invalid type: floating point `-200.0`, expected a sequence (line ",
        ),
        (
            base.replace(
                "name = \"grid-generator (seed bounds × 0.1)\"",
                "name = grid",
            ),
            "scenario: ",
        ),
        (
            base.replace("[cost]", "[cost]\nweight = 1.0"),
            "cost.weight: unknown field `weight`, expected `convergence` or `effort` (line ",
        ),
    ];
    for (k, (text, expected)) in cases.iter().enumerate() {
        let file = dir.join(format!("bad{k}.toml"));
        std::fs::write(&file, text).unwrap();
        let (ok, _, stderr) = stmpc(&["family", "--quiet", "--scenario", file.to_str().unwrap()]);
        assert!(!ok);
        assert!(stderr.contains(expected), "{expected}: {stderr}");
        assert!(
            stderr.contains("line ") && stderr.contains("column "),
            "{stderr}"
        );
    }
}

#[test]
fn a_random_fleet_that_mostly_waits_under_the_thesis_rule_moves_under_the_fair_rule() {
    // 50 random vehicles (rng seed 1) spend most of their 1,000 steps in wait-for cycles
    // under the thesis's rule; `--compare` runs the fair rule (the default) beside it
    let out = std::env::temp_dir().join(format!("stmpc-starve-{}", std::process::id()));
    let (ok, stdout, stderr) = stmpc(&[
        "fleet",
        "--quiet",
        "--json",
        "--random",
        "50",
        "--tm-rule",
        "seed",
        "--compare",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let w = &v["waiting"];
    assert_eq!(w["tm_rule"], "seed");
    let steps = v["steps"].as_f64().unwrap();
    let waiting = w["wait_cycle_steps"].as_f64().unwrap();
    assert!(waiting > 0.5 * steps, "{waiting} of {steps}");
    assert_eq!(w["mostly_in_wait_cycles"], true);
    assert!((w["wait_cycle_fraction"].as_f64().unwrap() - waiting / steps).abs() < 1e-12);
    assert!(!w["vehicles_waiting_over_50_steps"]
        .as_array()
        .unwrap()
        .is_empty());
    assert!(stderr.contains("warning: starvation:"), "{stderr}");
    // the comparison: this run's rule first, then the fair rule on the same fleet
    let c = v["comparison"].as_array().unwrap();
    assert_eq!(
        (&c[0]["tm_rule"], &c[1]["tm_rule"]),
        (&"seed".into(), &"fair".into())
    );
    assert_eq!(c[0], *w);
    let fair = &c[1];
    assert!(
        fair["longest_wait_steps"]["max"].as_u64().unwrap() <= 50,
        "{fair}"
    );
    assert_eq!(fair["mostly_in_wait_cycles"], false);
    assert_eq!(fair["bound_violations"], 0);
    let median = |x: &serde_json::Value| x["waypoints_per_step"]["median"].as_f64().unwrap();
    assert!(median(fair) >= median(&c[0]), "{fair}");
    for f in ["fleet_waiting.svg", "fleet_waiting.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    // the thesis's fleet under the default rule moves: no warning
    let out = std::env::temp_dir().join(format!("stmpc-nostarve-{}", std::process::id()));
    let (ok, stdout, stderr) =
        stmpc(&["fleet", "--quiet", "--json", "--out", out.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["waiting"]["tm_rule"], "fair");
    assert_eq!(v["waiting"]["mostly_in_wait_cycles"], false);
    assert!(v.get("comparison").is_none());
    assert!(!stderr.contains("starvation"), "{stderr}");
    // an unknown rule is refused with the two that exist
    let (ok, _, stderr) = stmpc(&["fleet", "--quiet", "--tm-rule", "fifo"]);
    assert!(!ok);
    assert!(
        stderr.contains("--tm-rule") && stderr.contains("\"seed\"") && stderr.contains("\"fair\""),
        "{stderr}"
    );
}

/// Every file under `dir`, by path relative to it, with its bytes.
fn files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect()
}

/// A fleet summary without its timings (the family's and the steps' wall times).
fn untimed(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("step_us").unwrap();
    for c in v["classes"].as_array_mut().unwrap() {
        c.as_object_mut().unwrap().remove("family_ms").unwrap();
    }
    v
}

/// `stmpc fleet --server URL` (a real server on an ephemeral loopback port, with a token)
/// gives the same study as the local run: the same summary but for the timings, and the
/// same files byte for byte; submitted again, every class comes from the cache.
#[test]
fn a_fleet_designed_by_the_server_runs_as_the_local_one() {
    let base = std::env::temp_dir().join(format!("stmpc-fleet-server-{}", std::process::id()));
    std::fs::create_dir_all(&base).unwrap();
    let token = base.join("token.txt");
    std::fs::write(&token, "a-test-token-of-32-characters-ok\n").unwrap();
    let mut cfg = stmpc_service::ServerConfig::new(base.join("s.db"));
    cfg.addr = "127.0.0.1:0".parse().unwrap();
    cfg.token = Some(stmpc_service::server::read_token_file(&token).unwrap());
    // stopped when dropped, also when an assertion fails
    let server = stmpc_service::start(
        cfg,
        Some(std::sync::Arc::new(stmpc_apps::serve::ScenarioTranslator)),
    )
    .unwrap();
    let url = server.url();
    let run = |out: &std::path::Path, remote: &[&str]| {
        let mut args = vec![
            "fleet",
            "--quiet",
            "--json",
            "--random",
            "6",
            "--classes",
            "2",
            "--steps",
            "40",
            "--out",
        ];
        args.push(out.to_str().unwrap());
        args.extend_from_slice(remote);
        let (ok, stdout, stderr) = stmpc(&args);
        assert!(ok, "{args:?}: {stderr}");
        serde_json::from_str::<serde_json::Value>(&stdout).unwrap()
    };
    let local = run(&base.join("local"), &[]);
    let t = token.to_str().unwrap();
    let remote_args = [
        "--server",
        url.as_str(),
        "--token-file",
        t,
        "--timeout",
        "120",
    ];
    let remote = run(&base.join("remote"), &remote_args);
    assert_eq!(untimed(remote.clone()), untimed(local.clone()));
    let (mut a, mut b) = (files(&base.join("local")), files(&base.join("remote")));
    for f in [&mut a, &mut b] {
        let summary = f.remove("fleet_summary.json").unwrap();
        assert_eq!(
            serde_json::from_slice::<serde_json::Value>(&summary).unwrap()["summary"]["steps"],
            40
        );
    }
    assert!(a.len() >= 3, "{:?}", a.keys());
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(bytes == &b[name], "{name} differs");
    }
    // warm: both classes from the cache; without the token: refused with the status
    let metrics = || {
        let c = stmpc_service::client::Client::new(
            &url,
            std::fs::read_to_string(&token)
                .ok()
                .map(|t| t.trim().to_string()),
        );
        String::from_utf8(c.get("/v1/metrics").unwrap().body).unwrap()
    };
    let misses = |m: &str| -> u64 {
        m.lines()
            .find_map(|l| l.strip_prefix("stmpc_cache_misses_total "))
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    let before = misses(&metrics());
    assert_eq!(before, 2, "the two classes were computed once each");
    let warm = run(&base.join("warm"), &remote_args);
    assert_eq!(untimed(warm.clone()), untimed(local));
    assert_eq!(
        misses(&metrics()),
        before,
        "resubmitted: nothing computed again"
    );
    // the server's family time is reported for a cached family as well
    assert_eq!(
        warm["classes"][0]["family_ms"],
        remote["classes"][0]["family_ms"]
    );
    let (ok, _, stderr) = stmpc(&[
        "fleet",
        "--quiet",
        "--random",
        "6",
        "--classes",
        "2",
        "--steps",
        "40",
        "--out",
        base.join("refused").to_str().unwrap(),
        "--server",
        url.as_str(),
    ]);
    assert!(!ok && stderr.contains("401"), "{stderr}");
    drop(server);
    let _ = std::fs::remove_dir_all(&base);
}

/// `stmpc serve` on a database it cannot use (a directory, a file that is not a
/// database) exits 1 at once, naming the file and the problem; no panic.
#[test]
fn serve_refuses_a_database_it_cannot_use() {
    let dir = std::env::temp_dir().join(format!("stmpc-serve-bad-db-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let junk = dir.join("junk.db");
    std::fs::write(&junk, vec![b'x'; 4096]).unwrap();
    for (db, want) in [
        (dir.clone(), "a directory, not a database file".to_string()),
        (junk.clone(), "file is not a database".to_string()),
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_stmpc"))
            .args(["serve", "--addr", "127.0.0.1:0", "--db"])
            .arg(&db)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if start.elapsed().as_secs() > 30 {
                let _ = child.kill();
                let _ = child.wait();
                panic!("stmpc serve --db {} still running after 30 s", db.display());
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        };
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!("database {}: {want}", db.display())),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A `stmpc serve` child process, killed (SIGKILL) and reaped when dropped, also when an
/// assertion fails.
struct ServeChild(std::process::Child);

impl ServeChild {
    /// `stmpc serve` on an ephemeral loopback port with `db` and `token`; its URL is read
    /// from the line it prints on stderr (`listening on http://…`), within 30 s.
    fn start(
        dir: &std::path::Path,
        db: &std::path::Path,
        token: &std::path::Path,
    ) -> (Self, String) {
        let log = dir.join(format!(
            "serve-{}.err",
            std::time::UNIX_EPOCH.elapsed().unwrap().as_nanos()
        ));
        let child = Command::new(env!("CARGO_BIN_EXE_stmpc"))
            .args(["serve", "--addr", "127.0.0.1:0", "--workers", "1", "--db"])
            .arg(db)
            .arg("--token-file")
            .arg(token)
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .unwrap();
        let guard = ServeChild(child);
        let start = std::time::Instant::now();
        loop {
            let text = std::fs::read_to_string(&log).unwrap_or_default();
            if let Some(url) = text
                .split_whitespace()
                .find(|w| w.starts_with("http://127.0.0.1:"))
            {
                return (guard, url.to_string());
            }
            assert!(
                start.elapsed().as_secs() < 30,
                "no address from stmpc serve: {text:?}"
            );
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }
}

impl Drop for ServeChild {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn metric(c: &stmpc_service::client::Client, name: &str) -> u64 {
    let text = String::from_utf8(c.get("/v1/metrics").unwrap().body).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{name} ")))
        .ok_or_else(|| format!("{name} not in {text}"))
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

/// What [`kill_mid_job_and_restart`] saw.
struct Resumed {
    /// Sets checkpointed (`sets_done`) when the server was killed.
    seen: u64,
    /// `stmpc_resumed_sets_total` of the restarted server.
    resumed: u64,
    /// `stmpc_sets_computed_total` of the restarted server.
    computed: u64,
    /// The family the restarted server serves, and the same design built in this process
    /// without interruption.
    served: stmpc_engine::stored::StoredController,
    local: stmpc_engine::stored::StoredController,
}

/// Submits `toml` to the real `stmpc serve`, kills it (SIGKILL) once `kill_after` sets are
/// checkpointed, starts it again on the same database and waits for the job.
fn kill_mid_job_and_restart(name: &str, toml: &str, kill_after: u64) -> Resumed {
    let dir = std::env::temp_dir().join(format!("stmpc-serve-kill-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let token = dir.join("token.txt");
    std::fs::write(&token, "a-test-token-of-32-characters-ok\n").unwrap();
    let db = dir.join("s.db");
    let client = |url: &str| {
        stmpc_service::client::Client::new(url, Some("a-test-token-of-32-characters-ok".into()))
    };
    let (server, url) = ServeChild::start(&dir, &db, &token);
    let c = client(&url);
    let a = c
        .send("POST", "/v1/designs", "application/toml", toml.as_bytes())
        .unwrap();
    assert_eq!(a.status, 202, "{:?}", a.json());
    let (job, hash) = (
        a.json()["job"].as_str().unwrap().to_string(),
        a.json()["hash"].as_str().unwrap().to_string(),
    );
    let start = std::time::Instant::now();
    let seen = loop {
        let st = c.get(&format!("/v1/jobs/{job}")).unwrap().json();
        let done = st["sets_done"].as_u64().unwrap_or(0);
        assert!(st["state"] == "queued" || st["state"] == "running", "{st}");
        if done >= kill_after {
            break done;
        }
        assert!(start.elapsed().as_secs() < 60, "{st}");
        std::thread::sleep(std::time::Duration::from_millis(1));
    };
    drop(server); // SIGKILL
    let (server, url) = ServeChild::start(&dir, &db, &token);
    let c = client(&url);
    c.wait_job(&job, std::time::Duration::from_secs(120), &mut |_| {})
        .unwrap();
    let json = c.family(&hash, false).unwrap();
    let served =
        stmpc_engine::stored::StoredController::from_json_str(std::str::from_utf8(&json).unwrap())
            .unwrap();
    let s = stmpc_apps::scenario::single::Scenario::from_toml(toml).unwrap();
    let spec = stmpc_apps::serve::design_spec(&s).unwrap();
    let sys = stmpc_engine::LtiSystem::from_json(&spec.system).unwrap();
    let local = stmpc_engine::design::Design::from_settings(sys, &spec.settings)
        .unwrap()
        .build()
        .unwrap();
    let r = Resumed {
        seen,
        resumed: metric(&c, "stmpc_resumed_sets_total"),
        computed: metric(&c, "stmpc_sets_computed_total"),
        served,
        local: stmpc_engine::stored::StoredController::from_designed(&local),
    };
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
    r
}

/// The real `stmpc serve` killed with SIGKILL in the middle of a job and started again on
/// the same database: the job resumes from its checkpoints (none lost), finishes, and its
/// family has the sets of an uninterrupted run in this process.
#[test]
fn a_killed_server_resumes_its_job_after_a_restart() {
    const N: u64 = 600;
    // the long fixture (X × 10⁴: the family never stops growing) cut to N sets
    let fixture =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/long_family.toml");
    let toml = std::fs::read_to_string(fixture)
        .unwrap()
        .replace("max_sets = 20000", &format!("max_sets = {N}"));
    let r = kill_mid_job_and_restart("exact", &toml, 20);
    assert!(
        r.resumed >= r.seen,
        "{} sets resumed, {} seen checkpointed before the kill",
        r.resumed,
        r.seen
    );
    assert!(r.resumed < N, "the job was finished before the kill");
    // the last checkpointed set is computed again (its stopping rules run), then the rest
    assert_eq!(r.computed, N - r.resumed + 1);
    assert_eq!(r.served.family.last_index() as u64, N);
    assert!(
        r.served.family.sets == r.local.family.sets,
        "the sets differ from an uninterrupted run"
    );
    assert!(r.served.family.targets == r.local.family.targets);
    assert_eq!(r.served.design_hash, r.local.design_hash);
}

/// The same with a budgeted 4-D family (`vehicle4_coupled`, inner approximations under a
/// facet budget): its checkpoints do not determine the state the recursion carries, so
/// the restarted server computes the family again from T⁰ and serves the uninterrupted
/// family, inner records included.
#[test]
fn a_killed_server_recomputes_a_budgeted_job_to_the_uninterrupted_family() {
    const N: u64 = 30;
    let scenario =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vehicle4_coupled.toml");
    let toml = std::fs::read_to_string(scenario).unwrap();
    assert!(toml.contains(&format!("max_sets = {N}")) && toml.contains("facet_budget = 500"));
    let r = kill_mid_job_and_restart("budget", &toml, 8);
    assert!(r.seen >= 8 && r.seen < N, "{} sets before the kill", r.seen);
    assert_eq!(r.resumed, 0, "a budgeted prefix is not resumed");
    assert_eq!(r.computed, N, "computed again from T⁰");
    let (served, local) = (&r.served.family, &r.local.family);
    assert_eq!(served.last_index() as u64, N);
    assert!(
        served.sets == local.sets,
        "the sets differ from an uninterrupted run"
    );
    assert!(served.targets == local.targets);
    assert_eq!(served.inner, local.inner, "the inner records");
    assert_eq!(served.nested, local.nested);
    assert_eq!(served.status, local.status);
    assert_eq!(r.served.design_hash, r.local.design_hash);
}

/// README.md and docs/*.md: (the path relative to the repository, the text).
fn doc_pages() -> Vec<(String, String)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut names: Vec<String> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".md"))
        .map(|f| format!("docs/{f}"))
        .collect();
    names.sort();
    names.insert(0, "README.md".to_string());
    names
        .into_iter()
        .map(|n| {
            let text = std::fs::read_to_string(root.join(&n)).unwrap();
            (n, text)
        })
        .collect()
}

/// A fenced code block of a page, with the HTML comment on the last non-blank line
/// before its fence (`<!-- not run: why -->`, `<!-- exit code: N -->`), if any.
struct CodeBlock {
    at: String,
    lang: String,
    body: String,
    marker: Option<String>,
}

fn code_blocks(page: &str, text: &str) -> Vec<CodeBlock> {
    let mut blocks = Vec::new();
    let mut last = "";
    let mut open: Option<(usize, usize, String, String)> = None; // line, indent, lang, body
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        match open.as_mut() {
            None if trimmed.starts_with("```") => {
                let marker = (last.starts_with("<!--") && last.ends_with("-->")).then(|| {
                    last.trim_start_matches("<!--")
                        .trim_end_matches("-->")
                        .trim()
                        .to_string()
                });
                open = Some((
                    i + 1,
                    line.len() - trimmed.len(),
                    trimmed[3..].trim().to_string(),
                    String::new(),
                ));
                blocks.push(CodeBlock {
                    at: format!("{page}:{}", i + 1),
                    lang: String::new(),
                    body: String::new(),
                    marker,
                });
            }
            None => {
                if !trimmed.is_empty() {
                    last = line.trim();
                }
            }
            Some((_, _, lang, body)) if trimmed == "```" => {
                let b = blocks.last_mut().unwrap();
                b.lang = std::mem::take(lang);
                b.body = std::mem::take(body);
                open = None;
                last = "```";
            }
            Some((_, indent, _, body)) => {
                let n = line.len() - trimmed.len();
                body.push_str(&line[n.min(*indent)..]);
                body.push('\n');
            }
        }
    }
    let unclosed = open.map(|(line, ..)| line);
    assert!(
        unclosed.is_none(),
        "{page}:{}: code block never closed",
        unclosed.unwrap_or(0)
    );
    blocks
}

/// The lines of a Rust snippet that matter: no `use` lines, no blank lines, no trailing
/// blanks (the comparison of `engine/tests/it/readme.rs`).
fn rust_lines(body: &str) -> Vec<String> {
    body.lines()
        .filter(|l| !l.starts_with("use ") && !l.trim().is_empty())
        .map(|l| l.trim_end().to_string())
        .collect()
}

/// Whether a `rust` block is the body between `// README: begin` and `// README: end` of
/// an example of the workspace (compiled by `cargo test`), imports included.
fn rust_block_is_an_example(body: &str) -> Result<String, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut tried = Vec::new();
    for krate in std::fs::read_dir(&root).unwrap() {
        let dir = krate.unwrap().path().join("examples");
        let Ok(files) = std::fs::read_dir(&dir) else {
            continue;
        };
        for f in files {
            let path = f.unwrap().path();
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let (Some(begin), Some(end)) = (
                text.find("// README: begin\n"),
                text.find("    // README: end"),
            ) else {
                continue;
            };
            let inner: Vec<String> = text[begin + "// README: begin\n".len()..end]
                .lines()
                .filter(|l| !l.trim().is_empty())
                .map(|l| l.strip_prefix("    ").unwrap_or(l).trim_end().to_string())
                .collect();
            let imports_there = body
                .lines()
                .filter(|l| l.starts_with("use "))
                .all(|l| text.contains(l));
            if inner == rust_lines(body) && imports_there {
                return Ok(path.display().to_string());
            }
            tried.push(path.display().to_string());
        }
    }
    Err(format!("equals no README-marked example (tried {tried:?})"))
}

/// Whether a `python` block is run by pytest: a file of `python/examples` that a test
/// names, or else one of the blocks `python/tests/test_docs.py` runs (every python block
/// of the pages that is not marked and not an example file).
fn python_block_is_run(body: &str) -> Result<String, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../python");
    let tests: Vec<String> = std::fs::read_dir(root.join("tests"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "py"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    for f in std::fs::read_dir(root.join("examples")).unwrap() {
        let path = f.unwrap().path();
        if std::fs::read_to_string(&path).is_ok_and(|t| t == body) {
            let name = format!(
                "python/examples/{}",
                path.file_name().unwrap().to_string_lossy()
            );
            return if tests.iter().any(|t| t.contains(&name)) {
                Ok(name)
            } else {
                Err(format!("is {name}, which no test in python/tests runs"))
            };
        }
    }
    let runner = "python/tests/test_docs.py";
    match std::fs::read_to_string(root.join("tests/test_docs.py")) {
        Ok(t) if t.contains("docs") && t.contains("README.md") && t.contains("exec(") => {
            Ok(runner.to_string())
        }
        _ => Err(format!(
            "{runner}, which runs the pages' python blocks, is missing"
        )),
    }
}

/// Whether a `toml` block loads as a scenario of one of the three kinds.
fn toml_block_loads(body: &str) -> Result<String, String> {
    use stmpc_apps::scenario::network::Ieee39Scenario;
    use stmpc_apps::scenario::{single::Scenario, vehicles::FleetScenario};
    let single = Scenario::from_toml(body).map(|_| "a one-system scenario");
    let fleet = FleetScenario::from_toml_with(body, &[]).map(|_| "a fleet scenario");
    let network = Ieee39Scenario::from_toml_with(body, &[]).map(|_| "a network scenario");
    match (single, fleet, network) {
        (Ok(k), ..) | (_, Ok(k), _) | (.., Ok(k)) => Ok(k.to_string()),
        (Err(a), Err(b), Err(c)) => Err(format!(
            "loads as no scenario: one system: {a}; fleet: {b}; network: {c}"
        )),
    }
}

/// The words of one shell line, quotes removed; only `&&` and `>` are allowed among
/// the shell's operators, so that a block is plain `stmpc` commands.
fn shell_words(line: &str) -> Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut quote: Option<char> = None;
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                in_word = true;
            }
            (None, '#') if !in_word => break,
            (None, c) if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            (None, '$' | '`' | '|' | ';' | '<' | '(' | ')' | '*' | '?') => {
                return Err(format!("shell syntax `{c}` in «{line}»"));
            }
            (None, c) => {
                word.push(c);
                in_word = true;
            }
        }
    }
    if quote.is_some() {
        return Err(format!("unclosed quote in «{line}»"));
    }
    if in_word {
        words.push(word);
    }
    if let Some(w) = words.iter().find(|w| w.contains('&') && w.as_str() != "&&") {
        return Err(format!("shell syntax `{w}` in «{line}»"));
    }
    Ok(words)
}

/// One `stmpc` invocation of a block: its arguments and where its stdout goes.
struct DocCommand {
    args: Vec<String>,
    stdout_to: Option<String>,
}

/// The commands of a `sh` block (every line, `\` continues one) or a `console` block
/// (the lines after `$ `; the rest is output, not compared): each `stmpc ARGS` or
/// `cargo run --release -p stmpc-apps -- ARGS`, chained by `&&`, with at most one `> FILE`.
fn doc_commands(lang: &str, body: &str) -> Result<Vec<DocCommand>, String> {
    let mut lines = Vec::new();
    let mut pending = String::new();
    for line in body.lines() {
        let line = if lang == "console" {
            match line.strip_prefix("$ ") {
                Some(l) => l,
                None if pending.is_empty() => continue,
                None => line,
            }
        } else {
            line
        };
        match line.strip_suffix('\\') {
            Some(head) => pending.push_str(head),
            None => {
                pending.push_str(line);
                lines.push(std::mem::take(&mut pending));
            }
        }
    }
    let mut commands = Vec::new();
    for line in lines {
        let words = shell_words(&line)?;
        if words.is_empty() {
            continue;
        }
        for part in words.split(|w| w == "&&") {
            if part.is_empty() {
                return Err(format!("an empty command around `&&`: «{line}»"));
            }
            let (mut args, stdout_to) = match part.iter().position(|w| w == ">") {
                Some(i) if i + 2 == part.len() => (part[..i].to_vec(), Some(part[i + 1].clone())),
                Some(_) => return Err(format!("`>` must end the command: «{line}»")),
                None => (part.to_vec(), None),
            };
            let cargo = ["cargo", "run", "--release", "-p", "stmpc-apps", "--"];
            if args.first().is_some_and(|w| w == "stmpc") {
                args.remove(0);
            } else if args.len() >= cargo.len() && args[..cargo.len()] == cargo {
                args.drain(..cargo.len());
            } else {
                return Err(format!("not a stmpc command: «{line}»"));
            }
            commands.push(DocCommand { args, stdout_to });
        }
    }
    if commands.is_empty() {
        return Err("no command in the block".to_string());
    }
    Ok(commands)
}

/// Every fenced code block of README.md and docs/*.md is compiled or run by a test, or
/// says why not: `rust` blocks are a README-marked example (built by `cargo test`),
/// `python` blocks a tested file of `python/examples` or run by
/// `python/tests/test_docs.py`, `toml` blocks load as a scenario, `json` blocks parse,
/// and `sh`/`console` blocks of `stmpc` commands run here against the built binary, in
/// one scratch directory for all pages in order (with `apps` and `tests` of the
/// repository linked in), each exiting 0 or with the code of an `<!-- exit code: N -->`
/// marker. A command already run with the same arguments is not run again. Any other
/// block must be marked `<!-- not run: why -->` on the line before it.
#[cfg(unix)]
#[test]
fn every_code_block_of_the_docs_is_run_or_marked() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap();
    let dir = std::env::temp_dir().join(format!("stmpc-docs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for linked in ["apps", "tests"] {
        std::os::unix::fs::symlink(root.join(linked), dir.join(linked)).unwrap();
    }
    let mut failures = Vec::new();
    let mut not_run = Vec::new();
    let mut ran: std::collections::HashSet<(Vec<String>, Option<String>)> =
        std::collections::HashSet::new();
    let mut total = std::time::Duration::ZERO;
    let mut count = 0;
    for (page, text) in doc_pages() {
        for block in code_blocks(&page, &text) {
            count += 1;
            let marker = block.marker.as_deref().unwrap_or("");
            if let Some(why) = marker.strip_prefix("not run:") {
                if why.trim().is_empty() {
                    failures.push(format!("{}: `not run:` without a reason", block.at));
                }
                not_run.push(format!("{} ({}): {}", block.at, block.lang, why.trim()));
                continue;
            }
            let expected: i32 = match marker.strip_prefix("exit code:") {
                Some(code) => code.trim().parse().unwrap(),
                None => 0,
            };
            let verdict = match block.lang.as_str() {
                "rust" => rust_block_is_an_example(&block.body).map(|_| ()),
                "python" => python_block_is_run(&block.body).map(|_| ()),
                "toml" => toml_block_loads(&block.body).map(|_| ()),
                "json" => serde_json::from_str::<serde_json::Value>(&block.body)
                    .map(|_| ())
                    .map_err(|e| format!("not JSON: {e}")),
                "sh" | "bash" | "shell" | "console" => doc_commands(&block.lang, &block.body)
                    .and_then(|commands| {
                        for c in commands {
                            if !ran.insert((c.args.clone(), c.stdout_to.clone())) {
                                continue;
                            }
                            let started = std::time::Instant::now();
                            let out = Command::new(env!("CARGO_BIN_EXE_stmpc"))
                                .args(&c.args)
                                .current_dir(&dir)
                                .stdin(std::process::Stdio::null())
                                .output()
                                .unwrap();
                            let took = started.elapsed();
                            total += took;
                            eprintln!("{}: stmpc {} ({took:.2?})", block.at, c.args.join(" "));
                            if let Some(file) = &c.stdout_to {
                                std::fs::write(dir.join(file), &out.stdout).unwrap();
                            }
                            if out.status.code() != Some(expected) {
                                return Err(format!(
                                    "stmpc {}: exit {:?}, expected {expected}: {}",
                                    c.args.join(" "),
                                    out.status.code(),
                                    String::from_utf8_lossy(&out.stderr)
                                ));
                            }
                        }
                        Ok(())
                    }),
                other => Err(format!(
                    "a `{other}` block is neither run nor marked `<!-- not run: why -->`"
                )),
            };
            if let Err(e) = verdict {
                failures.push(format!("{} ({}): {e}", block.at, block.lang));
            }
        }
    }
    eprintln!(
        "{count} blocks, the commands ran in {total:.2?}; not run:\n  {}",
        not_run.join("\n  ")
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(count > 10, "only {count} code blocks found");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens.
fn heading_anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, '-' | '_' | ' '))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a page's headings (outside code blocks), `-1`, `-2` for repeats.
fn page_anchors(text: &str) -> Vec<String> {
    let mut anchors = Vec::new();
    let mut seen: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut in_code = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
        } else if !in_code && line.starts_with('#') {
            let a = heading_anchor(line.trim_start_matches('#'));
            let n = seen.entry(a.clone()).or_insert(0);
            anchors.push(if *n == 0 { a } else { format!("{a}-{n}") });
            *n += 1;
        }
    }
    anchors
}

/// The relative links of a page (outside code blocks and inline code): `](target)`.
fn page_links(text: &str) -> Vec<String> {
    let mut links = Vec::new();
    let mut in_code = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        // drop inline code spans
        let prose: String = line
            .split('`')
            .enumerate()
            .filter(|(i, _)| i % 2 == 0)
            .map(|(_, s)| s)
            .collect::<Vec<_>>()
            .join(" ");
        let mut rest = prose.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let end = rest.find(')').unwrap_or(rest.len());
            let target = &rest[..end];
            if !target.contains("://") && !target.starts_with("mailto:") {
                links.push(target.to_string());
            }
            rest = &rest[end..];
        }
    }
    links
}

/// Every relative link of README.md and docs/*.md names a file of the repository, and
/// every `#anchor` into a page is one of its headings.
#[test]
fn the_docs_links_resolve() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut failures = Vec::new();
    let mut checked = 0;
    for (page, text) in doc_pages() {
        let base = root.join(&page).parent().unwrap().to_path_buf();
        for link in page_links(&text) {
            checked += 1;
            let (file, anchor) = link.split_once('#').unwrap_or((&link, ""));
            let target = if file.is_empty() {
                root.join(&page)
            } else {
                base.join(file)
            };
            if !target.exists() {
                failures.push(format!(
                    "{page}: ({link}): {} does not exist",
                    target.display()
                ));
                continue;
            }
            if !anchor.is_empty() {
                let ok = target.extension().is_some_and(|e| e == "md")
                    && page_anchors(&std::fs::read_to_string(&target).unwrap())
                        .iter()
                        .any(|a| a == anchor);
                if !ok {
                    failures.push(format!("{page}: ({link}): no heading #{anchor} there"));
                }
            }
        }
    }
    assert!(checked > 10, "only {checked} links found");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
