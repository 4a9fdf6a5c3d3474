//! The compact format of a stored controller: a NumPy `.npz` archive (a zip of `.npy`
//! arrays, stored without compression), which `numpy.load` reads with no custom code.
//!
//! ## Entry points
//! [`StoredController::to_npz`] → bytes; [`StoredController::from_npz`] → the same
//! controller, bit for bit (the arrays hold the `f64`s themselves, little-endian).
//!
//! ## Layout (all arrays C order, `<f8` unless said otherwise)
//! | array | shape | what |
//! |---|---|---|
//! | `npz_version` | `(1,)` `<i8` | [`NPZ_VERSION`] |
//! | `A`, `B` | `(n, n)`, `(n, m)` | the system |
//! | `K` | `(m, n)` | the terminal gain |
//! | `x_eq`, `u_eq` | `(n,)`, `(m,)` | the equilibrium |
//! | `X_A`, `X_b`, `U_A`, `U_b` | `(r, n)`, `(r,)`, `(r, m)`, `(r,)` | state and input constraints |
//! | `sets_A`, `sets_b` | `(R, n)`, `(R,)` | the rows of `T⁰ … Tᴺ`, one set after the other |
//! | `sets_offsets` | `(N + 2,)` `<i8` | set `l` is rows `sets_offsets[l] : sets_offsets[l + 1]` |
//! | `targets_A`, `targets_b`, `targets_offsets` (read also as `tilde_*`) | `(R̃, n)`, `(R̃,)`, `(N + 1,)` | `T̃⁰ … T̃ᴺ⁻¹` likewise |
//! | `seconds` | `(N + 1,)` | seconds spent on each set |
//! | `metadata` | `(k,)` `<u1` | UTF-8 JSON of everything else (the stored file with the arrays above removed): `D`, `T_s`, cost, terminal, status, design settings, engine version, design hash |
//!
//! In Python: `z = numpy.load("family.npz"); o = z["sets_offsets"]`; then set `l` is
//! `A = z["sets_A"][o[l]:o[l+1]]`, `b = z["sets_b"][o[l]:o[l+1]]`, and
//! `json.loads(bytes(z["metadata"]))` gives the rest.

use super::StoredController;
use crate::family::Family;
use crate::system::LtiSystemJson;
use crate::{EngineError, Result};
use std::collections::BTreeMap;
use std::io::{Cursor, Read, Write};
use stmpc_geometry::HPolytope;

/// Layout version of the archive (the `npz_version` array).
pub const NPZ_VERSION: i64 = 1;

/// The largest archive [`StoredController::from_npz`] reads, and the largest array in it.
pub const MAX_NPZ_BYTES: u64 = 1 << 32;

fn err(what: &str, msg: impl std::fmt::Display) -> EngineError {
    EngineError::Format(format!("npz: {what}: {msg}"))
}

/// One array: its dtype and shape, the values as raw little-endian bytes.
#[derive(Debug)]
struct Array {
    descr: &'static str,
    shape: Vec<usize>,
    data: Vec<u8>,
}

impl Array {
    fn f64s(shape: Vec<usize>, v: impl IntoIterator<Item = f64>) -> Array {
        let mut data = Vec::with_capacity(8 * shape.iter().product::<usize>());
        for x in v {
            data.extend_from_slice(&x.to_le_bytes());
        }
        Array {
            descr: "<f8",
            shape,
            data,
        }
    }
    fn i64s(v: &[i64]) -> Array {
        Array {
            descr: "<i8",
            shape: vec![v.len()],
            data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }
    fn rows(r: &[Vec<f64>], cols: usize) -> Array {
        Array::f64s(vec![r.len(), cols], r.iter().flatten().copied())
    }

    /// The `.npy` file (format 1.0, header padded to 64 bytes).
    fn npy(&self) -> Vec<u8> {
        let shape = match self.shape.as_slice() {
            [d] => format!("({d},)"),
            s => format!(
                "({})",
                s.iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let mut header = format!(
            "{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}",
            self.descr
        );
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + self.data.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        // the header is < 64 KiB: a handful of short fields
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(&self.data);
        out
    }
}

/// Parses a `.npy` file of this module's dtypes.
fn parse_npy(name: &str, bytes: &[u8]) -> Result<Array> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(err(name, "not a .npy file (magic)"));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(err(name, format!(".npy version {v} not supported"))),
    };
    let header = bytes
        .get(start..start + len)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| err(name, "truncated or non-UTF-8 header"))?;
    let descr = ["<f8", "<i8", "|u1"]
        .into_iter()
        .find(|d| header.contains(&format!("'descr': '{d}'")))
        .ok_or_else(|| err(name, format!("dtype not <f8, <i8 or |u1 in {header:?}")))?;
    if !header.contains("'fortran_order': False") {
        return Err(err(name, "fortran_order must be False"));
    }
    let shape = header
        .split_once("'shape': (")
        .and_then(|(_, r)| r.split_once(')'))
        .ok_or_else(|| err(name, "no shape in the header"))?
        .0
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|e| err(name, format!("shape {s:?}: {e}")))
        })
        .collect::<Result<Vec<_>>>()?;
    let width = if descr == "|u1" { 1 } else { 8 };
    let count = shape
        .iter()
        .try_fold(width, |acc: usize, d| acc.checked_mul(*d))
        .ok_or_else(|| err(name, "shape overflows"))?;
    let data = &bytes[start + len..];
    if data.len() != count {
        return Err(err(
            name,
            format!(
                "{} data bytes, the shape {shape:?} needs {count}",
                data.len()
            ),
        ));
    }
    Ok(Array {
        descr,
        shape,
        data: data.to_vec(),
    })
}

/// The arrays of an archive by name (without `.npy`).
struct Arrays(BTreeMap<String, Array>);

impl Arrays {
    fn get(&self, name: &str, descr: &str, dims: usize) -> Result<&Array> {
        let a = self
            .0
            .get(name)
            .ok_or_else(|| err(name, "missing from the archive"))?;
        if a.descr != descr || a.shape.len() != dims {
            return Err(err(
                name,
                format!(
                    "expected {dims}-D {descr}, found {}-D {}",
                    a.shape.len(),
                    a.descr
                ),
            ));
        }
        Ok(a)
    }
    fn f64s(&self, name: &str, dims: usize) -> Result<(Vec<usize>, Vec<f64>)> {
        let a = self.get(name, "<f8", dims)?;
        let v = a
            .data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect();
        Ok((a.shape.clone(), v))
    }
    fn vector(&self, name: &str, len: usize) -> Result<Vec<f64>> {
        let (shape, v) = self.f64s(name, 1)?;
        if shape[0] != len {
            return Err(err(name, format!("length {} ≠ {len}", shape[0])));
        }
        Ok(v)
    }
    fn matrix(&self, name: &str, cols: Option<usize>) -> Result<Vec<Vec<f64>>> {
        let (shape, v) = self.f64s(name, 2)?;
        if cols.is_some_and(|c| c != shape[1]) {
            return Err(err(
                name,
                format!("{} columns, expected {cols:?}", shape[1]),
            ));
        }
        Ok(v.chunks(shape[1].max(1))
            .take(shape[0])
            .map(<[f64]>::to_vec)
            .collect())
    }
    fn i64s(&self, name: &str) -> Result<Vec<i64>> {
        let a = self.get(name, "<i8", 1)?;
        Ok(a.data
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect())
    }
    fn polytope(&self, prefix: &str, n: usize) -> Result<HPolytope> {
        let (a, b) = (format!("{prefix}_A"), format!("{prefix}_b"));
        let (shape, rows) = self.f64s(&a, 2)?;
        let rhs = self.vector(&b, shape[0])?;
        polytope(&a, n, shape, &rows, &rhs)
    }
    /// The sets of `{prefix}_A`, `{prefix}_b`, `{prefix}_offsets` (at least `min_sets`
    /// of them, each with at least `n + 1` rows: fewer bound no set in `n` dimensions).
    fn sets(&self, prefix: &str, n: usize, min_sets: usize) -> Result<Vec<HPolytope>> {
        let a_name = format!("{prefix}_A");
        let (shape, rows) = self.f64s(&a_name, 2)?;
        let b = self.vector(&format!("{prefix}_b"), shape[0])?;
        let off_name = format!("{prefix}_offsets");
        let off = self.i64s(&off_name)?;
        if off.len() < min_sets + 1 {
            return Err(err(
                &off_name,
                format!(
                    "{} entries: {min_sets} or more sets need at least {}",
                    off.len(),
                    min_sets + 1
                ),
            ));
        }
        let mut sets = Vec::with_capacity(off.len().saturating_sub(1));
        for (l, w) in off.windows(2).enumerate() {
            let (lo, hi) = (w[0], w[1]);
            if lo < 0 || hi < lo || hi as usize > shape[0] {
                return Err(err(
                    &off_name,
                    format!("[{l}..{}] = {lo}..{hi} not within 0..{}", l + 1, shape[0]),
                ));
            }
            let (lo, hi) = (lo as usize, hi as usize);
            let what = format!("{a_name}[{lo}:{hi}] (set {l})");
            if hi - lo < n + 1 {
                return Err(err(
                    &what,
                    format!(
                        "{} rows: a bounded set in n = {n} dimensions has at least {}",
                        hi - lo,
                        n + 1
                    ),
                ));
            }
            sets.push(polytope(
                &what,
                n,
                vec![hi - lo, shape[1]],
                &rows[lo * shape[1]..hi * shape[1]],
                &b[lo..hi],
            )?);
        }
        if off.first().is_some_and(|o| *o != 0)
            || off.last().is_some_and(|o| *o as usize != shape[0])
        {
            return Err(err(&off_name, "must start at 0 and end at the row count"));
        }
        Ok(sets)
    }
}

/// A polytope from stored rows (unit rows are kept bit-exact by
/// [`HPolytope::from_fn`]).
fn polytope(what: &str, n: usize, shape: Vec<usize>, rows: &[f64], b: &[f64]) -> Result<HPolytope> {
    if shape[1] != n {
        return Err(err(what, format!("{} columns ≠ n = {n}", shape[1])));
    }
    HPolytope::from_fn(n, shape[0], |i, j| rows[i * n + j], b).map_err(|e| err(what, e))
}

fn polytope_arrays(p: &HPolytope) -> (Array, Array) {
    (
        Array::f64s(vec![p.n_rows(), p.dim()], p.rows_flat().iter().copied()),
        Array::f64s(vec![p.n_rows()], p.b().iter().copied()),
    )
}

/// Stacked rows and offsets of a list of sets.
fn stacked(sets: &[HPolytope], n: usize) -> [Array; 3] {
    let mut off = vec![0i64];
    for s in sets {
        off.push(off[off.len() - 1] + s.n_rows() as i64);
    }
    let rows = off[off.len() - 1] as usize;
    [
        Array::f64s(
            vec![rows, n],
            sets.iter().flat_map(|s| s.rows_flat().iter().copied()),
        ),
        Array::f64s(vec![rows], sets.iter().flat_map(|s| s.b().iter().copied())),
        Array::i64s(&off),
    ]
}

impl StoredController {
    /// The controller as a `.npz` archive (module [`npz`](self) docs for the layout).
    ///
    /// # Errors
    /// [`EngineError::Format`] if the zip cannot be written (e.g. over 4 GiB).
    pub fn to_npz(&self) -> Result<Vec<u8>> {
        let n = self.system.a.len();
        let m = self.system.b.first().map_or(0, Vec::len);
        // the metadata: everything but the arrays (the sets are not copied)
        let (fam, targets, seconds) = (
            &self.family.sets,
            &self.family.targets,
            &self.family.seconds,
        );
        let f = &self.family;
        let meta = StoredController {
            engine_version: self.engine_version.clone(),
            format_version: self.format_version,
            system: LtiSystemJson {
                a: Vec::new(),
                b: Vec::new(),
                ..self.system.clone()
            },
            k: Vec::new(),
            x_eq: Vec::new(),
            u_eq: Vec::new(),
            cost: self.cost,
            terminal: self.terminal.clone(),
            family: Family {
                sets: Vec::new(),
                targets: Vec::new(),
                status: f.status.clone(),
                nested: f.nested,
                method: f.method,
                seconds: Vec::new(),
                numerics: f.numerics,
                lifted_from: f.lifted_from,
                inner: f.inner.clone(),
            },
            design_settings: self.design_settings.clone(),
            design_hash: self.design_hash.clone(),
            certificate: self.certificate.clone(),
        };
        let meta_json = serde_json::to_vec(&meta).map_err(|e| err("metadata", e))?;
        let (xa, xb) = polytope_arrays(&self.system.x);
        let (ua, ub) = polytope_arrays(&self.system.u);
        let [sa, sb, so] = stacked(fam, n);
        let [ta, tb, to] = stacked(targets, n);
        let arrays = [
            ("npz_version", Array::i64s(&[NPZ_VERSION])),
            ("A", Array::rows(&self.system.a, n)),
            ("B", Array::rows(&self.system.b, m)),
            ("K", Array::rows(&self.k, n)),
            ("x_eq", Array::f64s(vec![n], self.x_eq.iter().copied())),
            ("u_eq", Array::f64s(vec![m], self.u_eq.iter().copied())),
            ("X_A", xa),
            ("X_b", xb),
            ("U_A", ua),
            ("U_b", ub),
            ("sets_A", sa),
            ("sets_b", sb),
            ("sets_offsets", so),
            ("targets_A", ta),
            ("targets_b", tb),
            ("targets_offsets", to),
            (
                "seconds",
                Array::f64s(vec![seconds.len()], seconds.iter().copied()),
            ),
            (
                "metadata",
                Array {
                    descr: "|u1",
                    shape: vec![meta_json.len()],
                    data: meta_json,
                },
            ),
        ];
        let bytes: usize = arrays.iter().map(|(_, a)| a.data.len() + 256).sum();
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::with_capacity(bytes + 4096)));
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        for (name, a) in arrays {
            let file = format!("{name}.npy");
            zip.start_file(file.as_str(), opts)
                .map_err(|e| err(&file, e))?;
            zip.write_all(&a.npy()).map_err(|e| err(&file, e))?;
        }
        Ok(zip.finish().map_err(|e| err("zip", e))?.into_inner())
    }

    /// Reads an archive written by [`StoredController::to_npz`].
    ///
    /// Every array is checked before it is used: its dtype, its number of dimensions and
    /// its shape against `n` and `m` (from `A` and `B`), its data length against the
    /// shape its header declares, the offsets against the row counts (each set with at
    /// least `n + 1` rows, one target set fewer than sets), and no member larger than
    /// the archive; the memory used is a small multiple of the archive's size.
    ///
    /// # Errors
    /// [`EngineError::Format`] naming the array: not a zip, a missing array, a wrong
    /// dtype or shape, a truncated member, offsets out of range, a set with too few
    /// rows, non-finite rows, bad metadata JSON.
    pub fn from_npz(bytes: &[u8]) -> Result<Self> {
        let arrays = read_arrays(bytes)?;
        let version = arrays.i64s("npz_version")?;
        if version != [NPZ_VERSION] {
            return Err(err(
                "npz_version",
                format!("{version:?} (this reader knows [{NPZ_VERSION}])"),
            ));
        }
        let meta = &arrays.get("metadata", "|u1", 1)?.data;
        let mut s: StoredController =
            serde_json::from_slice(meta).map_err(|e| err("metadata", e))?;
        let n = arrays.get("A", "<f8", 2)?.shape[0];
        if n == 0 {
            return Err(err("A", "0 rows: the system needs at least one state"));
        }
        s.system.a = arrays.matrix("A", Some(n))?;
        s.system.b = arrays.matrix("B", None)?;
        let m = arrays.get("B", "<f8", 2)?.shape[1];
        if s.system.b.len() != n {
            return Err(err("B", format!("{} rows ≠ n = {n}", s.system.b.len())));
        }
        if m == 0 {
            return Err(err("B", "0 columns: the system needs at least one input"));
        }
        s.k = arrays.matrix("K", Some(n))?;
        s.x_eq = arrays.vector("x_eq", n)?;
        s.u_eq = arrays.vector("u_eq", m)?;
        s.system.x = arrays.polytope("X", n)?;
        s.system.u = arrays.polytope("U", m)?;
        s.family.sets = arrays.sets("sets", n, 1)?;
        // the targets' former name, in archives written before the rename
        let targets = if arrays.0.contains_key("targets_A") || !arrays.0.contains_key("tilde_A") {
            "targets"
        } else {
            "tilde"
        };
        s.family.targets = arrays.sets(targets, n, 0)?;
        if s.family.targets.len() + 1 != s.family.sets.len() {
            return Err(err(
                &format!("{targets}_offsets"),
                format!(
                    "{} target sets for {} sets in sets_offsets (need one fewer)",
                    s.family.targets.len(),
                    s.family.sets.len()
                ),
            ));
        }
        s.family.seconds = arrays.vector("seconds", s.family.sets.len())?;
        Ok(s)
    }
}

/// The `.npy` members of a zip archive.
fn read_arrays(bytes: &[u8]) -> Result<Arrays> {
    if bytes.len() as u64 > MAX_NPZ_BYTES {
        return Err(err(
            "archive",
            format!("{} bytes > {MAX_NPZ_BYTES}", bytes.len()),
        ));
    }
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| err("archive", e))?;
    let mut out = BTreeMap::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).map_err(|e| err("archive", e))?;
        let name = f.name().to_string();
        let Some(stem) = name.strip_suffix(".npy") else {
            continue;
        };
        // stored members (the only method this reader has) are no larger than the
        // archive: a declared size beyond it is a lie, and no read goes past it
        let cap = bytes.len() as u64;
        if f.size() > cap {
            return Err(err(
                &name,
                format!(
                    "declares {} bytes, more than the whole archive ({cap} bytes)",
                    f.size()
                ),
            ));
        }
        let mut buf = Vec::with_capacity(f.size() as usize);
        f.by_ref()
            .take(cap + 1)
            .read_to_end(&mut buf)
            .map_err(|e| err(&name, e))?;
        if buf.len() as u64 > cap {
            return Err(err(&name, "more data than the whole archive"));
        }
        out.insert(stem.to_string(), parse_npy(&name, &buf)?);
    }
    Ok(Arrays(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_padded_and_parses_back() {
        let a = Array::f64s(vec![2, 3], [1.0, -0.0, f64::MIN_POSITIVE, 4.0, 5.0, 6.5]);
        let bytes = a.npy();
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        let back = parse_npy("t", &bytes).unwrap();
        assert_eq!(back.shape, vec![2, 3]);
        assert_eq!(back.data, a.data);
        let one = Array::i64s(&[7]).npy();
        assert!(std::str::from_utf8(&one[10..])
            .unwrap()
            .contains("'shape': (1,)"));
    }

    #[test]
    fn bad_archives_are_format_errors() {
        let e = StoredController::from_npz(b"not a zip").unwrap_err();
        assert!(e.to_string().contains("npz: archive"), "{e}");
        let e = parse_npy("x.npy", b"\x93NUMPY\x01\x00\x10\x00{'descr': '<f4'}").unwrap_err();
        assert!(e.to_string().contains("x.npy"), "{e}");
        // the data shorter than the shape
        let mut short = Array::f64s(vec![4], [1.0; 4]).npy();
        short.truncate(short.len() - 8);
        let e = parse_npy("s.npy", &short).unwrap_err();
        assert!(e.to_string().contains("24 data bytes"), "{e}");
    }
}
