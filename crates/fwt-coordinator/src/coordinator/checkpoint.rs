//! Checkpoint and resume of a whole assembly, bit for bit.
//!
//! A checkpoint holds everything a later step reads: the converged coordinates, rates,
//! accelerations and the generalized-alpha acceleration variable, the first-order states with
//! the BDF2 history and the predictor's history, the step bookkeeping (tick, substep offset,
//! Newton-matrix refresh counters, first-step flag), the port values of the last evaluation, the
//! factored Newton matrices (their matrices, refactored on resume: the same matrix gives the same
//! factors) and every subsystem's own state ([`Subsystem::save_state`]). Taken between steps, a
//! resumed assembly built from the same case repeats the uninterrupted run's steps exactly.
//!
//! The assembly it fits is named in it (subsystem names and sizes, step, channels), and a
//! checkpoint of another assembly is refused with the first difference.

use faer::Mat;
use fwt_core::checkpoint::{decode, encode};
use serde::{Deserialize, Serialize};

use super::{Coordinator, Factored, SolverStats, StepError};

/// The first bytes of every checkpoint file, the format's name and version, followed by the
/// FNV-1a 64-bit hash of the rest (little endian) and the state. Version 02 (17 Dec 2026): the
/// rotor's memory holds the two angles before the last per node, the radiation history is
/// longer (the FFT convolution's blocks). Version 03: the last contraction. Version 04 (18 Dec
/// 2026): the rotor azimuth each saved Newton matrix was assembled at. A file of another version
/// is refused by name, never decoded.
const MAGIC: &[u8; 8] = b"FWTCHK04";

/// FNV-1a, 64 bit: detects a checkpoint file that was truncated, damaged or edited, which would
/// otherwise resume a silently different run (a flipped byte in an `f64` is another number).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// What the checkpoint was taken of.
#[derive(Serialize, Deserialize, PartialEq, Debug)]
struct Fingerprint {
    /// `(name, coordinates, states, inputs, outputs)` of every subsystem, in assembly order.
    subsystems: Vec<(String, usize, usize, usize, usize)>,
    dt_bits: u64,
    rho_inf_bits: u64,
    channels: Vec<String>,
}

#[derive(Serialize, Deserialize)]
struct Matrix {
    rows: usize,
    cols: usize,
    /// Column-major entries.
    data: Vec<f64>,
}

impl Matrix {
    fn of(m: &Mat<f64>) -> Self {
        let (rows, cols) = (m.nrows(), m.ncols());
        let mut data = Vec::with_capacity(rows * cols);
        for j in 0..cols {
            for i in 0..rows {
                data.push(m[(i, j)]);
            }
        }
        Matrix { rows, cols, data }
    }
    fn to_mat(&self) -> Mat<f64> {
        Mat::from_fn(self.rows, self.cols, |i, j| self.data[j * self.rows + i])
    }
}

#[derive(Serialize, Deserialize)]
struct State {
    fingerprint: Fingerprint,
    t0: f64,
    tick: u64,
    h: f64,
    sub_offset: f64,
    last_iterations: usize,
    baseline_iterations: Option<usize>,
    excess_iterations: usize,
    last_contraction: f64,
    last_substeps: usize,
    retries: Vec<(f64, usize)>,
    vectors: Vec<Vec<f64>>,
    lu: Option<Matrix>,
    lu_accelerations: Option<Matrix>,
    /// The azimuths of `lu` and `lu_accelerations` (rad).
    lu_azimuths: [f64; 2],
    first_step: bool,
    predictor_history: bool,
    stats: SolverStats,
    subsystems: Vec<Vec<u8>>,
}

impl Coordinator {
    fn fingerprint(&self) -> Fingerprint {
        Fingerprint {
            subsystems: self
                .nodes
                .iter()
                .map(|n| {
                    (
                        n.sub.name().to_string(),
                        n.q.len(),
                        n.x.len(),
                        n.u.len(),
                        n.y.len(),
                    )
                })
                .collect(),
            dt_bits: self.settings.dt.to_bits(),
            rho_inf_bits: self.settings.rho_inf.to_bits(),
            channels: self.channels.iter().map(|c| c.name.clone()).collect(),
        }
    }

    /// The vectors a later step reads, in a fixed order (the same in save and restore).
    fn vectors_mut(&mut self) -> [&mut Vec<f64>; 19] {
        [
            &mut self.q,
            &mut self.qd,
            &mut self.qdd,
            &mut self.acc_like,
            &mut self.x,
            &mut self.x_prev,
            &mut self.xdot,
            &mut self.q_new,
            &mut self.qd_new,
            &mut self.a_new,
            &mut self.xdot_target,
            &mut self.u_all,
            &mut self.y_all,
            &mut self.r_q,
            &mut self.g_x,
            &mut self.z,
            &mut self.r,
            &mut self.qdd_prev,
            &mut self.xdot_prev,
        ]
    }

    /// The complete state after the last converged step, as bytes ([`Coordinator::restore`]
    /// reads them). Fails when a subsystem cannot say what its state is, naming it.
    pub fn checkpoint(&mut self) -> Result<Vec<u8>, StepError> {
        if !self.initialized {
            return Err(StepError::Checkpoint(
                "the assembly has not been initialised: nothing to save".into(),
            ));
        }
        let t = self.time();
        let mut subsystems = Vec::with_capacity(self.nodes.len());
        for (i, node) in self.nodes.iter().enumerate() {
            match node.sub.save_state() {
                Ok(b) => subsystems.push(b),
                Err(e) => return Err(self.sub_err(i, t, e)),
            }
        }
        let fingerprint = self.fingerprint();
        let vectors = self.vectors_mut().map(|v| v.clone()).to_vec();
        let state = State {
            fingerprint,
            t0: self.t0,
            tick: self.tick,
            h: self.h,
            sub_offset: self.sub_offset,
            last_iterations: self.last_iterations,
            baseline_iterations: self.baseline_iterations,
            excess_iterations: self.excess_iterations,
            last_contraction: self.last_contraction,
            last_substeps: self.last_substeps,
            retries: self.retries.clone(),
            vectors,
            lu: self.lu.as_ref().map(|f| Matrix::of(&f.matrix)),
            lu_azimuths: [&self.lu, &self.lu_accelerations]
                .map(|f| f.as_ref().map_or(0.0, |f| f.azimuth)),
            lu_accelerations: self
                .lu_accelerations
                .as_ref()
                .map(|f| Matrix::of(&f.matrix)),
            first_step: self.first_step,
            predictor_history: self.predictor_history,
            stats: self.stats,
            subsystems,
        };
        let body = encode(&state).map_err(|e| StepError::Checkpoint(e.to_string()))?;
        let mut bytes = MAGIC.to_vec();
        bytes.extend(fnv1a(&body).to_le_bytes());
        bytes.extend(body);
        Ok(bytes)
    }

    /// Continues from a [`Coordinator::checkpoint`] of an assembly built the same way (same
    /// subsystems, sizes, step and channels). Replaces [`Coordinator::initialize`]: the next
    /// [`Coordinator::step`] is the step after the checkpoint.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), StepError> {
        let bad = |why: String| StepError::Checkpoint(why);
        let rest = bytes.strip_prefix(MAGIC.as_slice()).ok_or_else(|| {
            match bytes.get(..8).filter(|head| head.starts_with(b"FWTCHK")) {
                Some(head) => bad(format!(
                    "the checkpoint is of format {} and this build reads {}: resume with the build that wrote it",
                    String::from_utf8_lossy(head),
                    String::from_utf8_lossy(MAGIC)
                )),
                None => bad(format!(
                    "not a checkpoint of this program (the file does not start with {})",
                    String::from_utf8_lossy(MAGIC)
                )),
            }
        })?;
        let (hash, body) = rest
            .split_first_chunk::<8>()
            .ok_or_else(|| bad("the checkpoint is truncated (no checksum)".into()))?;
        if u64::from_le_bytes(*hash) != fnv1a(body) {
            return Err(bad(
                "the checkpoint is damaged: its checksum does not match its contents (truncated, or changed since it was written)".into(),
            ));
        }
        let state: State = decode(body, "the coordinator").map_err(|e| bad(e.to_string()))?;
        let mine = self.fingerprint();
        let theirs = &state.fingerprint;
        if theirs != &mine {
            let why = if theirs.subsystems != mine.subsystems {
                format!(
                    "it was taken of the subsystems {:?}, this assembly has {:?}",
                    theirs.subsystems, mine.subsystems
                )
            } else if theirs.dt_bits != mine.dt_bits || theirs.rho_inf_bits != mine.rho_inf_bits {
                format!(
                    "it was taken with dt = {} s, rho_inf = {}; this assembly has dt = {} s, rho_inf = {}",
                    f64::from_bits(theirs.dt_bits),
                    f64::from_bits(theirs.rho_inf_bits),
                    self.settings.dt,
                    self.settings.rho_inf
                )
            } else {
                "its output channels differ from this assembly's".to_string()
            };
            return Err(bad(format!(
                "the checkpoint does not fit this assembly: {why}"
            )));
        }
        if state.subsystems.len() != self.nodes.len() {
            return Err(bad(format!(
                "it holds the state of {} subsystems, this assembly has {}",
                state.subsystems.len(),
                self.nodes.len()
            )));
        }
        let sizes: Vec<usize> = self.vectors_mut().iter().map(|v| v.len()).collect();
        if state.vectors.len() != sizes.len()
            || state.vectors.iter().zip(&sizes).any(|(v, n)| v.len() != *n)
        {
            return Err(bad(
                "its state vectors have other sizes than this assembly's".into(),
            ));
        }
        let n = self.z.len();
        let refactor = |m: &Option<Matrix>| -> Result<Option<Factored>, StepError> {
            match m {
                None => Ok(None),
                Some(m) if m.rows != n || m.cols != n || m.data.len() != n * n => {
                    Err(bad(format!(
                        "a saved Newton matrix is {} x {} with {} entries; this assembly has {n} unknowns",
                        m.rows,
                        m.cols,
                        m.data.len()
                    )))
                }
                Some(m) => Factored::new(m.to_mat(), self.settings.single_precision_factors)
                    .map(Some)
                    .ok_or_else(|| bad("a saved Newton matrix is singular".into())),
            }
        };
        let mut lu = refactor(&state.lu)?;
        let mut lu_accelerations = refactor(&state.lu_accelerations)?;
        for (f, azimuth) in [&mut lu, &mut lu_accelerations]
            .into_iter()
            .zip(state.lu_azimuths)
        {
            if let Some(f) = f {
                f.azimuth = azimuth;
            }
        }
        let t = state.t0 + state.tick as f64 * self.settings.dt + state.sub_offset;
        for i in 0..self.nodes.len() {
            if let Err(e) = self.nodes[i].sub.restore_state(&state.subsystems[i]) {
                return Err(self.sub_err(i, t, e));
            }
        }
        for (dst, src) in self.vectors_mut().into_iter().zip(state.vectors) {
            *dst = src;
        }
        self.t0 = state.t0;
        self.tick = state.tick;
        self.h = state.h;
        self.sub_offset = state.sub_offset;
        self.last_iterations = state.last_iterations;
        self.baseline_iterations = state.baseline_iterations;
        self.excess_iterations = state.excess_iterations;
        self.last_contraction = state.last_contraction;
        self.last_substeps = state.last_substeps;
        self.retries = state.retries;
        self.lu = lu;
        self.lu_accelerations = lu_accelerations;
        self.first_step = state.first_step;
        self.predictor_history = state.predictor_history;
        self.stats = state.stats;
        self.initialized = true;
        Ok(())
    }
}
