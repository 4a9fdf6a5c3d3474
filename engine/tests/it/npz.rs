//! The compact `.npz` format of a stored controller: written and read back to the same
//! controller, every `f64` of every set bit for bit, and bad archives refused by name.
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use faer::Mat;
use stmpc_engine::design::Design;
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
        .build()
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

/// A small family (the double integrator, `N = 4`): a few kB of archive, cheap to fuzz.
fn small_family() -> StoredController {
    use stmpc_engine::disturbance::Disturbance;
    let sys = stmpc_engine::LtiSystem::new(
        faer::mat![[1.0, 0.2], [0.0, 1.0]],
        faer::mat![[0.02], [0.2]],
        HPolytope::from_box(&[-10.0, -5.0], &[10.0, 5.0]).unwrap(),
        HPolytope::from_box(&[-2.0], &[2.0]).unwrap(),
        Disturbance::Box(stmpc_geometry::AxisBox::symmetric(&[0.01, 0.01]).unwrap()),
    )
    .unwrap();
    let d = Design::new(sys)
        .family(FamilySettings::fixed(4))
        .build()
        .unwrap();
    StoredController::from_designed(&d)
}

/// The members of an archive: name and bytes.
type Members = Vec<(String, Vec<u8>)>;

/// The members of an archive, by name, in order.
fn members(bytes: &[u8]) -> Members {
    let mut r = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    (0..r.len())
        .map(|i| {
            let mut f = r.by_index(i).unwrap();
            let mut v = Vec::new();
            std::io::Read::read_to_end(&mut f, &mut v).unwrap();
            (f.name().to_string(), v)
        })
        .collect()
}

/// An archive of `members` (stored, as `to_npz` writes).
fn archive(members: &[(String, Vec<u8>)]) -> Vec<u8> {
    use std::io::Write;
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, data) in members {
        w.start_file(name.as_str(), opts).unwrap();
        w.write_all(data).unwrap();
    }
    w.finish().unwrap().into_inner()
}

/// A `.npy` member with the header `header` (padded as numpy pads) and `data`.
fn npy(header: &str, data: &[u8]) -> Vec<u8> {
    let mut h = header.to_string();
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.extend_from_slice(data);
    out
}

/// `from_npz` then `to_controller`: an error or a controller, never a panic.
fn load_never_panics(bytes: &[u8]) -> Result<(), String> {
    let r = std::panic::catch_unwind(|| {
        StoredController::from_npz(bytes)
            .and_then(|s| s.to_controller().map(|_| ()))
            .map_err(|e| e.to_string())
    });
    match r {
        Ok(r) => r,
        Err(_) => panic!("from_npz or to_controller panicked"),
    }
}

#[test]
fn an_empty_last_set_or_wrong_counts_name_the_array() {
    let s = small_family();
    let good = members(&s.to_npz().unwrap());
    let with = |name: &str, data: Vec<u8>| {
        let mut m = good.clone();
        let i = m.iter().position(|(n, _)| n == name).unwrap();
        m[i].1 = data;
        archive(&m)
    };
    let offsets = |v: &[i64]| {
        npy(
            &format!(
                "{{'descr': '<i8', 'fortran_order': False, 'shape': ({},), }}",
                v.len()
            ),
            &v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<_>>(),
        )
    };
    // the last set empty: its rows given to the set before it
    let mut off: Vec<i64> = Vec::new();
    let mut acc = 0i64;
    off.push(0);
    for p in &s.family.sets {
        acc += p.n_rows() as i64;
        off.push(acc);
    }
    let k = off.len();
    off[k - 2] = off[k - 1];
    let e = load_never_panics(&with("sets_offsets.npy", offsets(&off))).unwrap_err();
    assert!(
        e.contains("sets_A[") && e.contains("(set 4)") && e.contains("0 rows"),
        "{e}"
    );
    // one target set too few: two of them merged
    let mut toff = vec![0i64];
    for p in &s.family.tilde {
        toff.push(toff[toff.len() - 1] + p.n_rows() as i64);
    }
    toff.remove(1);
    let e = load_never_panics(&with("tilde_offsets.npy", offsets(&toff))).unwrap_err();
    assert!(
        e.contains("tilde_offsets") && e.contains("3 target sets for 5 sets"),
        "{e}"
    );
    // no sets at all
    let e = load_never_panics(&with("sets_offsets.npy", offsets(&[0]))).unwrap_err();
    assert!(e.contains("sets_offsets: 1 entries"), "{e}");
    // a member declaring more data than it holds, and a dtype of another width
    let e = load_never_panics(&with(
        "x_eq.npy",
        npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000,), }",
            &[0; 16],
        ),
    ))
    .unwrap_err();
    assert!(e.contains("x_eq.npy: 16 data bytes"), "{e}");
    let e = load_never_panics(&with(
        "K.npy",
        npy(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 2), }",
            &[0; 8],
        ),
    ))
    .unwrap_err();
    assert!(e.contains("K.npy: dtype not <f8"), "{e}");
    let e = load_never_panics(&with(
        "A.npy",
        npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (0, 0), }",
            &[],
        ),
    ))
    .unwrap_err();
    assert!(e.contains("A: 0 rows"), "{e}");
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    /// `cases` from a fixed seed; `STMPC_FUZZ_CASES` and `STMPC_PROPTEST_SEED` override
    /// (a long run: `STMPC_FUZZ_CASES=100000 cargo test --release -p stmpc-engine --test
    /// it npz::fuzz`).
    fn config(cases: u32) -> ProptestConfig {
        let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
        ProptestConfig {
            cases: env("STMPC_FUZZ_CASES").map_or(cases, |c| c as u32),
            rng_seed: proptest::test_runner::RngSeed::Fixed(
                env("STMPC_PROPTEST_SEED").unwrap_or(0x0e2),
            ),
            failure_persistence: None,
            ..ProptestConfig::default()
        }
    }

    fn valid() -> &'static (Vec<u8>, Members) {
        static V: std::sync::OnceLock<(Vec<u8>, Members)> = std::sync::OnceLock::new();
        V.get_or_init(|| {
            let b = small_family().to_npz().unwrap();
            let m = members(&b);
            (b, m)
        })
    }

    /// A header of an arbitrary dtype and shape for one member.
    fn header() -> impl Strategy<Value = String> {
        let descr = prop::sample::select(vec!["<f8", "<i8", "|u1", "<f4", ">f8", "<c16", "O"]);
        let dim = prop_oneof![
            0usize..6,
            Just(usize::MAX),
            Just(1usize << 31),
            Just((1usize << 61) + 1)
        ];
        let shape = prop::collection::vec(dim, 0..4);
        (descr, shape, any::<bool>()).prop_map(|(d, s, fortran)| {
            let dims: Vec<String> = s.iter().map(|v| v.to_string()).collect();
            let shape = match dims.len() {
                1 => format!("({},)", dims[0]),
                _ => format!("({})", dims.join(", ")),
            };
            let f = if fortran { "True" } else { "False" };
            format!("{{'descr': '{d}', 'fortran_order': {f}, 'shape': {shape}, }}")
        })
    }

    proptest! {
        #![proptest_config(config(256))]

        /// A valid archive cut anywhere is an error, never a panic.
        #[test]
        fn truncated_archives_are_errors(cut in 0usize..100_000) {
            let (b, _) = valid();
            let cut = cut % b.len();
            prop_assert!(load_never_panics(&b[..cut]).is_err());
        }

        /// A valid archive with bytes replaced loads or is an error, never a panic.
        #[test]
        fn flipped_bytes_never_panic(flips in prop::collection::vec((0usize..100_000, any::<u8>()), 1..8)) {
            let (b, _) = valid();
            let mut b = b.clone();
            for (pos, v) in flips {
                let p = pos % b.len();
                b[p] ^= v | 1;
            }
            let _ = load_never_panics(&b);
        }

        /// One member replaced by an array of an arbitrary dtype and shape, with data
        /// of an arbitrary length (short, long or matching): an error, never a panic.
        #[test]
        fn wrong_shapes_and_dtypes_are_errors(
            which in 0usize..64, header in header(), len in 0usize..256, keep_data in any::<bool>(),
        ) {
            let (_, m) = valid();
            let mut m = m.clone();
            let i = which % m.len();
            let old = m[i].1.clone();
            let data = if keep_data {
                let start = 10 + u16::from_le_bytes([old[8], old[9]]) as usize;
                old[start..].to_vec()
            } else {
                vec![0x3f; len]
            };
            m[i].1 = npy(&header, &data);
            let r = load_never_panics(&archive(&m));
            // only a header equal to the original's can load (the same array again)
            if r.is_ok() {
                let start = 10 + u16::from_le_bytes([old[8], old[9]]) as usize;
                let original = std::str::from_utf8(&old[10..start]).unwrap().trim_end();
                prop_assert!(original.starts_with(header.as_str()) || keep_data, "{header} loaded");
            }
        }

        /// A member dropped or duplicated under another name: an error naming it.
        #[test]
        fn missing_members_are_errors(which in 0usize..64) {
            let (_, m) = valid();
            let mut m = m.clone();
            let i = which % m.len();
            let (name, _) = m.remove(i);
            let e = load_never_panics(&archive(&m)).unwrap_err();
            let stem = name.trim_end_matches(".npy");
            prop_assert!(e.contains(&format!("{stem}: missing")), "{name}: {e}");
        }
    }
}
