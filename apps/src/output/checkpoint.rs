//! Crash-safe output of a family being computed.
//!
//! While the family grows, every set is appended to `family.partial.jsonl` as one JSON
//! line (and flushed), after a header line with the scenario and `T⁰`:
//!
//! ```text
//! {"kind":"header","scenario":"…","engine_version":"…","T0":{"A":[…],"b":[…]}}
//! {"kind":"set","index":1,"set":{"A":[…],"b":[…]},"tilde":{…},"facets":12,"elapsed":0.001}
//! …
//! ```
//!
//! A process killed mid-computation leaves every completed set on disk (a torn last
//! line, if any, is the only loss; readers skip it). The final `family.json` is written
//! to a temporary file and renamed, so it is either absent or complete; the partial
//! file is removed once it is.
//!
//! A new run into a directory that holds the `family.json` of an earlier run first
//! renames it to `family.json.prev` (replacing an older `.prev`, and removing a stale
//! `family.rejected.json`), when the checkpoint starts. So a killed run never leaves an
//! old `family.json` next to its new partial file: the directory then holds
//! `family.partial.jsonl` (this run) and `family.json.prev` (the earlier one; rename it
//! back to use it). A run that writes its `family.json` removes the `.prev` file.

use anyhow::{Context, Result};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};
use stmpc_engine::family::FamilyProgress;
use stmpc_geometry::HPolytope;

/// The partial-family writer.
pub struct Checkpoint {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
}

impl Checkpoint {
    /// Starts `dir/family.partial.jsonl` with its header, after retiring an earlier
    /// run's outputs ([`retire_previous`]).
    pub fn start(dir: &Path, scenario: &str, t0: &HPolytope) -> Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        retire_previous(dir)?;
        let path = dir.join("family.partial.jsonl");
        let f =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        let mut c = Checkpoint {
            path,
            file: std::io::BufWriter::new(f),
        };
        c.line(&json!({
            "kind": "header", "scenario": scenario,
            "engine_version": env!("CARGO_PKG_VERSION"), "T0": t0,
        }))?;
        Ok(c)
    }

    fn line(&mut self, v: &serde_json::Value) -> Result<()> {
        serde_json::to_writer(&mut self.file, v)?;
        self.file.write_all(b"\n")?;
        self.file.flush()?;
        Ok(())
    }

    /// Appends one set.
    pub fn set(&mut self, p: &FamilyProgress<'_>) -> Result<()> {
        self.line(&json!({
            "kind": "set", "index": p.index, "set": p.set, "tilde": p.tilde,
            "facets": p.facets, "elapsed": p.elapsed,
        }))
    }

    /// The family is safely in `final_path`: drop the partial file.
    pub fn finish(self) -> Result<()> {
        drop(self.file);
        std::fs::remove_file(&self.path)
            .with_context(|| format!("removing {}", self.path.display()))
    }
}

/// `dir/family.json` of an earlier run → `dir/family.json.prev`; a stale
/// `dir/family.rejected.json` is removed. Returns the `.prev` path if a file was moved.
pub fn retire_previous(dir: &Path) -> Result<Option<PathBuf>> {
    let rejected = dir.join(REJECTED_FILE);
    if rejected.exists() {
        std::fs::remove_file(&rejected)
            .with_context(|| format!("removing {}", rejected.display()))?;
    }
    let old = dir.join(FAMILY_FILE);
    if !old.exists() {
        return Ok(None);
    }
    let prev = dir.join(PREVIOUS_FILE);
    std::fs::rename(&old, &prev)
        .with_context(|| format!("renaming {} to {}", old.display(), prev.display()))?;
    Ok(Some(prev))
}

/// The file of a family that passed (or was not asked for) certification.
pub const FAMILY_FILE: &str = "family.json";
/// The file of a family that failed certification or is not nested.
pub const REJECTED_FILE: &str = "family.rejected.json";
/// An earlier run's `family.json`, while a new run is under way.
pub const PREVIOUS_FILE: &str = "family.json.prev";

/// Writes `text` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))
}
