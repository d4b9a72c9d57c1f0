//! Viscous drag on slender cylindrical members (HydroDyn's Morison strip theory, drag part only):
//! for a member modelled by potential flow (`PropPot = TRUE`) HydroDyn adds only the quadratic
//! drag of the relative velocity, and this module does the same.
//!
//! Per unit length at a node (transverse, `A = I - k k^T`, `k` the member axis):
//!
//! ```text
//!   f = 1/2 rho Cd D |A v_r| A v_r,        v_r = u_wave(p0) - (v + omega x r)
//! ```
//!
//! and on each end plate of area `pi D^2 / 4` in the water, with outward normal `n`
//! (HydroDyn's joint `AxCd` with `AxFDMod = 0`, lead coefficient 1/4):
//!
//! ```text
//!   F_end = 1/4 rho AxCd (pi D^2/4) |v_r . n| (v_r . n) n
//! ```
//!
//! Strip integration as HydroDyn: the member is cut into `elements` equal elements; each node
//! carries the load of its tributary length (half an element on each side in the water, the
//! wetted fraction of an element crossing the still-water level), applied at the centre of that
//! length (HydroDyn's `deltal`, `h_c`): the trapezoidal rule for the force, with the moment of the
//! half-elements at the ends.
//!
//! As HydroDyn with `WaveDisp = 0` and `WaveStMod = 0`: the wave velocity `u_wave` is taken at the
//! undisplaced node position `p0`, a node is wet when `p0` is at or below the still-water level,
//! the directions `k`, `A` and `n` are those of the undisplaced member; the structural velocity
//! `v + omega x r` and the lever arm `r = R p0` of the loads about the platform reference point are
//! those of the displaced platform. Loads are about the (displaced) platform reference point,
//! earth components. HydroDyn's distributed axial drag (`AxCd` of the member) acts on tapered
//! members only and is not modelled (members here are straight cylinders).

use fwt_core::rigid::RigidMotion;
use fwt_core::{
    ChannelSpec, PortSpec, PortValues, PortValuesMut, StateView, Subsystem, SubsystemError,
};
use nalgebra::{Matrix3, Vector3, Vector6};

use crate::error::HydroError;
use crate::mooring::load_channels;
use crate::waves::{PhasorCache, PointKinematics, WaveRecord, WaveTrain};

/// One straight cylindrical member (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct DragMember {
    /// Start joint `[x, y, z]` (m) at the undisplaced position, earth frame, relative to the
    /// platform reference point (HydroDyn joint coordinates with `PtfmRef = 0`).
    pub start: [f64; 3],
    /// End joint (m).
    pub end: [f64; 3],
    /// Outer diameter (m).
    pub diameter: f64,
    /// Transverse drag coefficient (HydroDyn `Cd`).
    pub cd_transverse: f64,
    /// Drag coefficient of each end plate in the water (HydroDyn joint `AxCd`, `AxFDMod = 0`).
    pub cd_end_plate: f64,
    /// Number of equal elements (HydroDyn: `ceil(length / MDivSize)`).
    pub elements: usize,
}

/// A sea for the drag: the wave components, their heading (rad), water depth (m) and gravity.
#[derive(Clone, Copy, Debug)]
pub struct DragSea<'a> {
    pub waves: &'a WaveTrain,
    pub heading: f64,
    pub depth: f64,
    pub g: f64,
}

#[derive(Clone, Debug)]
struct Node {
    /// Undisplaced position relative to the reference point.
    p0: Vector3<f64>,
    /// Tributary length in the water (m), 0 when dry.
    length: f64,
    /// Offset of the tributary centre along the axis (m).
    offset: f64,
    member: usize,
}

#[derive(Clone, Debug)]
struct Plate {
    p0: Vector3<f64>,
    /// Outward unit normal.
    normal: Vector3<f64>,
    /// `1/4 rho AxCd area`.
    coefficient: f64,
}

#[derive(Clone, Debug)]
struct Axis {
    k: Vector3<f64>,
    transverse: Matrix3<f64>,
    /// `1/2 rho Cd D`.
    coefficient: f64,
}

/// The drag loads of a set of members and its wave kinematics (see the module documentation).
#[derive(Clone, Debug)]
pub struct DragModel {
    axes: Vec<Axis>,
    nodes: Vec<Node>,
    plates: Vec<Plate>,
    /// Kinematics at the nodes, then at the plates (`None`: still water).
    kinematics: Option<(PhasorCache, PointKinematics)>,
    scratch: (Vec<f64>, Vec<f64>),
    velocities: Vec<[f64; 3]>,
    /// Fluid velocity at the nodes and plates at the cached time.
    fluid: Vec<Vector3<f64>>,
    fluid_time: Option<f64>,
    /// Serial number of the phasors `fluid` was computed from (see [`PhasorCache::entry`]).
    fluid_serial: Option<u64>,
    /// The fluid velocities precomputed on the time steps of a run (see
    /// [`DragModel::with_wave_record`]), with each point's first signal (`u_h`, then `u_z`).
    record: Option<(WaveRecord, Vec<Option<usize>>)>,
}

impl DragModel {
    /// Builds the model of `members` in water of density `rho`, in still water when `sea` is
    /// `None`.
    pub fn new(rho: f64, members: &[DragMember], sea: Option<DragSea>) -> Result<Self, HydroError> {
        if !(rho >= 0.0 && rho.is_finite()) {
            return Err(HydroError::invalid(
                "rho",
                format!("must be finite and non-negative, got {rho}"),
            ));
        }
        let (mut axes, mut nodes, mut plates) = (Vec::new(), Vec::new(), Vec::new());
        for (m, mem) in members.iter().enumerate() {
            let name = |what: &str| format!("drag member {}: {what}", m + 1);
            let a = Vector3::from(mem.start);
            let b = Vector3::from(mem.end);
            let length = (b - a).norm();
            if !(a.iter().chain(b.iter()).all(|v| v.is_finite()) && length > 0.0) {
                return Err(HydroError::invalid(
                    &name("start/end"),
                    format!("need two distinct finite joints, got {a:?} and {b:?}"),
                ));
            }
            for (what, v) in [
                ("diameter", mem.diameter),
                ("cd_transverse", mem.cd_transverse),
                ("cd_end_plate", mem.cd_end_plate),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(HydroError::invalid(
                        &name(what),
                        format!("must be finite and non-negative, got {v}"),
                    ));
                }
            }
            if mem.elements == 0 {
                return Err(HydroError::invalid(&name("elements"), "must be at least 1"));
            }
            let k = (b - a) / length;
            axes.push(Axis {
                k,
                transverse: Matrix3::identity() - k * k.transpose(),
                coefficient: 0.5 * rho * mem.cd_transverse * mem.diameter,
            });
            let n = mem.elements;
            let dl = length / n as f64;
            let p: Vec<Vector3<f64>> = (0..=n).map(|i| a + k * (i as f64 * dl)).collect();
            let wet = |i: usize| p[i].z <= 0.0;
            for i in 0..=n {
                let (mut left, mut right) = (0.0, 0.0);
                if wet(i) {
                    // Wetted part of the neighbouring element: all of its half, or the fraction
                    // below the still-water level when it crosses it.
                    let part = |j: usize| {
                        if wet(j) {
                            0.5 * dl
                        } else {
                            p[i].z / (p[i].z - p[j].z) * dl
                        }
                    };
                    if i > 0 {
                        left = part(i - 1);
                    }
                    if i < n {
                        right = part(i + 1);
                    }
                }
                nodes.push(Node {
                    p0: p[i],
                    length: left + right,
                    offset: 0.5 * (right - left),
                    member: m,
                });
            }
            let area = 0.25 * std::f64::consts::PI * mem.diameter * mem.diameter;
            for (p0, normal) in [(a, -k), (b, k)] {
                if p0.z <= 0.0 && mem.cd_end_plate > 0.0 {
                    plates.push(Plate {
                        p0,
                        normal,
                        coefficient: 0.25 * rho * mem.cd_end_plate * area,
                    });
                }
            }
        }
        let kinematics = match sea {
            None => None,
            Some(s) => {
                let points: Vec<[f64; 3]> = nodes
                    .iter()
                    .map(|n| n.p0)
                    .chain(plates.iter().map(|p| p.p0))
                    .map(|v| [v.x, v.y, v.z])
                    .collect();
                Some((
                    PhasorCache::new(s.waves.omega.clone()),
                    PointKinematics::new(s.waves, s.heading, s.depth, s.g, &points)?,
                ))
            }
        };
        let n_points = nodes.len() + plates.len();
        Ok(DragModel {
            axes,
            nodes,
            plates,
            kinematics,
            scratch: (Vec::new(), Vec::new()),
            velocities: Vec::new(),
            fluid: vec![Vector3::zeros(); n_points],
            fluid_time: None,
            fluid_serial: None,
            record: None,
        })
    }

    /// Precomputes the fluid velocities at the times `n dt` up to `t_end` (a [`WaveRecord`]),
    /// equal to the sums over the wave components to rounding; other times still use the sums.
    /// Without a sea, or when the sea's frequencies are not on a grid commensurate with `dt`,
    /// nothing changes.
    pub fn with_wave_record(&mut self, dt: f64, t_end: f64) {
        let Some((cache, kin)) = &self.kinematics else {
            return;
        };
        let mut coefficients = Vec::new();
        let mut first = Vec::with_capacity(kin.len());
        for n in 0..kin.len() {
            first.push(kin.velocity_transfer(n).map(|(uh, uz)| {
                coefficients.push(uh);
                coefficients.push(uz);
                coefficients.len() - 2
            }));
        }
        self.record =
            WaveRecord::build(cache.frequencies(), &coefficients, dt, t_end).map(|r| (r, first));
        self.fluid_time = None;
        self.fluid_serial = None;
    }

    /// The wave phasors (advanced by recurrence) and the fluid velocities cached on them.
    pub fn save_memory(&self) -> Result<Vec<u8>, fwt_core::SubsystemError> {
        fwt_core::checkpoint::encode(&(
            self.kinematics.as_ref().map(|(cache, _)| cache),
            &self.fluid,
            self.fluid_time,
            self.fluid_serial,
        ))
    }

    /// Restores what [`Self::save_memory`] wrote, on a model of the same members and sea.
    pub fn restore_memory(&mut self, bytes: &[u8]) -> Result<(), fwt_core::SubsystemError> {
        type Saved = (
            Option<PhasorCache>,
            Vec<Vector3<f64>>,
            Option<f64>,
            Option<u64>,
        );
        let (phasors, fluid, time, serial): Saved = fwt_core::checkpoint::decode(bytes, "drag")?;
        if fluid.len() != self.fluid.len() || phasors.is_some() != self.kinematics.is_some() {
            return Err(fwt_core::SubsystemError::Failed(
                "the checkpointed drag state has other nodes or another sea than this model".into(),
            ));
        }
        if let (Some((cache, _)), Some(p)) = (&mut self.kinematics, phasors) {
            *cache = p;
        }
        self.fluid = fluid;
        self.fluid_time = time;
        self.fluid_serial = serial;
        Ok(())
    }

    fn update_fluid(&mut self, t: f64) {
        if self.fluid_time == Some(t) {
            return;
        }
        if let (Some((record, first)), Some((_, kin))) = (&self.record, &self.kinematics)
            && let Some(row) = record.at(t)
        {
            let [cb, sb] = kin.direction();
            for (f, c) in self.fluid.iter_mut().zip(first) {
                *f = match *c {
                    Some(c) => Vector3::new(row[c] * cb, row[c] * sb, row[c + 1]),
                    None => Vector3::zeros(),
                };
            }
            self.fluid_serial = None;
            self.fluid_time = Some(t);
            return;
        }
        if let Some((cache, kin)) = &mut self.kinematics {
            // A time within the phasor cache's tolerance of the last one (the output time and
            // the step's time differ in the last bits) maps to the same phasors: the same velocities.
            let (serial, p) = cache.entry(t);
            if self.fluid_serial != Some(serial) {
                kin.velocities(p, &mut self.scratch, &mut self.velocities);
                for (f, v) in self.fluid.iter_mut().zip(&self.velocities) {
                    *f = Vector3::from(*v);
                }
                self.fluid_serial = Some(serial);
            }
        }
        self.fluid_time = Some(t);
    }

    /// The wave particle velocity (m/s) at each node's undisplaced position at time `t`
    /// (zero above the still-water level and in still water), in node order (members in order,
    /// start to end).
    pub fn fluid_velocity(&mut self, t: f64) -> Vec<Vector3<f64>> {
        self.update_fluid(t);
        self.fluid[..self.nodes.len()].to_vec()
    }

    /// Drag loads `[F; M]` about the platform reference point, earth components, at time `t` for
    /// the platform motion `m`.
    pub fn loads(&mut self, t: f64, m: &RigidMotion) -> Vector6<f64> {
        self.update_fluid(t);
        let rot = m.orientation.to_rotation_matrix();
        let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
        for (node, u) in self.nodes.iter().zip(&self.fluid) {
            if node.length == 0.0 {
                continue;
            }
            let axis = &self.axes[node.member];
            let r = rot * node.p0;
            let vr = u - (m.velocity + m.angular_velocity.cross(&r));
            let a = axis.transverse * vr;
            let f = a * (axis.coefficient * a.norm() * node.length);
            force += f;
            moment += r.cross(&f) + (axis.k * node.offset).cross(&f);
        }
        for (plate, u) in self.plates.iter().zip(&self.fluid[self.nodes.len()..]) {
            let r = rot * plate.p0;
            let vr = u - (m.velocity + m.angular_velocity.cross(&r));
            let vn = vr.dot(&plate.normal);
            let f = plate.normal * (plate.coefficient * vn.abs() * vn);
            force += f;
            moment += r.cross(&f);
        }
        Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
    }
}

/// Subsystem: input `platform_motion` (`Motion(1)`), output `drag_loads` (`Loads(1)` about the
/// platform reference point, earth components), channels `MrsnFDxi, MrsnFDyi, MrsnFDzi,
/// MrsnMDxi, MrsnMDyi, MrsnMDzi` (N, N-m): the sum over all members. HydroDyn has no such
/// channel; its `HydroF*`/`HydroM*` total includes these loads, so HydroDyn's `HydroFxi` is this
/// crate's `HydroFxi + MrsnFDxi`.
pub struct MorisonDrag {
    name: String,
    model: DragModel,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    channels: Vec<ChannelSpec>,
}

/// The channel names of [`MorisonDrag`].
pub fn drag_channels() -> Vec<ChannelSpec> {
    load_channels("Mrsn")
        .into_iter()
        .map(|c| {
            // `MrsnFxi` -> `MrsnFDxi` (HydroDyn's `FD` for drag), `MrsnMxi` -> `MrsnMDxi`.
            let (head, tail) = c.name.split_at(5);
            ChannelSpec::new(format!("{head}D{tail}"), c.unit)
        })
        .collect()
}

impl MorisonDrag {
    pub fn new(name: impl Into<String>, model: DragModel) -> Self {
        let nominal = model
            .axes
            .iter()
            .map(|a| a.coefficient)
            .sum::<f64>()
            .max(1.0);
        MorisonDrag {
            name: name.into(),
            model,
            inputs: vec![
                PortSpec::motion("platform_motion", 1)
                    .at("platform reference point")
                    .describe("platform motion"),
            ],
            outputs: vec![
                PortSpec::loads("drag_loads", 1)
                    .at("platform reference point")
                    .nominal(nominal)
                    .describe("viscous drag of the Morison members about the reference point, earth components"),
            ],
            channels: drag_channels(),
        }
    }

    fn evaluate(&mut self, t: f64, flat: &[f64]) -> Result<Vector6<f64>, SubsystemError> {
        if !flat.iter().all(|v| v.is_finite()) {
            return Err(SubsystemError::InvalidInput {
                port: "platform_motion".into(),
                reason: "non-finite motion component".into(),
            });
        }
        let f = self.model.loads(t, &RigidMotion::read(flat));
        if !f.iter().all(|v| v.is_finite()) {
            return Err(SubsystemError::NonFinite {
                what: format!("{} drag_loads", self.name),
            });
        }
        Ok(f)
    }
}

impl Subsystem for MorisonDrag {
    fn save_state(&self) -> Result<Vec<u8>, SubsystemError> {
        self.model.save_memory()
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), SubsystemError> {
        self.model.restore_memory(bytes)
    }

    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn outputs(
        &mut self,
        state: &StateView,
        inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let f = self.evaluate(state.t, inputs.port(0))?;
        outputs.port(0).copy_from_slice(f.as_slice());
        Ok(())
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    fn write_channels(&mut self, state: &StateView, inputs: PortValues, values: &mut [f64]) {
        let f = self
            .evaluate(state.t, inputs.port(0))
            .unwrap_or_else(|_| Vector6::repeat(f64::NAN));
        values[..6].copy_from_slice(f.as_slice());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::waves::phasors;
    use nalgebra::{Complex, UnitQuaternion};

    const RHO: f64 = 1025.0;

    fn barge_member(elements: usize, cd_end_plate: f64) -> DragMember {
        DragMember {
            start: [0.0, 0.0, -4.0],
            end: [0.0, 0.0, 0.0],
            diameter: 45.1352,
            cd_transverse: 1.0,
            cd_end_plate,
            elements,
        }
    }

    fn moving(v: [f64; 3], w: [f64; 3]) -> RigidMotion {
        RigidMotion {
            velocity: Vector3::from(v),
            angular_velocity: Vector3::from(w),
            ..Default::default()
        }
    }

    #[test]
    fn constant_velocity_in_still_water_gives_the_textbook_drag() {
        let (d, l) = (45.1352, 4.0);
        let mut m = DragModel::new(RHO, &[barge_member(8, 0.0)], None).unwrap();
        // Transverse: F = -1/2 rho Cd D L |v| v, opposite to the motion; moment about the
        // reference point from the centre of the wetted length, z = -2 m.
        let v = [0.8, -0.3, 0.0];
        let f = m.loads(0.0, &moving(v, [0.0; 3]));
        let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
        for j in 0..2 {
            let expected = -0.5 * RHO * d * l * speed * v[j];
            assert!(
                (f[j] / expected - 1.0).abs() < 1e-12,
                "F{j}: {} vs {expected}",
                f[j]
            );
        }
        assert_eq!(f[2], 0.0);
        // M = r x F with r = (0, 0, -2): Mx = -z Fy... = (r_y F_z - r_z F_y, r_z F_x - r_x F_z).
        assert!((f[3] - 2.0 * f[1]).abs() < 1e-9 * f[1].abs());
        assert!((f[4] + 2.0 * f[0]).abs() < 1e-9 * f[0].abs());
        // Axial motion: no transverse drag; the end plates (both in the water, the top one at
        // the still-water level as in HydroDyn) each give 1/4 rho AxCd A |v| v against it.
        let mut m = DragModel::new(RHO, &[barge_member(8, 1.0)], None).unwrap();
        let w = 0.3;
        let f = m.loads(0.0, &moving([0.0, 0.0, w], [0.0; 3]));
        let area = 0.25 * std::f64::consts::PI * d * d;
        let expected = -2.0 * 0.25 * RHO * area * w * w;
        assert!(
            (f[2] / expected - 1.0).abs() < 1e-12,
            "{} vs {expected}",
            f[2]
        );
        assert!(f[0] == 0.0 && f[1] == 0.0 && f[3] == 0.0 && f[4] == 0.0);
        // Sinking (w < 0) reverses the force: quadratic with the sign of the velocity.
        let g = m.loads(0.0, &moving([0.0, 0.0, -w], [0.0; 3]));
        assert!((g[2] + f[2]).abs() < 1e-9 * f[2].abs());
        // A member crossing the still-water level is loaded on its wetted length only, and
        // only the submerged end plate acts.
        let mut cross = barge_member(10, 1.0);
        cross.start = [0.0, 0.0, -3.0];
        cross.end = [0.0, 0.0, 2.0];
        let mut m = DragModel::new(RHO, &[cross], None).unwrap();
        let f = m.loads(0.0, &moving([0.5, 0.0, 0.0], [0.0; 3]));
        let expected = -0.5 * RHO * d * 3.0 * 0.25;
        assert!(
            (f[0] / expected - 1.0).abs() < 1e-12,
            "{} vs {expected}",
            f[0]
        );
        assert!((f[4] + 1.5 * f[0]).abs() < 1e-9 * f[0].abs());
        let f = m.loads(0.0, &moving([0.0, 0.0, w], [0.0; 3]));
        assert!((f[2] / (-0.25 * RHO * area * w * w) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rotation_drags_with_the_local_velocity_and_the_loads_follow_the_reference_point() {
        // Pitch rate q about the reference point: a node at depth z moves with u = q z along x
        // (omega x r = (q z, 0, 0) for r = (0, 0, z)); drag per length -1/2 rho Cd D |q z| q z.
        // Exact integrals over z in [-4, 0]: F = -1/2 rho Cd D q|q| int z|z| dz = +1/2 rho Cd D q|q| 64/3,
        // My = int z f dz = -1/2 rho Cd D q|q| int z^2 |z| dz ... computed by the model with many strips.
        let (d, q) = (45.1352, 0.05);
        let c = 0.5 * RHO * d;
        let mut m = DragModel::new(RHO, &[barge_member(4000, 0.0)], None).unwrap();
        let f = m.loads(0.0, &moving([0.0; 3], [0.0, q, 0.0]));
        // int_{-4}^0 (q z)|q z| dz = -q|q| 64/3 ; F = -c * that.
        let fx = c * q * q.abs() * 64.0 / 3.0;
        assert!((f[0] / fx - 1.0).abs() < 1e-6, "{} vs {fx}", f[0]);
        // My = int z * f_x dz with f_x = -c q|q| z|z|: int z^2 |z| = 64 over [-4, 0].
        let my = -c * q * q.abs() * 64.0;
        assert!((f[4] / my - 1.0).abs() < 1e-6, "{} vs {my}", f[4]);
        // Same loads, platform displaced by 10 m surge: moment about the displaced reference
        // point is unchanged (loads are about the moving reference point).
        let mut shifted = moving([0.0; 3], [0.0, q, 0.0]);
        shifted.position = Vector3::new(10.0, 0.0, 0.0);
        let g = m.loads(0.0, &shifted);
        assert!((g - f).norm() < 1e-9 * f.norm());
        // A yawed platform keeps the axis vertical and the transverse drag the same.
        let mut yawed = moving([0.4, 0.0, 0.0], [0.0; 3]);
        yawed.orientation = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.7);
        let a = m.loads(0.0, &yawed);
        let b = m.loads(0.0, &moving([0.4, 0.0, 0.0], [0.0; 3]));
        assert!((a - b).norm() < 1e-9 * b.norm());
    }

    #[test]
    fn strip_refinement_converges_at_second_order_in_waves() {
        // A fixed member in a two-component sea: the load is the integral of the drag of the
        // Airy velocity profile; the node lumping is the trapezoidal rule, second order.
        let waves = WaveTrain {
            omega: vec![0.6, 1.4],
            amplitude: vec![Complex::new(1.2, 0.3), Complex::new(-0.2, 0.4)],
        };
        let sea = DragSea {
            waves: &waves,
            heading: 0.0,
            depth: 150.0,
            g: 9.80665,
        };
        let at_rest = RigidMotion::default();
        let t = 4.2;
        let loads = |n: usize| {
            DragModel::new(RHO, &[barge_member(n, 0.0)], Some(sea))
                .unwrap()
                .loads(t, &at_rest)
        };
        // Reference: Gauss-Legendre (5 points on each of 64 sub-intervals) of the continuous
        // integrand, with the velocity profile from the kinematics at those depths.
        let gl = [
            (0.0, 128.0 / 225.0),
            (-0.538_469_310_105_683, 0.478_628_670_499_366),
            (0.538_469_310_105_683, 0.478_628_670_499_366),
            (-0.906_179_845_938_664, 0.236_926_885_056_189),
            (0.906_179_845_938_664, 0.236_926_885_056_189),
        ];
        let mut zs = Vec::new();
        let mut ws = Vec::new();
        let sub = 64;
        let h = 4.0 / sub as f64;
        for s in 0..sub {
            let mid = -4.0 + (s as f64 + 0.5) * h;
            for (x, w) in gl {
                zs.push([0.0, 0.0, mid + 0.5 * h * x]);
                ws.push(0.5 * h * w);
            }
        }
        let kin = PointKinematics::new(&waves, 0.0, 150.0, 9.80665, &zs).unwrap();
        let mut p = Vec::new();
        phasors(&waves.omega, t, &mut p);
        let c = 0.5 * RHO * 45.1352;
        let (mut fx, mut my) = (0.0, 0.0);
        for (n, w) in ws.iter().enumerate() {
            let u = kin.velocity(n, &p)[0];
            fx += w * c * u.abs() * u;
            my += w * zs[n][2] * c * u.abs() * u;
        }
        let errors: Vec<(f64, f64)> = [2, 4, 8, 16, 32]
            .iter()
            .map(|&n| {
                let f = loads(n);
                ((f[0] - fx).abs() / fx.abs(), (f[4] - my).abs() / my.abs())
            })
            .collect();
        eprintln!("strip refinement, relative errors (Fx, My) for 2..32 strips: {errors:?}");
        for w in errors.windows(2) {
            // Halving the strip length divides the error by about 4.
            assert!(w[1].0 < w[0].0 / 3.5 && w[1].1 < w[0].1 / 3.5, "{errors:?}");
        }
        assert!(errors[4].0 < 1e-4 && errors[4].1 < 1e-4, "{errors:?}");
        // The deck's 8 strips (MDivSize 0.5 m) are within 0.1 % here.
        assert!(errors[2].0 < 1e-3, "{errors:?}");
        // Waves along +x push the member along +x at a crest-following phase: the sign of the
        // load is the sign of the velocity at the surface.
        let u0 = kin.velocity(zs.len() - 1, &p)[0];
        assert_eq!(loads(8)[0].signum(), u0.signum());
    }

    #[test]
    fn invalid_members_are_refused() {
        let mut m = barge_member(8, 0.0);
        m.end = m.start;
        assert!(DragModel::new(RHO, &[m], None).is_err());
        let mut m = barge_member(0, 0.0);
        assert!(DragModel::new(RHO, std::slice::from_ref(&m), None).is_err());
        m.elements = 8;
        m.diameter = f64::NAN;
        assert!(DragModel::new(RHO, &[m], None).is_err());
        assert_eq!(
            drag_channels()
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>(),
            [
                "MrsnFDxi", "MrsnFDyi", "MrsnFDzi", "MrsnMDxi", "MrsnMDyi", "MrsnMDzi"
            ]
        );
    }
}
