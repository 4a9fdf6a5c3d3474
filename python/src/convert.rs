//! NumPy arrays in and out: every array argument is read as `float64` (lists and other
//! real dtypes are converted, as `numpy.asarray(x, dtype=float)` would; complex input is
//! refused, naming the argument, where NumPy would drop the imaginary part with a
//! `ComplexWarning`; a scalar is a vector of length 1 or a 1 × 1 matrix), checked for
//! shape and finiteness, and every array returned is a fresh `float64` array.

use crate::errors::value;
use faer::Mat;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayLike1,
    PyArrayLike2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyComplex;

/// `x` as NumPy reads it, refused when complex or text: an array is checked by its dtype, a
/// Python `complex` is refused, anything else goes through `numpy.asarray` first (left
/// as it is when NumPy cannot read it, for the caller's message).
pub fn real<'py>(what: &str, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let complex = || {
        value(
            what,
            "complex values are not accepted (pass the real part, e.g. `x.real`, when the \
             imaginary part is zero)",
        )
    };
    if x.is_instance_of::<PyComplex>() {
        return Err(complex());
    }
    let arr = if x.is_instance_of::<PyUntypedArray>() {
        x.clone()
    } else {
        let asarray = x.py().import(pyo3::intern!(x.py(), "numpy"))?;
        match asarray.call_method1(pyo3::intern!(x.py(), "asarray"), (x,)) {
            Ok(a) => a,
            Err(_) => return Ok(x.clone()),
        }
    };
    match arr.cast::<PyUntypedArray>().map(|a| a.dtype().kind()) {
        Ok(b'c') => Err(complex()),
        Ok(b'U' | b'S') => Err(value(what, "expected numbers, got strings")),
        _ => Ok(arr),
    }
}

/// The value of a 0-d array (a scalar read by [`real`]), if `x` is one.
fn scalar(x: &Bound<'_, PyAny>) -> Option<f64> {
    let a = x.cast::<PyUntypedArray>().ok()?;
    if a.ndim() != 0 {
        return None;
    }
    x.extract::<f64>().ok()
}

/// A vector argument (1-D, a 2-D array with one row or column, or a scalar: length 1),
/// real and finite.
pub fn vector(what: &str, x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    // the common case first: a contiguous float64 array, copied as a slice
    if let Ok(a) = x.cast::<PyArray1<f64>>() {
        if let Ok(v) = a.to_vec() {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(value(what, format!("entry {i} is {}", v[i])));
            }
            return Ok(v);
        }
    }
    let x = &real(what, x)?;
    let v: Vec<f64> = if let Some(s) = scalar(x) {
        vec![s]
    } else if let Ok(a) = x.extract::<PyArrayLike1<'_, f64, AllowTypeChange>>() {
        a.as_array().iter().copied().collect()
    } else if let Ok(a) = x.extract::<PyArrayLike2<'_, f64, AllowTypeChange>>() {
        let a = a.as_array();
        if a.nrows() != 1 && a.ncols() != 1 {
            return Err(value(
                what,
                format!(
                    "expected a vector, got shape ({}, {})",
                    a.nrows(),
                    a.ncols()
                ),
            ));
        }
        a.iter().copied().collect()
    } else {
        return Err(value(what, "expected a vector of numbers"));
    };
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(value(what, format!("entry {i} is {}", v[i])));
    }
    Ok(v)
}

/// A vector argument of length `n` (as [`vector`]; another length is an error naming it).
pub fn vector_of(what: &str, x: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let v = vector(what, x)?;
    if v.len() != n {
        return Err(value(what, format!("expected length {n}, got {}", v.len())));
    }
    Ok(v)
}

/// A matrix argument (2-D; a 1-D array is one row, a scalar is 1 × 1), real and finite,
/// as rows.
pub fn rows(what: &str, x: &Bound<'_, PyAny>) -> PyResult<Vec<Vec<f64>>> {
    let x = &real(what, x)?;
    let r: Vec<Vec<f64>> = if let Some(s) = scalar(x) {
        vec![vec![s]]
    } else if let Ok(a) = x.extract::<PyArrayLike2<'_, f64, AllowTypeChange>>() {
        a.as_array()
            .rows()
            .into_iter()
            .map(|r| r.to_vec())
            .collect()
    } else if let Ok(a) = x.extract::<PyArrayLike1<'_, f64, AllowTypeChange>>() {
        vec![a.as_array().to_vec()]
    } else {
        return Err(value(what, "expected a 2-D array of numbers"));
    };
    for (i, row) in r.iter().enumerate() {
        if let Some(j) = row.iter().position(|x| !x.is_finite()) {
            return Err(value(what, format!("entry [{i}, {j}] is {}", row[j])));
        }
    }
    Ok(r)
}

/// A matrix argument with a required shape (`None` leaves that side free).
pub fn matrix(
    what: &str,
    x: &Bound<'_, PyAny>,
    shape: (Option<usize>, Option<usize>),
) -> PyResult<Mat<f64>> {
    let r = rows(what, x)?;
    let (nr, nc) = (r.len(), r.first().map_or(0, Vec::len));
    let ok = shape.0.is_none_or(|s| s == nr) && shape.1.is_none_or(|s| s == nc);
    if !ok || nr == 0 || nc == 0 {
        let want = |s: Option<usize>| s.map_or("any".to_string(), |s| s.to_string());
        return Err(value(
            what,
            format!(
                "expected shape ({}, {}), got ({nr}, {nc})",
                want(shape.0),
                want(shape.1)
            ),
        ));
    }
    Ok(Mat::from_fn(nr, nc, |i, j| r[i][j]))
}

/// A fresh 1-D array.
pub fn array1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

/// A fresh `(rows, cols)` array from row-major data.
pub fn array2<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = ndarray::Array2::from_shape_vec((rows, cols), data)
        .map_err(|e| value("array", e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// A faer matrix as a fresh array.
pub fn mat<'py>(py: Python<'py>, m: &Mat<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let data = (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect();
    array2(py, m.nrows(), m.ncols(), data)
}

/// Rows as a fresh array (`cols` gives the shape when there are no rows).
pub fn rows_array<'py>(
    py: Python<'py>,
    r: &[Vec<f64>],
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    array2(py, r.len(), cols, r.iter().flatten().copied().collect())
}
