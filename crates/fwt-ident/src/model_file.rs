//! The project's own model file: JSON, self-describing, lossless (numbers printed with 17
//! significant digits by serde_json), and able to hold D, the time advance and the names.
//!
//! ```json
//! {
//!   "format": "fwt-ident-statespace-1",
//!   "description": "free text",
//!   "time_advance_s": 12.0,
//!   "input_names": ["WaveElev0"], "output_names": ["FSurge", ...],
//!   "a": [[...], ...], "b": [[...]], "c": [[...]], "d": [[...]]
//! }
//! ```
//! Matrices are lists of rows. Units: SI, those of the model's inputs and outputs; for a
//! radiation model y = +Fr (thesis Eq. 2.2; the force on the body is −y), see [`StateSpace`].

use crate::error::{IdentError, Result};
use crate::statespace::StateSpace;
use faer::Mat;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Tag written in every file, checked on reading.
pub const FORMAT_TAG: &str = "fwt-ident-statespace-1";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    time_advance_s: f64,
    #[serde(default)]
    input_names: Vec<String>,
    #[serde(default)]
    output_names: Vec<String>,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn from_rows(r: &[Vec<f64>], ncols_if_empty: usize, name: &str) -> Result<Mat<f64>> {
    let ncols = r.first().map_or(ncols_if_empty, Vec::len);
    if r.iter().any(|row| row.len() != ncols) {
        return Err(IdentError::Dimension(format!(
            "matrix {name}: rows of different lengths"
        )));
    }
    Ok(Mat::from_fn(r.len(), ncols, |i, j| r[i][j]))
}

/// Writes `model` as a project JSON model file.
pub fn write_model_json(
    path: impl AsRef<Path>,
    model: &StateSpace,
    description: &str,
) -> Result<()> {
    let path = path.as_ref();
    let f = ModelFile {
        format: FORMAT_TAG.into(),
        description: description.into(),
        time_advance_s: model.time_advance,
        input_names: model.input_names.clone(),
        output_names: model.output_names.clone(),
        a: rows(&model.a),
        b: rows(&model.b),
        c: rows(&model.c),
        d: rows(&model.d),
    };
    let text =
        serde_json::to_string_pretty(&f).map_err(|e| IdentError::InvalidInput(e.to_string()))?;
    std::fs::write(path, text).map_err(|source| IdentError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads a project JSON model file.
pub fn read_model_json(path: impl AsRef<Path>) -> Result<StateSpace> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| IdentError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let f: ModelFile = serde_json::from_str(&text).map_err(|e| IdentError::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        expected: "a fwt-ident JSON model (format, a, b, c, d, ...)".into(),
        found: e.to_string(),
    })?;
    if f.format != FORMAT_TAG {
        return Err(IdentError::Parse {
            path: path.to_path_buf(),
            line: 1,
            expected: format!("format \"{FORMAT_TAG}\""),
            found: f.format,
        });
    }
    let n = f.a.len();
    let a = from_rows(&f.a, n, "a")?;
    let b = from_rows(&f.b, 0, "b")?;
    let c = from_rows(&f.c, n, "c")?;
    let d = from_rows(&f.d, b.ncols(), "d")?;
    StateSpace::new(a, b, c, d)
        .map_err(|e| IdentError::InvalidInput(format!("{}: {e}", path.display())))?
        .with_time_advance(f.time_advance_s)
        .with_names(f.input_names, f.output_names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip_is_exact() {
        let a = Mat::<f64>::from_fn(3, 3, |i, j| {
            if i == j {
                -1.0 / (i as f64 + 3.0)
            } else {
                0.1 * j as f64
            }
        });
        let b = Mat::<f64>::from_fn(3, 2, |i, j| (i * 2 + j) as f64 * std::f64::consts::PI);
        let c = Mat::<f64>::from_fn(2, 3, |i, j| 1e7 / (1.0 + i as f64 + j as f64));
        let d = Mat::<f64>::from_fn(2, 2, |i, j| (i as f64 - j as f64) / 7.0);
        let m = StateSpace::new(a, b, c, d).unwrap().with_time_advance(3.25);
        let p = std::env::temp_dir().join(format!("fwt_ident_json_{}.json", std::process::id()));
        write_model_json(&p, &m, "round trip").unwrap();
        let r = read_model_json(&p).unwrap();
        assert_eq!(r.time_advance, 3.25);
        for (x, y) in [(&m.a, &r.a), (&m.b, &r.b), (&m.c, &r.c), (&m.d, &r.d)] {
            assert_eq!(x.nrows(), y.nrows());
            for i in 0..x.nrows() {
                for j in 0..x.ncols() {
                    assert_eq!(x[(i, j)], y[(i, j)]);
                }
            }
        }
    }
}
