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
//!
//! `stmpc family --format npz` checkpoints in binary instead ([`BinaryCheckpoint`],
//! `family.partial.f64`). Either format's final file ([`FamilyFormat`], [`family_file`])
//! is written by [`write_atomic`].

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

/// Crash-safe binary checkpoint of `stmpc family --format npz`:
/// `OUT/family.partial.f64`, one record per set `l ≥ 1`, flushed as it is computed:
/// `l, n, rows` as little-endian `u64`, then `Tˡ`'s rows (`rows × n`) and right-hand
/// sides (`rows`) as little-endian `f64`, then the same for `T̃ˡ⁻¹`.
pub struct BinaryCheckpoint {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
}

impl BinaryCheckpoint {
    /// The checkpoint's file name in the output directory.
    pub const FILE: &'static str = "family.partial.f64";

    /// Starts an empty `dir/family.partial.f64`.
    pub fn start(dir: &Path) -> Result<Self> {
        let path = dir.join(Self::FILE);
        let f =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok(BinaryCheckpoint {
            path,
            file: std::io::BufWriter::new(f),
        })
    }

    /// Appends `Tˡ` and `T̃ˡ⁻¹` (`sets`) as record `l`, flushed.
    pub fn set(&mut self, l: usize, sets: [&stmpc_geometry::HPolytope; 2]) -> Result<()> {
        let mut buf = Vec::new();
        for p in sets {
            for v in [l, p.dim(), p.n_rows()] {
                buf.extend_from_slice(&(v as u64).to_le_bytes());
            }
            for v in p.rows_flat().iter().chain(p.b()) {
                buf.extend_from_slice(&v.to_le_bytes());
            }
        }
        self.file
            .write_all(&buf)
            .and_then(|_| self.file.flush())
            .with_context(|| format!("writing {}", self.path.display()))
    }

    /// The family is safely in its final file: drop the checkpoint.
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
/// The `--format npz` file of a family that passed (or was not asked for) certification.
pub const NPZ_FILE: &str = "family.npz";
/// The `--format npz` file of a family that failed certification or is not nested.
pub const REJECTED_NPZ_FILE: &str = "family.rejected.npz";

/// The file format of `stmpc family`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum FamilyFormat {
    /// `family.json` (the stored controller as JSON, with `family.svg`).
    #[default]
    Json,
    /// `family.npz` (the same content as NumPy arrays, docs/cli.md, "The compact
    /// format"; no figure).
    Npz,
}

/// The file name of a family in `format`.
pub fn family_file(format: FamilyFormat) -> &'static str {
    match format {
        FamilyFormat::Json => FAMILY_FILE,
        FamilyFormat::Npz => NPZ_FILE,
    }
}

/// Writes `bytes` to `path` through a temporary file (`path` with `.tmp` appended) and a
/// rename, so `path` is either absent, the earlier file, or complete.
pub fn write_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))
}
