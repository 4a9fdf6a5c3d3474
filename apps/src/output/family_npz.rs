//! `stmpc family --format npz`: the family computed as `stmpc family` does, checkpointed
//! in binary ([`BinaryCheckpoint`]) and written as the compact NumPy file
//! ([`stmpc_engine::stored::npz`]) instead of JSON.

use crate::commands::Global;
use crate::output::checkpoint::{write_atomic, BinaryCheckpoint, NPZ_FILE, REJECTED_NPZ_FILE};
use crate::scenario::single::Run;
use crate::scenario::{limits, single};
use anyhow::{Context, Result};
use std::path::Path;
use stmpc_engine::family::FamilyStatus;
use stmpc_engine::stored::StoredController;

/// `stmpc family --format npz`: the family computed as `stmpc family` does, every set
/// checkpointed in binary (`OUT/family.partial.f64`, removed at the end; the record
/// layout is [`BinaryCheckpoint`]'s), `OUT/family.npz` written atomically
/// (`OUT/family.rejected.npz` for a family that is not nested or, with `certify`,
/// fails certification). No JSON and no figure.
pub fn family_npz(cli: &Global, system: &Path, certify: bool, out: &Path) -> Result<()> {
    let mut lim = limits::Limits::default();
    lim.apply_all(&cli.limits)?;
    let text = limits::read_input(system, &lim, limits::TOML_BYTES_PER_BYTE)?;
    let s = single::Scenario::from_toml_with(&text, &cli.limits)?;
    s.check_budget(Run::Family)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let ckpt = std::cell::RefCell::new(None);
    let d = crate::studies::design::family_with_stages(
        &s,
        &mut |_| {
            *ckpt.borrow_mut() = Some(BinaryCheckpoint::start(out)?);
            Ok(())
        },
        &mut |p| match ckpt.borrow_mut().as_mut() {
            Some(c) => c.set(p.index, [p.set, p.target]),
            None => Ok(()),
        },
        None,
    )?;
    let family_seconds = d.report.family_seconds;
    let stored = StoredController::from_designed_family(d);
    let fam = &stored.family;
    let certificate = if certify {
        Some(stored.certify(fam.tolerance())?)
    } else {
        None
    };
    let not_nested = matches!(fam.status, FamilyStatus::NotNested { .. });
    let rejected = not_nested || certificate.as_ref().is_some_and(|c| !c.certified);
    let file = out.join(if rejected {
        REJECTED_NPZ_FILE
    } else {
        NPZ_FILE
    });
    write_atomic(&file, &stored.to_npz()?)?;
    if let Some(c) = ckpt.into_inner() {
        c.finish()?;
    }
    let summary = serde_json::json!({
        "scenario": s.name, "n_sets": fam.last_index(), "status": fam.status, "nested": fam.nested,
        "family_seconds": family_seconds, "certified": certificate.as_ref().map(|c| c.certified),
        "file": file,
    });
    if cli.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: N = {} ({}), nested: {}, {:.2} ms",
            crate::output::names::terminal(&s.name),
            fam.last_index(),
            fam.status,
            fam.nested,
            1e3 * family_seconds
        );
        if let Some(c) = &certificate {
            crate::output::report::print_certificate(c);
        }
        println!("wrote {}", file.display());
    }
    if not_nested {
        anyhow::bail!(
            "the family is not nested ({}); its sets are saved for inspection in {}",
            fam.status,
            file.display()
        );
    }
    if let FamilyStatus::Failed { index, error } = &fam.status {
        anyhow::bail!(
            "the family stopped at T^{index}: {error}; the sets computed before it are saved in {}",
            file.display()
        );
    }
    if certificate.as_ref().is_some_and(|c| !c.certified) {
        anyhow::bail!(crate::studies::family::failure_summary(
            certificate.as_ref()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]
    use super::*;
    use crate::scenario::single::Scenario;
    use stmpc_engine::stored::StoredController;

    #[test]
    fn family_npz_writes_the_same_controller_as_json() {
        let dir = std::env::temp_dir().join(format!("stmpc-npz-test-{}", std::process::id()));
        let g = Global {
            quiet: true,
            json: true,
            limits: Vec::new(),
        };
        let grid = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/grid.toml");
        family_npz(&g, &grid, false, &dir).unwrap();
        let bytes = std::fs::read(dir.join("family.npz")).unwrap();
        let back = StoredController::from_npz(&bytes).unwrap();
        assert!(back.design_hash_mismatches().is_empty());
        assert!(!dir.join(BinaryCheckpoint::FILE).exists());
        let s = Scenario::from_toml(&std::fs::read_to_string(&grid).unwrap()).unwrap();
        let local =
            crate::studies::design::design_with(&s, &mut |_| Ok(()), &mut |_| Ok(())).unwrap();
        assert_eq!(back.family.sets, local.ctrl.family().sets);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
