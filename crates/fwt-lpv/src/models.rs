//! The complete set of grid models of a rolling section: local models, their balanced and
//! basis-corrected versions, the correction report and the MAC against the reference pose;
//! saved as JSON so that a simulation does not recompute the BEM solutions.

use crate::balance::balanced_realisation;
use crate::coherence::{correct_bases, mac_against_reference};
use crate::error::{LpvError, Result};
use crate::grid::Grid;
use crate::local::{CylinderSpec, LocalModel, LocalSettings, MatrixTriple, build_local_models};
use fwt_ident::StateSpace;
use fwt_ident::modal::Mode;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One node of the correction walk, as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CorrectionRecord {
    pub pitch: f64,
    pub parent_pitch: Option<f64>,
    /// Row `i` of P has `sign[i]` in column `column[i]`.
    pub column: Vec<usize>,
    pub sign: Vec<f64>,
    pub worst_ratio: f64,
    pub ambiguous: bool,
}

/// λ∞, buoyancy moment and K55 per pitch (rad) on a wider grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WideStatics {
    pub pitches: Vec<f64>,
    /// [λ∞, Fb, K55] per pitch.
    pub values: Vec<[f64; 3]>,
}

/// Grid models of a section over pitch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridModels {
    pub description: String,
    pub spec: CylinderSpec,
    pub settings: LocalSettings,
    /// Pitch grid (rad), increasing.
    pub pitches: Vec<f64>,
    pub locals: Vec<LocalModel>,
    /// Balanced realisations after the basis correction, aligned with the model at pitch 0.
    pub balanced: Vec<MatrixTriple>,
    /// The balanced realisations before the correction (signs and order as the SVD left them).
    #[serde(default)]
    pub balanced_uncorrected: Vec<MatrixTriple>,
    pub corrections: Vec<CorrectionRecord>,
    /// λ∞, Fb and K55 on the grid the models were built on before [`GridModels::restricted`]
    /// (basis-free, so usable beyond the range kept for the state-space models).
    #[serde(default)]
    pub statics_wide: Option<WideStatics>,
    /// Smallest best-MAC of the coherent models against the reference pose (Eq. 4.45).
    pub mac: Vec<f64>,
    /// Wall time of the build (s).
    pub build_seconds: f64,
}

impl GridModels {
    /// BEM, identification, balancing, basis correction and MAC for every pitch (rad).
    pub fn build(spec: &CylinderSpec, settings: &LocalSettings, pitches: &[f64]) -> Result<Self> {
        let start = std::time::Instant::now();
        let grid = Grid::new(vec![pitches.to_vec()])?;
        let locals = build_local_models(spec, settings, pitches)?;
        let balanced = locals
            .iter()
            .map(|l| {
                let m = l.raw.to_model()?;
                balanced_realisation(&m)
                    .map(|b| b.model)
                    .map_err(|e| match e {
                        LpvError::Numerical(s) => LpvError::Numerical(format!(
                            "pitch {:.2} deg: {s}",
                            l.pitch.to_degrees()
                        )),
                        other => other,
                    })
            })
            .collect::<Result<Vec<_>>>()?;
        let reference = grid.nearest(&[0.0]);
        let (coherent, report) = correct_bases(&grid, &balanced, reference, 0.5)?;
        let mac = mac_against_reference(&coherent, reference)?;
        let corrections = report
            .iter()
            .map(|s| CorrectionRecord {
                pitch: pitches[s.node],
                parent_pitch: s.parent.map(|p| pitches[p]),
                column: s.rounding.permutation.column.clone(),
                sign: s.rounding.permutation.sign.clone(),
                worst_ratio: s.rounding.worst_ratio,
                ambiguous: s.rounding.ambiguous,
            })
            .collect();
        Ok(Self {
            description:
                "van Daalen cylinder grid models built by fwt_lpv::models::GridModels::build".into(),
            spec: spec.clone(),
            settings: settings.clone(),
            pitches: pitches.to_vec(),
            locals,
            balanced: coherent.iter().map(MatrixTriple::from_model).collect(),
            balanced_uncorrected: balanced.iter().map(MatrixTriple::from_model).collect(),
            corrections,
            mac,
            statics_wide: None,
            build_seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Index of the node nearest to pitch 0.
    pub fn reference(&self) -> usize {
        (0..self.pitches.len())
            .min_by(|&a, &b| self.pitches[a].abs().total_cmp(&self.pitches[b].abs()))
            .unwrap_or(0)
    }

    /// The nodes with `lo <= pitch <= hi` (rad). In 1D the breadth-first correction walks
    /// outwards from the reference, so a contiguous slice around it stays coherent.
    pub fn restricted(&self, lo: f64, hi: f64) -> Result<Self> {
        let keep: Vec<usize> = (0..self.pitches.len())
            .filter(|&i| self.pitches[i] >= lo && self.pitches[i] <= hi)
            .collect();
        if keep.len() < 2 || !keep.contains(&self.reference()) {
            return Err(LpvError::InvalidInput(format!(
                "restriction to [{lo}, {hi}] rad keeps {} nodes and must keep the reference pitch",
                keep.len()
            )));
        }
        let pick = |v: &Vec<f64>| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let mut out = self.clone();
        if out.statics_wide.is_none() {
            out.statics_wide = Some(WideStatics {
                pitches: self.pitches.clone(),
                values: self
                    .locals
                    .iter()
                    .map(|l| [l.lambda_inf, l.buoyancy_moment, l.stiffness])
                    .collect(),
            });
        }
        out.pitches = pick(&self.pitches);
        out.mac = pick(&self.mac);
        out.locals = keep.iter().map(|&i| self.locals[i].clone()).collect();
        out.balanced = keep.iter().map(|&i| self.balanced[i].clone()).collect();
        if !self.balanced_uncorrected.is_empty() {
            out.balanced_uncorrected = keep
                .iter()
                .map(|&i| self.balanced_uncorrected[i].clone())
                .collect();
        }
        out.corrections.retain(|c| c.pitch >= lo && c.pitch <= hi);
        Ok(out)
    }

    /// The raw identified model of every node (`locals[i].raw`, N4SID as returned) in the real
    /// Jordan form of `fwt_ident::modal::real_jordan`, with its modes: the basis the
    /// identification's post-processing hands out. Each node is the same system as its raw
    /// model, but the bases are not coherent from node to node (thesis 4.2.2.1, Fig. 4.26):
    /// what [`crate::body::Variant::LpvRawJordan`] interpolates. A node whose model cannot be
    /// read or transformed is an error naming its pitch.
    pub fn raw_real_jordan(&self) -> Result<Vec<(StateSpace, Vec<Mode>)>> {
        self.locals
            .iter()
            .map(|l| {
                let deg = l.pitch.to_degrees();
                let m = l.raw.to_model().map_err(|e| match e {
                    LpvError::Dimension(s) => {
                        LpvError::Dimension(format!("raw model at pitch {deg:.2} deg: {s}"))
                    }
                    LpvError::Ident { source, .. } => LpvError::Ident {
                        pitch_deg: deg,
                        source,
                    },
                    other => other,
                })?;
                fwt_ident::modal::real_jordan(&m).map_err(|e| {
                    LpvError::Numerical(format!(
                        "real Jordan form of the raw model at pitch {deg:.2} deg: {e}"
                    ))
                })
            })
            .collect()
    }

    /// Writes the models as JSON.
    pub fn save(&self, path: &Path) -> Result<()> {
        save_json(self, path)
    }

    /// Reads models written by [`GridModels::save`].
    pub fn load(path: &Path) -> Result<Self> {
        let m: Self = load_json(path, "grid-model")?;
        if m.pitches.len() != m.locals.len()
            || m.pitches.len() != m.balanced.len()
            || m.pitches.len() < 2
        {
            return Err(LpvError::File {
                path: path.display().to_string(),
                message: "pitch grid, local models and balanced models differ in number".into(),
            });
        }
        Ok(m)
    }
}

/// Writes `value` as JSON to `path`; errors name the file.
/// Reads a JSON model or cache file: an unreadable file names its I/O error, one that does not
/// parse says it is not a `what` file.
pub(crate) fn load_json<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let file_error = |message: String| LpvError::File {
        path: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| file_error(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| file_error(format!("not a {what} file: {e}")))
}

pub(crate) fn save_json(value: &impl Serialize, path: &Path) -> Result<()> {
    let file_error = |message: String| LpvError::File {
        path: path.display().to_string(),
        message,
    };
    let text = serde_json::to_string(value).map_err(|e| file_error(e.to_string()))?;
    std::fs::write(path, text).map_err(|e| file_error(e.to_string()))
}
