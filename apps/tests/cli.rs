//! The `stmpc` binary on good and bad scenario files.
#![allow(missing_docs, clippy::unwrap_used)]

use std::process::Command;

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
        "--system",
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

/// The catalogue `tests/fixtures/bad/`: every malformed scenario gives its exact error,
/// and nothing panics.
#[test]
fn bad_input_catalogue_gives_the_exact_errors() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/bad");
    let table = std::fs::read_to_string(dir.join("EXPECTED.tsv")).unwrap();
    let mut n = 0;
    for line in table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let (name, expect) = line.split_once('\t').unwrap();
        let file = dir.join(format!("{name}.toml"));
        let (ok, stdout, stderr) = if name == "x0_outside_doa" {
            stmpc(&[
                "grid",
                "--quiet",
                "--json",
                "--scenario",
                file.to_str().unwrap(),
                "--out",
                std::env::temp_dir().join("stmpc-bad-x0").to_str().unwrap(),
            ])
        } else if name.starts_with("ieee39_") {
            stmpc(&[
                "grid",
                "--network",
                "ieee39",
                "--quiet",
                "--scenario",
                file.to_str().unwrap(),
                "--out",
                std::env::temp_dir()
                    .join("stmpc-bad-ieee39")
                    .to_str()
                    .unwrap(),
            ])
        } else if name.starts_with("fleet_") {
            stmpc(&[
                "fleet",
                "--quiet",
                "--scenario",
                file.to_str().unwrap(),
                "--out",
                std::env::temp_dir()
                    .join("stmpc-bad-fleet")
                    .to_str()
                    .unwrap(),
            ])
        } else {
            stmpc(&[
                "family",
                "--quiet",
                "--system",
                file.to_str().unwrap(),
                "--out",
                std::env::temp_dir().join("stmpc-bad").to_str().unwrap(),
            ])
        };
        assert!(!stderr.contains("panicked"), "{name} panicked: {stderr}");
        let _ = stdout;
        assert!(
            !ok && stderr.contains(expect),
            "{name}: expected «{expect}», got «{stderr}»"
        );
        n += 1;
    }
    assert!(n >= 30, "{n} fixtures");
}

/// The seed's fleet: every vehicle progresses (waypoint refinement breaks the initial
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
    assert!(v["min_distance"][0].as_f64().unwrap() > 0.0);
    assert!(v["weight_fit"]["gain_error"].as_f64().unwrap() < 1e-4);
    for veh in v["vehicles"].as_array().unwrap() {
        assert!(veh["waypoint"].as_u64().unwrap() > 5, "{veh}");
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
    // the seed's X: the family converges at N = 198 before 219
    assert_eq!(fam.last().unwrap()["n"], 198);
    let (ok, stdout, stderr) =
        stmpc(&["scale", "online", "--json", "--steps", "2000", "--out", dir]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for p in v["online"].as_array().unwrap() {
        let q = p["micros"].as_array().unwrap();
        assert!(q[0].as_f64().unwrap() <= q[1].as_f64().unwrap());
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
    let e39 = v["generators"][9][4].as_f64().unwrap();
    assert!((e39 - 0.997).abs() < 1e-9, "{e39}");
    for case in v["cases"].as_array().unwrap() {
        let (name, gens) = (
            &case["controllers"][0][0],
            case["controllers"][0][1].as_array().unwrap(),
        );
        assert_eq!(name, "ST-MPC");
        assert!(gens.iter().all(|g| g["t_s"].as_f64().is_some()), "{case}");
    }
    assert!(out.join("ieee39_fault_bus16_omega.svg").exists());
}

/// `kill -9` in the middle of a long family: every completed set is on disk in
/// `family.partial.jsonl`, parses, and nests; no half-written `family.json` exists.
#[test]
fn a_killed_family_run_leaves_every_completed_set_on_disk() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures");
    let out = std::env::temp_dir().join(format!("stmpc-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut child = Command::new(env!("CARGO_BIN_EXE_stmpc"))
        .args(["family", "--quiet", "--system"])
        .arg(dir.join("long_family.toml"))
        .arg("--out")
        .arg(&out)
        .spawn()
        .unwrap();
    let partial = out.join("family.partial.jsonl");
    let start = std::time::Instant::now();
    while start.elapsed().as_secs() < 60 {
        // Count complete lines only: the last line may be half written when we look.
        let complete = std::fs::read(&partial)
            .map(|bytes| bytes.iter().filter(|&&b| b == b'\n').count())
            .unwrap_or(0);
        if complete > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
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
        let m = stmpc_geometry::ops::containment::containment_margin(&prev, &set).unwrap();
        assert!(m <= 1e-6 * (1.0 + set.scale()), "T^{} ⊄ T^{n}: {m}", n - 1);
        prev = set;
    }
    assert!(n >= 60, "{n} sets on disk");
}

/// `stmpc certify` re-verifies a stored family and sweeps the tolerance; a family
/// stopped early (facet cap) is still written, with its status.
#[test]
fn certify_command_and_early_stops() {
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let out = std::env::temp_dir().join(format!("stmpc-cert-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let small = out.join("small.toml");
    std::fs::write(&small, base.replace("max_sets = 219", "max_sets = 15")).unwrap();
    let (ok, _, stderr) = stmpc(&[
        "family",
        "--quiet",
        "--system",
        small.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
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
    let base = std::fs::read_to_string(scenario_dir().join("grid.toml")).unwrap();
    let out = std::env::temp_dir().join(format!("stmpc-tamper-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let small = out.join("small.toml");
    std::fs::write(&small, base.replace("max_sets = 219", "max_sets = 12")).unwrap();
    let (ok, _, stderr) = stmpc(&[
        "family",
        "--quiet",
        "--system",
        small.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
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
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures");
    let out = std::env::temp_dir().join(format!("stmpc-prev-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("family.json"), "{\"earlier\": true}").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_stmpc"))
        .args(["family", "--quiet", "--system"])
        .arg(dir.join("long_family.toml"))
        .arg("--out")
        .arg(&out)
        .spawn()
        .unwrap();
    let partial = out.join("family.partial.jsonl");
    let start = std::time::Instant::now();
    while start.elapsed().as_secs() < 60 {
        let complete = std::fs::read(&partial)
            .map(|bytes| bytes.iter().filter(|&&b| b == b'\n').count())
            .unwrap_or(0);
        if complete > 5 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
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
