//! Quasi-static catenary mooring system: the lines of [`crate::catenary`] between fixed anchors and
//! fairleads on the moving platform, as MAP++ models them, and the [`fwt_core::Subsystem`]
//! [`CatenaryMooring`], a drop-in replacement of [`crate::mooring::LinearMooring`].
//!
//! Geometry of line `i` at the platform pose `(r, R)` (reference point, body-to-earth rotation):
//! fairlead `P_i = r + s_i`, `s_i = R p_i` (`p_i` in the platform frame), anchor `A_i`; the line
//! plane has the horizontal span `l_i = |(P_i - A_i)_xy|`, direction `e_i`, height `h_i = (P_i - A_i)_z`.
//! The line pulls the platform with `F_i = (-HF_i e_i, -VF_i)`; the loads about the reference point
//! (earth components) are
//!
//! ```text
//!   F = sum_i F_i,    M = sum_i s_i x F_i.
//! ```
//!
//! Analytic derivatives (no finite differences): with `K_i = dF_i/dP_i` from the catenary
//! derivatives `d(HF, VF)/d(l, h)`,
//!
//! ```text
//!   dF_xy/dP_xy = -(dHF/dl) e e^T - (HF/l) (I - e e^T),  dF_xy/dP_z = -(dHF/dh) e,
//!   dF_z/dP_xy  = -(dVF/dl) e^T,                          dF_z/dP_z  = -dVF/dh,
//! ```
//!
//! a translation `dr` gives `dF = sum K_i dr`, `dM = sum [s_i]x K_i dr`; a small earth-frame
//! rotation `dtheta` (`ds_i = dtheta x s_i`) gives `dF = -sum K_i [s_i]x dtheta`,
//! `dM = sum ([F_i]x [s_i]x - [s_i]x K_i [s_i]x) dtheta`. The quaternion input maps to `dtheta` by
//! `dtheta = 2 (w dv - v dw + v x dv)` (after normalisation), the Euler angles of
//! [`CatenarySystem::stiffness_6x6`] by the columns of [`fwt_core::rigid::angular_velocity_map`].

use std::ops::AddAssign;
use std::path::Path;

use fwt_core::rigid::{RigidMotion, angular_velocity_map, rotation_xyz};
use fwt_core::{
    ChannelSpec, Jacobians, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError,
};
use nalgebra::{
    Matrix3, Matrix3x4, Matrix4, Matrix6, Matrix6x3, UnitQuaternion, Vector3, Vector4, Vector6,
};

use crate::catenary::{CatenaryError, CatenaryLine, LineProperties, LineSolution};
use crate::kinematics::{POS, QUAT};
use crate::map_input::{MapEnvironment, MapFile, MapInputError};

/// Why a mooring system could not be built or evaluated.
#[derive(Debug, thiserror::Error)]
pub enum MooringError {
    /// The MAP++ input file could not be used.
    #[error(transparent)]
    Map(#[from] MapInputError),
    /// A line's properties or layout are unusable; `location` is `file:line` when known.
    #[error("{location}line {line}: {reason}")]
    Line {
        location: String,
        line: usize,
        reason: String,
    },
    /// A line could not be solved at some pose.
    #[error("line {line}: {source}")]
    Solve {
        line: usize,
        #[source]
        source: CatenaryError,
    },
    /// A parameter of the environment or a pose is unusable.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter { name: String, reason: String },
}

/// Gravity, water density and depth, as MAP++ takes them from OpenFAST.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MooringEnvironment {
    /// m/s^2.
    pub gravity: f64,
    /// kg/m^3.
    pub water_density: f64,
    /// m; needed where a MAP++ node says `depth`.
    pub water_depth: Option<f64>,
}

impl Default for MooringEnvironment {
    fn default() -> Self {
        MooringEnvironment {
            gravity: 9.80665,
            water_density: 1025.0,
            water_depth: None,
        }
    }
}

/// One line of the system.
#[derive(Clone, Debug, PartialEq)]
pub struct MooringLine {
    /// 1-based number (`T[id]`).
    pub id: usize,
    /// Anchor, earth frame (m).
    pub anchor: Vector3<f64>,
    /// Fairlead, platform frame relative to the reference point (m).
    pub fairlead: Vector3<f64>,
    pub line: CatenaryLine,
}

/// The state of one line at a pose.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LineState {
    pub solution: LineSolution,
    /// Fairlead position, earth frame (m).
    pub fairlead: Vector3<f64>,
    /// Arm `s = P - r` from the reference point to the fairlead, earth frame (m).
    pub arm: Vector3<f64>,
    /// Force of the line on the platform at the fairlead, earth frame (N).
    pub force: Vector3<f64>,
    /// `dF/dP` (N/m).
    pub force_gradient: Matrix3<f64>,
}

/// All lines at one pose and the resulting loads.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SystemState {
    pub lines: Vec<LineState>,
    /// Force and moment about the reference point, earth components (N, N m).
    pub loads: Vector6<f64>,
}

impl SystemState {
    /// `d loads / d r` (6x3) for a translation of the platform.
    pub fn translation_jacobian(&self) -> Matrix6x3<f64> {
        let mut g = Matrix6x3::zeros();
        for ls in &self.lines {
            let k = ls.force_gradient;
            let sx = ls.arm.cross_matrix();
            g.fixed_view_mut::<3, 3>(0, 0).add_assign(&k);
            g.fixed_view_mut::<3, 3>(3, 0).add_assign(&(sx * k));
        }
        g
    }

    /// `d loads / d theta` (6x3) for a small rotation `theta` (earth components) of the platform
    /// about its reference point.
    pub fn rotation_jacobian(&self) -> Matrix6x3<f64> {
        let mut g = Matrix6x3::zeros();
        for ls in &self.lines {
            let k = ls.force_gradient;
            let sx = ls.arm.cross_matrix();
            let fx = ls.force.cross_matrix();
            let ks = k * sx;
            g.fixed_view_mut::<3, 3>(0, 0).add_assign(&(-ks));
            g.fixed_view_mut::<3, 3>(3, 0)
                .add_assign(&(fx * sx - sx * ks));
        }
        g
    }
}

/// The lines of a mooring system.
#[derive(Clone, Debug, PartialEq)]
pub struct CatenarySystem {
    lines: Vec<MooringLine>,
}

impl CatenarySystem {
    /// A system of the given lines; refuses an empty list and a line that cannot reach its anchor
    /// in the undisplaced pose (anchor-fairlead distance not shorter than the unstretched length:
    /// MAP++ would stretch it, but as an initial layout it is an input error).
    pub fn new(lines: Vec<MooringLine>) -> Result<Self, MooringError> {
        Self::checked(lines, &[])
    }

    fn checked(lines: Vec<MooringLine>, locations: &[String]) -> Result<Self, MooringError> {
        if lines.is_empty() {
            return Err(MooringError::InvalidParameter {
                name: "lines".into(),
                reason: "a mooring system needs at least one line".into(),
            });
        }
        for (k, ml) in lines.iter().enumerate() {
            let location = locations.get(k).cloned().unwrap_or_default();
            let err = |reason: String| MooringError::Line {
                location: location.clone(),
                line: ml.id,
                reason,
            };
            if !(ml
                .anchor
                .iter()
                .chain(ml.fairlead.iter())
                .all(|v| v.is_finite()))
            {
                return Err(err("non-finite anchor or fairlead position".into()));
            }
            let chord = (ml.fairlead - ml.anchor).norm();
            let length = ml.line.properties().unstretched_length;
            if chord >= length {
                return Err(err(format!(
                    "too short to reach its anchor: anchor-fairlead distance {chord:.3} m >= unstretched length {length} m"
                )));
            }
            if !(ml.fairlead.z > ml.anchor.z) {
                return Err(err("the fairlead must be above the anchor".into()));
            }
        }
        Ok(CatenarySystem { lines })
    }

    /// The system of a MAP++ input file.
    pub fn from_map_file(
        path: impl AsRef<Path>,
        env: &MooringEnvironment,
    ) -> Result<Self, MooringError> {
        let map = MapFile::read(
            path,
            &MapEnvironment {
                water_depth: env.water_depth,
            },
        )?;
        Self::from_map(&map, env)
    }

    /// The system of a MAP++ file already read.
    pub fn from_map(map: &MapFile, env: &MooringEnvironment) -> Result<Self, MooringError> {
        for (name, v) in [
            ("gravity", env.gravity),
            ("water_density", env.water_density),
        ] {
            if !(v > 0.0) || !v.is_finite() {
                return Err(MooringError::InvalidParameter {
                    name: name.into(),
                    reason: format!("must be positive and finite, found {v}"),
                });
            }
        }
        let mut lines = Vec::with_capacity(map.lines.len());
        let mut locations = Vec::with_capacity(map.lines.len());
        for ml in &map.lines {
            let t = &map.line_types[ml.line_type];
            let location = format!("{}:{}: ", map.path.display(), ml.source_line);
            let props = LineProperties {
                unstretched_length: ml.unstretched_length,
                weight_per_length: LineProperties::weight_in_water(
                    t.mass_per_length,
                    t.diameter,
                    env.water_density,
                    env.gravity,
                ),
                axial_stiffness: t.ea,
                seabed_friction: t.cb,
                seabed_contact: !ml.omit_contact,
            };
            let line = CatenaryLine::new(props).map_err(|e| MooringError::Line {
                location: format!("{}:{}: ", map.path.display(), t.source_line),
                line: ml.id,
                reason: format!("line type `{}`: {e}", t.name),
            })?;
            lines.push(MooringLine {
                id: ml.id,
                anchor: ml.anchor,
                fairlead: ml.fairlead,
                line,
            });
            locations.push(location);
        }
        Self::checked(lines, &locations)
    }

    pub fn lines(&self) -> &[MooringLine] {
        &self.lines
    }

    /// Solves every line with the platform reference point at `position` and body-to-earth
    /// rotation `rotation`; `warm[i]` is line `i`'s previous `(HF, VF)` if any.
    pub fn solve(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        warm: &[Option<(f64, f64)>],
    ) -> Result<SystemState, MooringError> {
        let mut state = SystemState {
            lines: Vec::with_capacity(self.lines.len()),
            loads: Vector6::zeros(),
        };
        self.solve_into(position, rotation, warm, &mut state)?;
        Ok(state)
    }

    /// [`CatenarySystem::solve`] into an existing state (no allocation once sized).
    pub fn solve_into(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        warm: &[Option<(f64, f64)>],
        state: &mut SystemState,
    ) -> Result<(), MooringError> {
        state.lines.clear();
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for (k, ml) in self.lines.iter().enumerate() {
            let arm = rotation * ml.fairlead;
            let fairlead = position + arm;
            let d = fairlead - ml.anchor;
            let l = d.x.hypot(d.y);
            let h = d.z;
            let start = warm.get(k).copied().flatten();
            let sol = ml
                .line
                .solve(l, h, start)
                .map_err(|source| MooringError::Solve {
                    line: ml.id,
                    source,
                })?;
            // Direction from the anchor to the fairlead; any horizontal direction for a vertical line.
            let (ex, ey) = if l > 0.0 {
                (d.x / l, d.y / l)
            } else {
                (1.0, 0.0)
            };
            let j = &sol.derivatives; // rows HF, VF; columns l, h
            // HF/l -> dHF/dl for l -> 0 (HF grows linearly from the vertical position).
            let h_over_l = if l > 0.0 {
                sol.horizontal / l
            } else {
                j[(0, 0)]
            };
            let (dhdl, dhdh, dvdl, dvdh) = (j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
            let mut kg = Matrix3::zeros();
            let e = [ex, ey];
            for a in 0..2 {
                for b in 0..2 {
                    let delta = if a == b { 1.0 } else { 0.0 };
                    kg[(a, b)] = -dhdl * e[a] * e[b] - h_over_l * (delta - e[a] * e[b]);
                }
                kg[(a, 2)] = -dhdh * e[a];
                kg[(2, a)] = -dvdl * e[a];
            }
            kg[(2, 2)] = -dvdh;
            let f = Vector3::new(-sol.horizontal * ex, -sol.horizontal * ey, -sol.vertical);
            force += f;
            moment += arm.cross(&f);
            state.lines.push(LineState {
                solution: sol,
                fairlead,
                arm,
                force: f,
                force_gradient: kg,
            });
        }
        state.loads = Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        Ok(())
    }

    /// The state at the pose `xi = [x, y, z, roll, pitch, yaw]` (m, rad; X-Y'-Z'' angles of
    /// [`fwt_core::rigid`]), cold start.
    pub fn solve_pose(&self, pose: &Vector6<f64>) -> Result<SystemState, MooringError> {
        check_pose(pose)?;
        let angles = Vector3::new(pose[3], pose[4], pose[5]);
        self.solve(
            &Vector3::new(pose[0], pose[1], pose[2]),
            &rotation_xyz(&angles),
            &[],
        )
    }

    /// Linearised stiffness `K = -d loads / d xi` (6x6) at the pose `xi` (see
    /// [`CatenarySystem::solve_pose`]), the convention of thesis Eq. 2.28 (`F = F0 - K xi`).
    pub fn stiffness_6x6(&self, pose: &Vector6<f64>) -> Result<Matrix6<f64>, MooringError> {
        let state = self.solve_pose(pose)?;
        Ok(stiffness_from_state(&state, pose))
    }
}

fn check_pose(pose: &Vector6<f64>) -> Result<(), MooringError> {
    if pose.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(MooringError::InvalidParameter {
            name: "pose".into(),
            reason: "non-finite component".into(),
        })
    }
}

/// `-d loads / d [r; roll, pitch, yaw]` from a solved state at `pose`.
pub fn stiffness_from_state(state: &SystemState, pose: &Vector6<f64>) -> Matrix6<f64> {
    let hmap = angular_velocity_map(&Vector3::new(pose[3], pose[4], pose[5]));
    let gt = state.translation_jacobian();
    let gr = state.rotation_jacobian() * hmap;
    let mut k = Matrix6::zeros();
    k.fixed_view_mut::<6, 3>(0, 0).copy_from(&(-gt));
    k.fixed_view_mut::<6, 3>(0, 3).copy_from(&(-gr));
    k
}

/// `d theta / d q_raw` (3x4): the earth-frame small rotation produced by a change of the raw
/// (not necessarily unit) quaternion `(w, x, y, z)` of a motion port, normalisation included.
pub fn rotation_quaternion_jacobian(q: [f64; 4]) -> Matrix3x4<f64> {
    let raw = Vector4::new(q[0], q[1], q[2], q[3]);
    let norm = raw.norm();
    let u = raw / norm;
    let (w, v) = (u[0], Vector3::new(u[1], u[2], u[3]));
    // dtheta = 2 vec(du * conj(u)) = 2 (w dv - v dw + v x dv)
    let mut e = Matrix3x4::zeros();
    e.fixed_view_mut::<3, 1>(0, 0).copy_from(&(-2.0 * v));
    e.fixed_view_mut::<3, 3>(0, 1)
        .copy_from(&(2.0 * (Matrix3::identity() * w + v.cross_matrix())));
    let projector = (Matrix4::identity() - u * u.transpose()) / norm;
    e * projector
}

/// Channel names: `T[1]..T[n]` (fairlead tension, N), `TAnch[1]..TAnch[n]` (anchor tension, N),
/// then `MoorFxi .. MoorMzi` (loads on the platform about the reference point, N and N-m).
pub fn mooring_channels(n_lines: usize) -> Vec<ChannelSpec> {
    let mut c: Vec<ChannelSpec> = (1..=n_lines)
        .map(|i| ChannelSpec::new(format!("T[{i}]"), "N"))
        .collect();
    c.extend((1..=n_lines).map(|i| ChannelSpec::new(format!("TAnch[{i}]"), "N")));
    c.extend(crate::mooring::load_channels("Moor"));
    c
}

/// Subsystem: input `platform_motion` (`Motion(1)` at the platform reference point), output
/// `mooring_loads` (`Loads(1)` about the reference point, earth components); channels of
/// [`mooring_channels`]. Quasi-static: the loads depend on the position and orientation only.
///
/// Each evaluation starts Newton from the solution committed by the last `end_step` (the
/// undisplaced pose before the first step), so results do not depend on the order of trial
/// evaluations; a failed warm start falls back to the cold start of [`CatenaryLine::solve`].
pub struct CatenaryMooring {
    name: String,
    system: CatenarySystem,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    channels: Vec<ChannelSpec>,
    committed: Vec<Option<(f64, f64)>>,
    /// Last evaluated raw position + quaternion and its state (outputs and Jacobians at the same
    /// input then solve once).
    cache: Option<([f64; 7], SystemState)>,
}

impl CatenaryMooring {
    /// Builds the subsystem and solves the undisplaced pose (its solution seeds the warm start).
    pub fn new(name: impl Into<String>, system: CatenarySystem) -> Result<Self, MooringError> {
        let state = system.solve(&Vector3::zeros(), &Matrix3::identity(), &[])?;
        let committed = state
            .lines
            .iter()
            .map(|l| Some((l.solution.horizontal, l.solution.vertical)))
            .collect();
        let n = system.lines().len();
        Ok(CatenaryMooring {
            name: name.into(),
            system,
            inputs: vec![
                PortSpec::motion("platform_motion", 1)
                    .at("platform reference point")
                    .describe("platform motion"),
            ],
            outputs: vec![
                PortSpec::loads("mooring_loads", 1)
                    .at("platform reference point")
                    .nominal(1e6)
                    .describe("catenary mooring loads about the reference point, earth components"),
            ],
            channels: mooring_channels(n),
            committed,
            cache: None,
        })
    }

    /// Reads a MAP++ file and builds the subsystem.
    pub fn from_map_file(
        name: impl Into<String>,
        path: impl AsRef<Path>,
        env: &MooringEnvironment,
    ) -> Result<Self, MooringError> {
        Self::new(name, CatenarySystem::from_map_file(path, env)?)
    }

    pub fn system(&self) -> &CatenarySystem {
        &self.system
    }

    /// Stiffness at `pose` (see [`CatenarySystem::stiffness_6x6`]), warm-started.
    pub fn stiffness_6x6(&self, pose: &Vector6<f64>) -> Result<Matrix6<f64>, MooringError> {
        check_pose(pose)?;
        let angles = Vector3::new(pose[3], pose[4], pose[5]);
        let state = self.system.solve(
            &Vector3::new(pose[0], pose[1], pose[2]),
            &rotation_xyz(&angles),
            &self.committed,
        )?;
        Ok(stiffness_from_state(&state, pose))
    }

    fn state_at(&mut self, flat: &[f64]) -> Result<&SystemState, SubsystemError> {
        let invalid = |reason: String| SubsystemError::InvalidInput {
            port: "platform_motion".into(),
            reason,
        };
        let mut key = [0.0; 7];
        key.copy_from_slice(&flat[..7]);
        if !key.iter().all(|v| v.is_finite()) {
            return Err(invalid("non-finite position or orientation".into()));
        }
        let qn = key[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(qn > 1e-12) {
            return Err(invalid("zero orientation quaternion".into()));
        }
        let hit = matches!(&self.cache, Some((k, _)) if *k == key);
        if !hit {
            let m = RigidMotion::read(flat);
            let rotation = m.orientation.to_rotation_matrix().into_inner();
            let mut state = match self.cache.take() {
                Some((_, s)) => s,
                None => SystemState {
                    lines: Vec::with_capacity(self.system.lines().len()),
                    loads: Vector6::zeros(),
                },
            };
            self.system
                .solve_into(&m.position, &rotation, &self.committed, &mut state)
                .map_err(|e| SubsystemError::Failed(format!("{}: {e}", self.name)))?;
            self.cache = Some((key, state));
        }
        match &self.cache {
            Some((_, s)) => Ok(s),
            None => Err(SubsystemError::Failed("mooring state cache empty".into())),
        }
    }
}

impl Subsystem for CatenaryMooring {
    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn feedthrough(&self, _output: usize, _input: usize) -> bool {
        true
    }
    fn outputs(
        &mut self,
        _state: &StateView,
        inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let loads = self.state_at(inputs.port(0))?.loads;
        if !loads.iter().all(|v| v.is_finite()) {
            return Err(SubsystemError::NonFinite {
                what: "catenary mooring loads".into(),
            });
        }
        outputs.port(0).copy_from_slice(loads.as_slice());
        Ok(())
    }
    fn jacobians(
        &mut self,
        _state: &StateView,
        inputs: PortValues,
        jac: &mut Jacobians,
    ) -> Result<bool, SubsystemError> {
        let motion = inputs.port(0);
        let q = [
            motion[QUAT],
            motion[QUAT + 1],
            motion[QUAT + 2],
            motion[QUAT + 3],
        ];
        let st = self.state_at(motion)?;
        let gt = st.translation_jacobian();
        let gq = st.rotation_jacobian() * rotation_quaternion_jacobian(q);
        for r in 0..6 {
            for c in 0..3 {
                jac.y_u[(r, POS + c)] += gt[(r, c)];
            }
            for c in 0..4 {
                jac.y_u[(r, QUAT + c)] += gq[(r, c)];
            }
        }
        Ok(true)
    }
    /// The committed line solutions (the warm start of the next solve) and the solve cached at
    /// the last pose: a cache hit returns that solve, a fresh one would start from the newer
    /// committed solutions and could differ in the last bits, so both are saved.
    fn save_state(&self) -> Result<Vec<u8>, SubsystemError> {
        fwt_core::checkpoint::encode(&(&self.committed, &self.cache))
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), SubsystemError> {
        type Saved = (Vec<Option<(f64, f64)>>, Option<([f64; 7], SystemState)>);
        let (committed, cache): Saved = fwt_core::checkpoint::decode(bytes, &self.name)?;
        if committed.len() != self.committed.len() {
            return Err(SubsystemError::Failed(format!(
                "{}: the checkpoint holds {} mooring lines, this system has {}",
                self.name,
                committed.len(),
                self.committed.len()
            )));
        }
        self.committed = committed;
        self.cache = cache;
        Ok(())
    }
    fn end_step(&mut self, _state: &StateView, inputs: PortValues) -> Result<(), SubsystemError> {
        let st = self.state_at(inputs.port(0))?;
        let next: Vec<_> = st
            .lines
            .iter()
            .map(|l| Some((l.solution.horizontal, l.solution.vertical)))
            .collect();
        self.committed = next;
        Ok(())
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    fn write_channels(&mut self, _state: &StateView, inputs: PortValues, values: &mut [f64]) {
        let n = self.system.lines().len();
        match self.state_at(inputs.port(0)) {
            Ok(st) => {
                for (k, l) in st.lines.iter().enumerate() {
                    values[k] = l.solution.fairlead_tension();
                    values[n + k] = l.solution.anchor_tension();
                }
                values[2 * n..2 * n + 6].copy_from_slice(st.loads.as_slice());
            }
            // No Result here: a pose that cannot be solved shows as NaN in the output file.
            Err(_) => values[..2 * n + 6].fill(f64::NAN),
        }
    }
}

/// Unit quaternion of the X-Y'-Z'' angles (for callers that hold Euler angles).
pub fn quaternion_xyz(angles: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_matrix(&rotation_xyz(angles))
}
