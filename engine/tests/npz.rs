//! The compact `.npz` format of a stored controller: written and read back to the same
//! controller, every `f64` of every set bit for bit, and bad archives refused by name.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use stmpc_engine::design::{Design, NoProgress};
use stmpc_engine::family::FamilySettings;
use stmpc_engine::stored::StoredController;
use stmpc_geometry::HPolytope;

/// The grid generator of the README at 0.1 × the seed's disturbance, to convergence.
fn grid_family() -> StoredController {
    let sys = stmpc_engine::seed::grid_generator(0.1)
        .unwrap()
        .with_state_constraints(HPolytope::from_box(&[-200.0, -60.0], &[200.0, 60.0]).unwrap())
        .unwrap();
    let d = Design::new(sys)
        .lqr(Mat::identity(2, 2), Mat::identity(1, 1))
        .require(HPolytope::from_box(&[-200.0, -0.8], &[200.0, 0.8]).unwrap())
        .family(FamilySettings::fixed(400))
        .build(&mut NoProgress)
        .unwrap();
    StoredController::from_designed(&d)
}

fn bits(p: &HPolytope) -> (Vec<u64>, Vec<u64>) {
    (
        p.rows_flat().iter().map(|v| v.to_bits()).collect(),
        p.b().iter().map(|v| v.to_bits()).collect(),
    )
}

#[test]
fn npz_round_trip_is_bit_exact() {
    let s = grid_family();
    assert!(s.family.sets.len() > 100, "{}", s.family.sets.len());
    let bytes = s.to_npz().unwrap();
    let back = StoredController::from_npz(&bytes).unwrap();
    assert_eq!(back.family.sets.len(), s.family.sets.len());
    assert_eq!(back.family.tilde.len(), s.family.tilde.len());
    for (a, b) in s.family.sets.iter().zip(&back.family.sets) {
        assert_eq!(bits(a), bits(b));
    }
    for (a, b) in s.family.tilde.iter().zip(&back.family.tilde) {
        assert_eq!(bits(a), bits(b));
    }
    let k_bits =
        |s: &StoredController| -> Vec<u64> { s.k.iter().flatten().map(|v| v.to_bits()).collect() };
    assert_eq!(k_bits(&s), k_bits(&back));
    assert_eq!(back, s);
    // the hash still verifies and the controller loads (certification is
    // `StoredController::certify`'s own test: the sets are the same bits)
    assert!(back.design_hash_mismatches().is_empty());
    assert_eq!(
        back.to_controller().unwrap().family(),
        s.to_controller().unwrap().family()
    );
    // and it is much smaller than the JSON
    let json = s.to_json_string().unwrap();
    assert!(
        bytes.len() < json.len(),
        "{} vs {}",
        bytes.len(),
        json.len()
    );
}

#[test]
fn damaged_archives_name_the_array() {
    let s = grid_family();
    let bytes = s.to_npz().unwrap();
    // a truncated archive is not a zip any more
    let e = StoredController::from_npz(&bytes[..bytes.len() / 2]).unwrap_err();
    assert!(e.to_string().starts_with("family file: npz: "), "{e}");
    // an archive without the sets
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let mut r = zip::ZipArchive::new(std::io::Cursor::new(&bytes[..])).unwrap();
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for i in 0..r.len() {
        let mut f = r.by_index(i).unwrap();
        if f.name() == "sets_offsets.npy" {
            continue;
        }
        let name = f.name().to_string();
        w.start_file(name, opts).unwrap();
        std::io::copy(&mut f, &mut w).unwrap();
    }
    let partial = w.finish().unwrap().into_inner();
    let e = StoredController::from_npz(&partial).unwrap_err();
    assert_eq!(
        e.to_string(),
        "family file: npz: sets_offsets: missing from the archive"
    );
}
