//! The resource budget of a run: caps on every user number that scales allocation, and
//! an estimate of the peak memory, both checked before anything large is allocated.
//!
//! Every scenario file takes the same optional `[limits]` table (defaults shown), and
//! `--limit KEY=VALUE` on the command line overrides any key (also for the built-in
//! scenarios and `stmpc fleet --random`):
//!
//! ```toml
//! [limits]
//! max_memory_mb = 2048        # estimated peak memory of the run, MiB
//! max_steps = 1000000         # study.steps, fleet.steps, network.horizon / T_s
//! max_sets = 10000            # family.max_sets, fleet.max_sets, network.max_sets
//! max_vehicles = 10000        # vehicles of a fleet
//! max_waypoints = 10000000    # waypoints of all vehicles together
//! max_buses = 2000            # buses of the network data (--data)
//! ```
//!
//! A run over a cap or over the memory budget is refused up front with the field path and
//! the estimate, e.g. `study.steps: 10000000 steps × 2 states needs ~20.5 GB, above the
//! budget of 2.0 GB (raise limits.max_memory_mb, or pass --limit max_memory_mb=N)`.
//!
//! The estimates are upper bounds of what the run keeps, from the counts alone: every
//! set of a family with `facet_cap` facets ([`family_bytes`]), every step of every
//! trajectory held at once, the dense admittance matrices of a network, every waypoint,
//! and the text of an input file while it is parsed ([`read_input`]). They are not
//! measurements: a family typically stays far below its facet cap.
//!
//! The cap on an input file holds for the bytes actually read ([`read_input_bytes`]), so
//! `/dev/zero`, a FIFO or a pipe, whose reported size is 0, is refused after
//! [`input_cap`] bytes like a regular file of that size.
//!
//! Entry points: [`Limits`] (with [`Limits::cap`]), [`Budget`], [`read_input`],
//! [`read_input_bytes`], [`input_cap`], [`family_bytes`].

use crate::scenario::single::ScenarioError;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `[limits]`: the caps and the memory budget (see the module docs for what each bounds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Estimated peak memory of the run, MiB.
    pub max_memory_mb: u64,
    /// Simulated steps of one run.
    pub max_steps: u64,
    /// Sets of one family (`max_sets`).
    pub max_sets: u64,
    /// Vehicles of a fleet.
    pub max_vehicles: u64,
    /// Waypoints of all vehicles together.
    pub max_waypoints: u64,
    /// Buses of the network data.
    pub max_buses: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_memory_mb: 2048,
            max_steps: 1_000_000,
            max_sets: 10_000,
            max_vehicles: 10_000,
            max_waypoints: 10_000_000,
            max_buses: 2_000,
        }
    }
}

/// Bytes per parsed byte of a TOML file (the parser's document, then the typed scenario).
pub const TOML_BYTES_PER_BYTE: f64 = 40.0;
/// Bytes per parsed byte of a JSON file (the text, then the typed data).
pub const JSON_BYTES_PER_BYTE: f64 = 8.0;
/// Bytes per facet coordinate of a family set kept in memory: `Tˡ`, `T̃ˡ` and the
/// controller's copies of their rows and QP data.
pub const FAMILY_BYTES_PER_COORD: f64 = 40.0;
/// Bytes per facet coordinate of a family written as JSON (`Tˡ` and `T̃ˡ` as text).
pub const FAMILY_JSON_BYTES_PER_COORD: f64 = 40.0;

const MIB: f64 = 1024.0 * 1024.0;

/// Upper bound of a family's memory: `sets` sets of at most `facet_cap` facets in `n`
/// dimensions, plus its JSON text when `json`.
pub fn family_bytes(sets: usize, facet_cap: usize, n: usize, json: bool) -> f64 {
    let per = FAMILY_BYTES_PER_COORD
        + if json {
            FAMILY_JSON_BYTES_PER_COORD
        } else {
            0.0
        };
    sets as f64 * facet_cap as f64 * (n as f64 + 1.0) * per
}

/// `~1.2 GB`, `~35 MB`, `~12 KB`.
pub fn human(bytes: f64) -> String {
    if bytes >= 1024.0 * MIB {
        format!("~{:.1} GB", bytes / (1024.0 * MIB))
    } else if bytes >= MIB {
        format!("~{:.0} MB", bytes / MIB)
    } else {
        format!("~{:.0} KB", (bytes / 1024.0).max(1.0))
    }
}

impl Limits {
    /// Applies one `KEY=VALUE` override (`--limit max_memory_mb=8192`).
    ///
    /// # Errors
    /// An unknown key or a value that is not a non-negative integer.
    pub fn apply(&mut self, spec: &str) -> Result<(), ScenarioError> {
        let bad = |reason: String| ScenarioError {
            path: format!("--limit {spec}"),
            reason,
        };
        let (key, value) = spec
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=VALUE, e.g. max_memory_mb=8192".into()))?;
        let v: u64 = value
            .trim()
            .replace('_', "")
            .parse()
            .map_err(|_| bad(format!("{value:?} is not a non-negative integer")))?;
        let slot = match key.trim() {
            "max_memory_mb" => &mut self.max_memory_mb,
            "max_steps" => &mut self.max_steps,
            "max_sets" => &mut self.max_sets,
            "max_vehicles" => &mut self.max_vehicles,
            "max_waypoints" => &mut self.max_waypoints,
            "max_buses" => &mut self.max_buses,
            other => {
                return Err(bad(format!(
                    "unknown key {other:?} (max_memory_mb, max_steps, max_sets, max_vehicles, \
                     max_waypoints, max_buses)"
                )))
            }
        };
        *slot = v;
        Ok(())
    }

    /// Applies every override in order.
    ///
    /// # Errors
    /// As [`Limits::apply`].
    pub fn apply_all(&mut self, specs: &[String]) -> Result<(), ScenarioError> {
        specs.iter().try_for_each(|s| self.apply(s))
    }

    /// The budget in bytes.
    pub fn memory_bytes(&self) -> f64 {
        self.max_memory_mb as f64 * MIB
    }

    /// Refuses `value` above the cap `c`; `what` names the unit (`steps`).
    ///
    /// # Errors
    /// `path: 10000000 steps above limits.max_steps = 1000000 (…)`.
    pub fn cap(&self, path: &str, value: u128, what: &str, c: Cap) -> Result<(), ScenarioError> {
        let (key, cap) = match c {
            Cap::Steps => ("max_steps", self.max_steps),
            Cap::Sets => ("max_sets", self.max_sets),
            Cap::Vehicles => ("max_vehicles", self.max_vehicles),
            Cap::Waypoints => ("max_waypoints", self.max_waypoints),
            Cap::Buses => ("max_buses", self.max_buses),
        };
        if value <= u128::from(cap) {
            return Ok(());
        }
        Err(ScenarioError {
            path: path.to_string(),
            reason: format!(
                "{value} {what} above limits.{key} = {cap} (raise it in [limits], or pass \
                 --limit {key}=N)"
            ),
        })
    }
}

/// The count caps of [`Limits`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cap {
    /// `max_steps`.
    Steps,
    /// `max_sets`.
    Sets,
    /// `max_vehicles`.
    Vehicles,
    /// `max_waypoints`.
    Waypoints,
    /// `max_buses`.
    Buses,
}

/// One part of a run's estimated memory.
#[derive(Debug, Clone)]
struct Item {
    path: String,
    what: String,
    bytes: f64,
}

/// The estimated memory of a run, part by part, checked against [`Limits::max_memory_mb`].
#[derive(Debug, Clone)]
pub struct Budget {
    limits: Limits,
    items: Vec<Item>,
}

impl Budget {
    /// An empty estimate against `limits`.
    pub fn new(limits: &Limits) -> Self {
        Budget {
            limits: *limits,
            items: Vec::new(),
        }
    }

    /// Adds `bytes` for the field `path`; `what` says what they hold (`800 steps × 2
    /// states`).
    pub fn add(&mut self, path: &str, what: impl Into<String>, bytes: f64) -> &mut Self {
        self.items.push(Item {
            path: path.to_string(),
            what: what.into(),
            bytes,
        });
        self
    }

    /// The whole estimate, bytes.
    pub fn total(&self) -> f64 {
        self.items.iter().map(|i| i.bytes).sum()
    }

    /// Refuses a run whose estimate is over the budget, naming its largest part.
    ///
    /// # Errors
    /// `path: what needs ~X (the whole run ~Y), above the budget of Z (…)`.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let (total, budget) = (self.total(), self.limits.memory_bytes());
        if total <= budget {
            return Ok(());
        }
        let Some(top) = self.items.iter().max_by(|a, b| a.bytes.total_cmp(&b.bytes)) else {
            return Ok(());
        };
        let whole = if self.items.len() > 1 && top.bytes < total {
            format!(" (the whole run {})", human(total))
        } else {
            String::new()
        };
        Err(ScenarioError {
            path: top.path.clone(),
            reason: format!(
                "{} needs {}{whole}, above the budget of {} (raise limits.max_memory_mb, or \
                 pass --limit max_memory_mb=N)",
                top.what,
                human(top.bytes),
                human(budget)
            ),
        })
    }
}

/// Reads an input file after checking that parsing it fits the budget (`per_byte`:
/// [`TOML_BYTES_PER_BYTE`] or [`JSON_BYTES_PER_BYTE`]); every error names the path.
/// The text must be UTF-8 ([`read_input_bytes`] for the bytes).
///
/// # Errors
/// As [`read_input_bytes`], and a file that is not UTF-8 text.
pub fn read_input(path: &Path, limits: &Limits, per_byte: f64) -> Result<String> {
    let bytes = read_input_bytes(path, limits, per_byte)?;
    String::from_utf8(bytes)
        .map_err(|e| anyhow::anyhow!("{}: not UTF-8 text ({e})", path.display()))
}

/// The largest input file whose parsing fits the budget: `max_memory_mb` MiB over
/// `per_byte` bytes of memory per byte of input.
pub fn input_cap(limits: &Limits, per_byte: f64) -> u64 {
    // a float to integer cast saturates: a huge budget caps at u64::MAX
    (limits.memory_bytes() / per_byte.max(1.0)) as u64
}

/// The bytes of an input file, at most [`input_cap`] of them. The cap holds for the
/// bytes actually read, not the size the file system reports (which is 0 for
/// `/dev/zero`, a FIFO or a pipe): a regular file over the cap is refused before it is
/// read, any other is read up to one byte past the cap and refused there. Every error
/// names the path.
///
/// # Errors
/// A file that cannot be opened or read, or one over the cap.
pub fn read_input_bytes(path: &Path, limits: &Limits, per_byte: f64) -> Result<Vec<u8>> {
    use std::io::Read;
    let cap = input_cap(limits, per_byte);
    let file = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let meta = file
        .metadata()
        .with_context(|| format!("reading {}", path.display()))?;
    if meta.is_file() && meta.len() > cap {
        anyhow::bail!(
            "{}: a file of {} bytes needs {} to parse, above the budget of {} (pass --limit \
             max_memory_mb=N)",
            path.display(),
            meta.len(),
            human(meta.len() as f64 * per_byte),
            human(limits.memory_bytes())
        );
    }
    // the file's size as the buffer's (one allocation, no copies as it grows)
    let size = if meta.is_file() {
        meta.len().min(cap)
    } else {
        0
    };
    let mut buf = Vec::with_capacity(usize::try_from(size).unwrap_or(0).saturating_add(1));
    file.take(cap.saturating_add(1))
        .read_to_end(&mut buf)
        .with_context(|| format!("reading {}", path.display()))?;
    if buf.len() as u64 > cap {
        anyhow::bail!(
            "{}: more than {cap} bytes (reading stopped there), the most whose parsing fits \
             the budget of {} (pass --limit max_memory_mb=N)",
            path.display(),
            human(limits.memory_bytes())
        );
    }
    Ok(buf)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_and_refuse_unknown_keys() {
        let mut l = Limits::default();
        l.apply("max_memory_mb=8192").unwrap();
        l.apply("max_steps = 10_000_000").unwrap();
        assert_eq!((l.max_memory_mb, l.max_steps), (8192, 10_000_000));
        let e = l.apply("max_memory=1").unwrap_err();
        assert!(e.to_string().contains("unknown key \"max_memory\""), "{e}");
        assert!(l.apply("max_sets=-1").is_err());
        assert!(l.apply("max_sets").is_err());
    }

    #[test]
    fn caps_and_budget_name_the_field_and_the_estimate() {
        let l = Limits::default();
        assert!(l.cap("study.steps", 1_000_000, "steps", Cap::Steps).is_ok());
        let e = l
            .cap("study.steps", 1_000_001, "steps", Cap::Steps)
            .unwrap_err();
        assert_eq!(e.path, "study.steps");
        assert!(e.reason.contains("above limits.max_steps = 1000000"), "{e}");
        let mut b = Budget::new(&l);
        b.add("family.max_sets", "220 sets", 1e6);
        assert!(b.check().is_ok());
        b.add("study.steps", "1e7 steps", 3.0 * 1024.0 * MIB);
        let e = b.check().unwrap_err();
        assert_eq!(e.path, "study.steps");
        assert!(
            e.reason.contains("needs ~3.0 GB (the whole run ~3.0 GB)")
                && e.reason.contains("budget of ~2.0 GB"),
            "{e}"
        );
    }

    #[test]
    fn an_input_file_too_large_to_parse_is_refused_with_its_path() {
        let dir = std::env::temp_dir().join(format!("stmpc-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("big.toml");
        std::fs::write(&f, vec![b'#'; 100_000]).unwrap();
        let tiny = Limits {
            max_memory_mb: 1,
            ..Limits::default()
        };
        let e = read_input(&f, &tiny, TOML_BYTES_PER_BYTE).unwrap_err();
        assert!(
            e.to_string()
                .contains("big.toml: a file of 100000 bytes needs ~4 MB"),
            "{e}"
        );
        assert!(read_input(&f, &Limits::default(), TOML_BYTES_PER_BYTE).is_ok());
        let e = read_input(&dir.join("missing.toml"), &tiny, 1.0).unwrap_err();
        assert!(format!("{e:#}").contains("missing.toml"), "{e:#}");
    }

    /// `/dev/zero` and a FIFO report a size of 0: the cap holds for the bytes read.
    #[cfg(unix)]
    #[test]
    fn endless_and_unsized_inputs_stop_at_the_cap() {
        let tiny = Limits {
            max_memory_mb: 1,
            ..Limits::default()
        };
        let cap = input_cap(&tiny, TOML_BYTES_PER_BYTE);
        assert_eq!(cap, 26214);
        let e = read_input(Path::new("/dev/zero"), &tiny, TOML_BYTES_PER_BYTE).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("/dev/zero: more than 26214 bytes (reading stopped there)"),
            "{e}"
        );
        // the default budget: ~52 MB read, then refused
        let e = read_input_bytes(Path::new("/dev/zero"), &Limits::default(), 40.0).unwrap_err();
        assert!(e.to_string().contains("more than 53687091 bytes"), "{e}");
        // a FIFO fed more than the cap by a writer thread
        let dir = std::env::temp_dir().join(format!("stmpc-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("in.toml");
        let _ = std::fs::remove_file(&fifo);
        let ok = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            let path = fifo.clone();
            let writer = std::thread::spawn(move || {
                use std::io::Write;
                let mut f = std::fs::OpenOptions::new().write(true).open(path).unwrap();
                // the reader closes its end at the cap: a broken pipe ends the writer
                for _ in 0..100 {
                    if f.write_all(&[b'#'; 4096]).is_err() {
                        break;
                    }
                }
            });
            let e = read_input(&fifo, &tiny, TOML_BYTES_PER_BYTE).unwrap_err();
            assert!(
                e.to_string().contains("in.toml: more than 26214 bytes"),
                "{e}"
            );
            writer.join().unwrap();
        }
        // a sparse regular file of 1 TB is refused by its size, without reading it
        let sparse = dir.join("sparse.toml");
        let f = std::fs::File::create(&sparse).unwrap();
        f.set_len(1 << 40).unwrap();
        let e = read_input(&sparse, &Limits::default(), TOML_BYTES_PER_BYTE).unwrap_err();
        assert!(
            e.to_string()
                .contains("sparse.toml: a file of 1099511627776 bytes needs ~40960.0 GB"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
