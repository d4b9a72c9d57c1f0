//! A flexible blade on the hub: the [`FlexibleChain`] of one blade as a [`Subsystem`], its root
//! carried by the hub frame of the turbine (the `hub_motion` output of [`crate::RigidTurbine`]).
//!
//! ## Frames
//! Hub frame (input): x along the shaft downwind, blade 1 along z at zero azimuth, rotating with
//! the rotor. Blade `k` (0-based) of `B` has its root frame `r` (OpenFAST's blade-root frame, as
//! BeamDyn's outputs use it: z along the pitch axis root to tip, y towards the trailing edge,
//! x downwind / flapwise)
//!
//! ```text
//!   R_r = R_hub Rx(2 pi k / B) Ry(PreCone) Rz(-pitch),   p_r = p_hub + R_hub Rx(2 pi k/B) Ry(PreCone) (0, 0, HubRad),
//! ```
//!
//! rigidly attached to the hub (the root frame shares its angular velocity and acceleration).
//! The member frame of the blade's beam model is the root frame.
//!
//! ## Outputs
//! Port `root_loads`: the load the blade applies to the hub, about the hub frame's origin (the
//! rotor apex; earth frame), for [`crate::RigidTurbine`]'s `rotor_loads` inputs.
//! Channels in BeamDyn's names and units, blade-root frame `r`: `BkTipTDxr`..`zr` (m) the tip
//! translation relative to the undeflected tip, `BkTipRDxr`..`zr` (-) the tip rotation relative to
//! the undeflected orientation as Wiener-Milenkovic parameters `4 tan(phi/4) n`, `BkRootFxr`..
//! `Fzr` (N) and `BkRootMxr`..`Mzr` (N m) the root loads (the load the blade applies to the hub,
//! i.e. a positive `RootFzr` is tension). ElastoDyn's `OoPDeflk`, `IPDeflk` (m) and `RootMxck`,
//! `RootMyck` (kN-m): the tip deflection and root moments in the coned frame (the root frame
//! turned back by the pitch), and `TipDxck`, `TipDyck` (= `OoPDeflk`, `IPDeflk`, as in ElastoDyn).

use std::f64::consts::PI;

use fwt_core::rigid::{Loads, MOTION_LEN, RigidMotion};
use fwt_core::{
    ChannelSpec, DynamicsOut, EnergyReport, PortKind, PortSpec, PortValues, PortValuesMut,
    StateView, Subsystem, SubsystemError, VariableSpec,
};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::StructError;
use crate::flexible_chain::{ChainPoint, FlexibleChain, ResidualCache};

/// Where the blade sits on the hub.
#[derive(Clone, Debug, PartialEq)]
pub struct BladeMounting {
    /// Blade index, 0-based (channels are numbered from 1).
    pub index: usize,
    /// Number of blades (spacing 2 pi / B).
    pub blades: usize,
    /// Hub radius: root distance from the apex along the coned axis (m).
    pub hub_radius: f64,
    /// Precone (rad, OpenFAST sign: negative cones the blades upwind).
    pub precone: f64,
    /// Blade pitch, held (rad, positive to feather).
    pub pitch: f64,
    /// Gravity acceleration magnitude, acting along -Z (m/s^2).
    pub gravity: f64,
}

/// One flexible blade as a subsystem (see the module documentation).
pub struct FlexibleBlade {
    name: String,
    chain: FlexibleChain,
    mounting: BladeMounting,
    coordinates: Vec<VariableSpec>,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    channels: Vec<ChannelSpec>,
    initial_q: Vec<f64>,
    length: f64,
    cache: ResidualCache,
}

/// The fixed rotation from the hub frame to blade `index`'s root frame, and the root position in
/// the hub frame.
fn root_in_hub(m: &BladeMounting) -> (Matrix3<f64>, Vector3<f64>) {
    let azimuth = 2.0 * PI * m.index as f64 / m.blades as f64;
    let coned = Rotation3::from_axis_angle(&Vector3::x_axis(), azimuth)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), m.precone);
    let r = coned * Rotation3::from_axis_angle(&Vector3::z_axis(), -m.pitch);
    (r.into_inner(), coned * Vector3::new(0.0, 0.0, m.hub_radius))
}

/// The root frame's motion from the hub's.
pub fn root_motion(hub: &RigidMotion, mounting: &BladeMounting) -> RigidMotion {
    let (r_rel, d_hub) = root_in_hub(mounting);
    let mut root = crate::flexible_tower::attached(hub, &d_hub);
    root.orientation = hub.orientation
        * UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r_rel));
    root
}

/// Wiener-Milenkovic parameters `4 tan(phi/4) n` of a rotation matrix.
pub fn wiener_milenkovic(r: &Matrix3<f64>) -> Vector3<f64> {
    let rot = Rotation3::from_matrix_unchecked(*r);
    match rot.axis_angle() {
        Some((axis, angle)) => axis.into_inner() * (4.0 * (angle / 4.0).tan()),
        None => Vector3::zeros(),
    }
}

/// The coordinates of a chain named `name` (`name.s<k>.ux`, ... `.m<j>`) with their scales: 1 cm
/// (or 1 mrad) of tip motion; a mode's amplitude giving 1 cm of nodal translation or 1 mrad of
/// rotation, whichever comes first; the residual by the elastic force of that motion.
pub(crate) fn chain_coordinates(name: &str, chain: &FlexibleChain) -> Vec<VariableSpec> {
    let mut coordinates = Vec::new();
    for (k, link) in chain.links.iter().enumerate() {
        // Scales: 1 cm (or 1 mrad) of tip motion; a mode's amplitude giving 1 cm of nodal
        // translation or 1 mrad of rotation, whichever comes first; the residual by the
        // elastic force of that motion.
        for j in 0..link.n {
            let label = match j {
                0 => "ux".to_string(),
                1 => "uy".to_string(),
                2 => "uz".to_string(),
                3 => "rx".to_string(),
                4 => "ry".to_string(),
                5 => "rz".to_string(),
                m => format!("m{}", m - 5),
            };
            let nominal = if j < 6 {
                if j < 3 { 1e-2 } else { 1e-3 }
            } else {
                // a torsion mode barely translates the axis: its rotation sets the scale
                let peak = |rotation: bool| {
                    (0..link.recovery.nrows())
                        .filter(|i| (i % 6 >= 3) == rotation)
                        .map(|i| link.recovery[(i, j)].abs())
                        .fold(0.0, f64::max)
                };
                let (pt, pr) = (peak(false), peak(true));
                let by = |scale: f64, p: f64| if p > 0.0 { scale / p } else { f64::INFINITY };
                let n = by(1e-2, pt).min(by(1e-3, pr));
                if n.is_finite() { n } else { 1.0 }
            };
            let kjj = chain.link_stiffness(k)[(j, j)].abs();
            coordinates.push(VariableSpec::new(
                format!("{name}.s{}.{label}", k + 1),
                if (3..6).contains(&j) { "rad" } else { "m" },
                nominal,
                (kjj * nominal).max(1.0),
            ));
        }
    }
    coordinates
}

impl FlexibleBlade {
    /// A blade named `name` (e.g. `"blade1"`), from its chain and mounting. `initial_q` is the
    /// initial deflection (zeros, or a quasi-static solution from [`FlexibleBlade::static_deflection`]).
    pub fn new(
        name: &str,
        chain: FlexibleChain,
        mounting: BladeMounting,
        length: f64,
    ) -> Result<Self, StructError> {
        if mounting.blades == 0 || mounting.index >= mounting.blades {
            return Err(StructError::invalid(
                "blade index",
                format!("blade {} of {}", mounting.index + 1, mounting.blades),
            ));
        }
        for (v, what) in [
            (mounting.hub_radius, "hub radius"),
            (mounting.precone, "precone"),
            (mounting.pitch, "pitch"),
            (mounting.gravity, "gravity"),
        ] {
            if !v.is_finite() {
                return Err(StructError::invalid(what, "must be finite"));
            }
        }
        let coordinates = chain_coordinates(name, &chain);
        let b = mounting.index + 1;
        let mut channels = Vec::new();
        for (what, unit) in [
            ("TipTD", "m"),
            ("TipRD", "-"),
            ("RootF", "N"),
            ("RootM", "N-m"),
        ] {
            for axis in ["x", "y", "z"] {
                channels.push(ChannelSpec::new(format!("B{b}{what}{axis}r"), unit));
            }
        }
        // ElastoDyn's: tip deflection and root moments in the coned (unpitched) frame
        for (n, unit) in [
            (format!("OoPDefl{b}"), "m"),
            (format!("IPDefl{b}"), "m"),
            (format!("RootMxc{b}"), "kN-m"),
            (format!("RootMyc{b}"), "kN-m"),
            (format!("TipDxc{b}"), "m"),
            (format!("TipDyc{b}"), "m"),
        ] {
            channels.push(ChannelSpec::new(n, unit));
        }
        let n = chain.n_coordinates();
        Ok(FlexibleBlade {
            name: name.to_string(),
            chain,
            mounting,
            coordinates,
            inputs: vec![PortSpec::motion("hub_motion", 1).at("hub frame")],
            outputs: vec![PortSpec::loads("root_loads", 1).at("rotor apex")],
            channels,
            initial_q: vec![0.0; n],
            length,
            cache: ResidualCache::default(),
        })
    }

    /// Sets the initial deflection.
    pub fn with_initial_deflection(mut self, q: Vec<f64>) -> Result<Self, StructError> {
        if q.len() != self.chain.n_coordinates() || q.iter().any(|v| !v.is_finite()) {
            return Err(StructError::invalid(
                "initial deflection",
                format!("{} finite values needed", self.chain.n_coordinates()),
            ));
        }
        self.initial_q = q;
        Ok(self)
    }

    pub fn chain(&self) -> &FlexibleChain {
        &self.chain
    }

    pub fn mounting(&self) -> &BladeMounting {
        &self.mounting
    }

    fn gravity(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -self.mounting.gravity)
    }

    /// Quasi-static deflection for a hub moving as `hub` (its velocities and accelerations
    /// included: centrifugal and gravity loads), the elastic coordinates at rest relative to the
    /// root (as BeamDyn's `QuasiStaticInit`; see [`FlexibleChain::static_deflection`]).
    pub fn static_deflection(&self, hub: &RigidMotion) -> Result<Vec<f64>, StructError> {
        let root = root_motion(hub, &self.mounting);
        let scales: Vec<f64> = self.coordinates.iter().map(|c| c.nominal).collect();
        self.chain
            .static_deflection(&root, &self.gravity(), &[], &scales)
            .map_err(|e| StructError::invalid("quasi-static initial deflection", e.to_string()))
    }
}

impl Subsystem for FlexibleBlade {
    fwt_core::stateless_checkpoint!();

    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn coordinates(&self) -> &[VariableSpec] {
        &self.coordinates
    }
    fn initial_conditions(&self, q: &mut [f64], _qd: &mut [f64], _x: &mut [f64]) {
        q.copy_from_slice(&self.initial_q);
    }

    fn outputs(
        &mut self,
        s: &StateView,
        inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let load = self.root_load(s.q, s.qd, s.qdd, inputs.port(0))?;
        load.write(outputs.port(0));
        Ok(())
    }

    fn dynamics(
        &mut self,
        s: &StateView,
        inputs: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        self.evaluate(s.q, s.qd, s.qdd, inputs.port(0))?;
        out.residual.copy_from_slice(&self.cache.residual);
        Ok(())
    }

    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    fn write_channels(&mut self, s: &StateView, inputs: PortValues, v: &mut [f64]) {
        self.channel_values(s.q, s.qd, s.qdd, inputs.port(0), &Loads::default(), v);
    }

    /// The chain's kinetic, gravitational and strain energy, its structural damping, and the
    /// power the hub puts in through the root, `-(root load) . (v_hub, omega_hub)` (the pitch
    /// is held, so it does no work).
    fn energy(
        &mut self,
        s: &StateView,
        inputs: PortValues,
    ) -> Result<Option<EnergyReport>, SubsystemError> {
        let hub = inputs.port(0);
        let root = self.root(hub)?;
        let hub_m = RigidMotion::read(hub);
        let load = self.root_load(s.q, s.qd, s.qdd, hub)?;
        let strain = self.chain.strain_energy(s.q);
        let mut report = EnergyReport {
            stored: vec![
                (
                    "kinetic".into(),
                    self.chain.kinetic_energy(&root, s.q, s.qd),
                ),
                (
                    "gravity".into(),
                    self.chain.potential_energy(&root, s.q, &self.gravity()) - strain,
                ),
                ("blade_strain".into(), strain),
            ],
            ..Default::default()
        };
        report.dissipation("blade_damping", self.chain.damping_power(s.q, s.qd));
        report.port(
            "hub_motion",
            -(load.force.dot(&hub_m.velocity) + load.moment.dot(&hub_m.angular_velocity)),
        );
        Ok(Some(report))
    }
}

impl FlexibleBlade {
    /// Brings `self.cache` (the chain's residual, root reaction and kinematics) to this state,
    /// the hub moving as `hub`.
    fn evaluate(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        hub: &[f64],
    ) -> Result<(), SubsystemError> {
        let root = self.root(hub)?;
        let g = self.gravity();
        let name = &self.name;
        let mut key = hub.to_vec();
        key.push(self.mounting.pitch);
        self.cache
            .evaluate(&self.chain, q, qd, qdd, &key, &root, &g, &[])
            .map(|_| ())
            .ok_or_else(|| SubsystemError::NonFinite {
                what: format!("{name} residual"),
            })
    }

    fn root(&self, hub: &[f64]) -> Result<RigidMotion, SubsystemError> {
        if hub.len() < MOTION_LEN || hub.iter().any(|v| !v.is_finite()) {
            return Err(SubsystemError::InvalidInput {
                port: "hub_motion".into(),
                reason: "missing or non-finite hub motion".into(),
            });
        }
        Ok(root_motion(&RigidMotion::read(hub), &self.mounting))
    }

    /// The load the blade applies to the hub, about the hub frame's origin (the rotor apex),
    /// earth frame, without applied section loads.
    fn root_load(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        hub: &[f64],
    ) -> Result<Loads, SubsystemError> {
        self.evaluate(q, qd, qdd, hub)?;
        let reaction = self.cache.reaction;
        let hub_m = RigidMotion::read(hub);
        let root = root_motion(&hub_m, &self.mounting);
        let at_root = Loads {
            force: -reaction.force,
            moment: -reaction.moment,
        };
        Ok(at_root.shifted(&root.position, &hub_m.position))
    }

    /// BeamDyn's channels (see the module documentation); `applied` is the resultant of the
    /// applied section loads about the root (earth frame), which the root also carries.
    fn channel_values(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        hub: &[f64],
        applied: &Loads,
        v: &mut [f64],
    ) {
        let Ok(root) = self.root(hub) else {
            v.fill(f64::NAN);
            return;
        };
        let rr = root.orientation.to_rotation_matrix().into_inner();
        let length = self.length;
        if self.evaluate(q, qd, qdd, hub).is_err() {
            v.fill(f64::NAN);
            return;
        }
        let (kin, reaction) = (&self.cache.kinematics, self.cache.reaction);
        let tip = kin.frames.last().expect("a chain has a tip");
        let tip_r = kin.rotations.last().expect("a chain has a tip");
        let undeflected = root.position + rr * Vector3::new(0.0, 0.0, length);
        let td = rr.transpose() * (tip.position - undeflected);
        let rd = wiener_milenkovic(&(rr.transpose() * tip_r));
        // the chain returns what the support must supply; the blade loads the hub with minus that
        let f = rr.transpose() * (applied.force - reaction.force);
        let m = rr.transpose() * (applied.moment - reaction.moment);
        for i in 0..3 {
            v[i] = td[i];
            v[3 + i] = rd[i];
            v[6 + i] = f[i];
            v[9 + i] = m[i];
        }
        // coned frame c (x out of plane, y in plane): R_root = R_c Rz(-pitch), so coned
        // coordinates are Rz(-pitch) times root-frame ones
        let unpitch = Rotation3::from_axis_angle(&Vector3::z_axis(), -self.mounting.pitch);
        let (tdc, mc) = (unpitch * td, unpitch * m);
        v[12] = tdc.x;
        v[13] = tdc.y;
        v[14] = mc.x / 1000.0;
        v[15] = mc.y / 1000.0;
        // ElastoDyn's TipDxc/TipDyc are OoPDefl/IPDefl under other names
        v[16] = tdc.x;
        v[17] = tdc.y;
    }
}

/// The B flexible blades of a rotor in one subsystem, with the aerodynamic sections on the
/// deformed blades: the shape [`crate::RigidTurbine`]'s rigid sections have, for `fwt-aero`.
///
/// Ports: in `hub_motion`, `blade_pitch` (Vector(B), rad; the root frames turn with it, its rate
/// taken as zero: a held or slowly varying pitch), and with sections `section_loads`
/// (Loads(B n): lumped loads at the sections, earth frame, blade by blade); out `root_loads`
/// (Loads(B): each blade's load on the hub about the apex, *without* the section loads, so that
/// it does not depend on them: the aerodynamic hub loads, which the aerodynamics computes at
/// the deformed sections, carry that part) and with sections `section_motion` (Motion(B n):
/// position, orientation x towards the trailing edge, y upwind, z along the deformed span,
/// without pitch, velocities and accelerations). Channels: each blade's BeamDyn channels, the
/// root loads including the section loads.
pub struct FlexibleRotor {
    name: String,
    blades: Vec<FlexibleBlade>,
    sections: Vec<ChainPoint>,
    coordinates: Vec<VariableSpec>,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    channels: Vec<ChannelSpec>,
}

/// Section axes (x towards the trailing edge, y upwind, z span) in the blade-root frame's
/// (x downwind / flapwise, y towards the trailing edge, z span).
fn section_axes() -> Matrix3<f64> {
    Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
}

impl FlexibleRotor {
    /// `blades` (the same chain, mounted at each index), `section_spans`: span positions (m from
    /// the root) of the aerodynamic sections, the same on every blade (empty: no aerodynamics).
    pub fn new(
        name: &str,
        blades: Vec<FlexibleBlade>,
        section_spans: &[f64],
    ) -> Result<Self, StructError> {
        let b = blades.len();
        if b == 0 {
            return Err(StructError::invalid("flexible rotor", "no blades"));
        }
        let sections = section_spans
            .iter()
            .map(|&z| blades[0].chain.point_at(z))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| StructError::invalid("aerodynamic sections", e.to_string()))?;
        let ns = sections.len();
        let mut inputs = vec![
            PortSpec::motion("hub_motion", 1).at("hub frame"),
            PortSpec::new("blade_pitch", PortKind::Vector(b), "rad").nominal(0.1),
        ];
        let mut outputs = vec![PortSpec::loads("root_loads", b).at("rotor apex")];
        if ns > 0 {
            inputs.push(PortSpec::loads("section_loads", b * ns).at("blade sections"));
            outputs.push(PortSpec::motion("section_motion", b * ns).at("blade sections"));
        }
        Ok(FlexibleRotor {
            name: name.to_string(),
            coordinates: blades.iter().flat_map(|x| x.coordinates.clone()).collect(),
            channels: blades.iter().flat_map(|x| x.channels.clone()).collect(),
            blades,
            sections,
            inputs,
            outputs,
        })
    }

    fn n_blade(&self) -> usize {
        self.blades[0].chain.n_coordinates()
    }

    fn set_pitch(&mut self, inputs: &PortValues) -> Result<(), SubsystemError> {
        let pitch = inputs.port(1);
        if pitch.len() != self.blades.len() || pitch.iter().any(|v| !v.is_finite()) {
            return Err(SubsystemError::InvalidInput {
                port: "blade_pitch".into(),
                reason: "one finite pitch per blade needed".into(),
            });
        }
        for (b, p) in self.blades.iter_mut().zip(pitch) {
            b.mounting.pitch = *p;
        }
        Ok(())
    }
}

/// Section loads of blade `k` (from the `section_loads` input) with the points they act at.
fn section_loads<'a>(
    sections: &'a [ChainPoint],
    inputs: &PortValues,
    k: usize,
) -> Vec<(&'a ChainPoint, Loads)> {
    if sections.is_empty() {
        return Vec::new();
    }
    let ns = sections.len();
    let flat = inputs.port(2);
    sections
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let i = (k * ns + j) * fwt_core::rigid::LOADS_LEN;
            (p, Loads::read(&flat[i..i + fwt_core::rigid::LOADS_LEN]))
        })
        .collect()
}

impl Subsystem for FlexibleRotor {
    fwt_core::stateless_checkpoint!();

    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &self.inputs
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn coordinates(&self) -> &[VariableSpec] {
        &self.coordinates
    }
    fn initial_conditions(&self, q: &mut [f64], _qd: &mut [f64], _x: &mut [f64]) {
        let n = self.n_blade();
        for (k, b) in self.blades.iter().enumerate() {
            q[k * n..(k + 1) * n].copy_from_slice(&b.initial_q);
        }
    }
    fn feedthrough(&self, _output: usize, input: usize) -> bool {
        // the section loads act through the residual only
        input != 2
    }

    fn outputs(
        &mut self,
        s: &StateView,
        inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        self.set_pitch(&inputs)?;
        let n = self.n_blade();
        let hub = inputs.port(0);
        let ns = self.sections.len();
        for k in 0..self.blades.len() {
            let r = k * n..(k + 1) * n;
            let (q, qd, qdd) = (&s.q[r.clone()], &s.qd[r.clone()], &s.qdd[r]);
            let l = self.blades[k].root_load(q, qd, qdd, hub)?;
            let i = k * fwt_core::rigid::LOADS_LEN;
            l.write(&mut outputs.port(0)[i..i + fwt_core::rigid::LOADS_LEN]);
            if ns > 0 {
                let b = &mut self.blades[k];
                let pitch = b.mounting.pitch;
                b.evaluate(q, qd, qdd, hub)?;
                let unpitch = Rotation3::from_axis_angle(&Vector3::z_axis(), pitch).into_inner()
                    * section_axes();
                let out = outputs.port(1);
                for (j, p) in self.sections.iter().enumerate() {
                    let (mut m, rot) = b.chain.point_motion(&b.cache.kinematics, p, q, qd, qdd);
                    m.orientation = UnitQuaternion::from_rotation_matrix(
                        &Rotation3::from_matrix_unchecked(rot * unpitch),
                    );
                    let i = (k * ns + j) * MOTION_LEN;
                    m.write(&mut out[i..i + MOTION_LEN]);
                }
            }
        }
        Ok(())
    }

    /// The blades are independent given the hub motion: blade `k`'s coordinates, pitch, section
    /// loads, root loads and section motions form group `k`; the hub motion is shared.
    fn difference_groups(&self) -> Option<fwt_core::DifferenceGroups> {
        let b = self.blades.len();
        let (n, ns) = (self.n_blade(), self.sections.len());
        let per_blade = |k: usize, len: usize| std::iter::repeat_n(Some(k as u32), len);
        let mut inputs = vec![None; MOTION_LEN];
        inputs.extend((0..b).map(|k| Some(k as u32)));
        inputs.extend((0..b).flat_map(|k| per_blade(k, ns * fwt_core::rigid::LOADS_LEN)));
        let mut outputs: Vec<Option<u32>> = (0..b)
            .flat_map(|k| per_blade(k, fwt_core::rigid::LOADS_LEN))
            .collect();
        outputs.extend((0..b).flat_map(|k| per_blade(k, ns * MOTION_LEN)));
        Some(fwt_core::DifferenceGroups {
            coordinates: (0..b).flat_map(|k| per_blade(k, n)).collect(),
            states: Vec::new(),
            inputs,
            outputs,
        })
    }

    fn dynamics(
        &mut self,
        s: &StateView,
        inputs: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        self.set_pitch(&inputs)?;
        let n = self.n_blade();
        let hub = inputs.port(0);
        for k in 0..self.blades.len() {
            let r = k * n..(k + 1) * n;
            let (q, qd, qdd) = (&s.q[r.clone()], &s.qd[r.clone()], &s.qdd[r.clone()]);
            let loads = section_loads(&self.sections, &inputs, k);
            let b = &mut self.blades[k];
            b.evaluate(q, qd, qdd, hub)?;
            out.residual[r.clone()].copy_from_slice(&b.cache.residual);
            if !loads.is_empty() {
                b.chain
                    .add_point_loads(&b.cache.kinematics, q, &loads, &mut out.residual[r]);
            }
        }
        Ok(())
    }

    /// The blades' chains (kinetic, gravity, strain energy from [`FlexibleChain`]'s own
    /// expressions), their structural damping `-q'^T D q'`, the section loads' power on the
    /// deformed sections' motion (`F . v + M . omega`, the aerodynamic power), and the power
    /// through the hub: `-(root load) . (v_hub, omega_hub)` for the root loads this subsystem
    /// outputs (`hub_motion`) and for the section loads' resultant the hub carries besides
    /// (`section_loads_at_hub`: the turbine receives that part as the aerodynamics' hub load, so
    /// in the sum it cancels the turbine's `aero_loads` power).
    fn energy(
        &mut self,
        s: &StateView,
        inputs: PortValues,
    ) -> Result<Option<EnergyReport>, SubsystemError> {
        self.set_pitch(&inputs)?;
        let n = self.n_blade();
        let hub = inputs.port(0);
        let hub_m = RigidMotion::read(hub);
        let hub_power =
            |l: &Loads| l.force.dot(&hub_m.velocity) + l.moment.dot(&hub_m.angular_velocity);
        let (mut kinetic, mut gravity, mut strain) = (0.0, 0.0, 0.0);
        let (mut damping, mut sections, mut root, mut at_hub) = (0.0, 0.0, 0.0, 0.0);
        let mut prescribed = Vec::new();
        for k in 0..self.blades.len() {
            let r = k * n..(k + 1) * n;
            let (q, qd, qdd) = (&s.q[r.clone()], &s.qd[r.clone()], &s.qdd[r]);
            let loads = section_loads(&self.sections, &inputs, k);
            let b = &mut self.blades[k];
            let root_frame = b.root(hub)?;
            let g = b.gravity();
            let e_strain = b.chain.strain_energy(q);
            kinetic += b.chain.kinetic_energy(&root_frame, q, qd);
            gravity += b.chain.potential_energy(&root_frame, q, &g) - e_strain;
            strain += e_strain;
            damping += b.chain.damping_power(q, qd);
            root -= hub_power(&b.root_load(q, qd, qdd, hub)?);
            // The root frames turn with the pitch but its rate is taken as zero, so a pitch
            // change moves the deformed blade without a force doing the work: the audit
            // integrates this sensitivity against the pitch's change.
            let pitch = b.mounting.pitch;
            let delta = 1e-6;
            let mut blade_energy = |p: f64| {
                b.mounting.pitch = p;
                let root = root_motion(&hub_m, &b.mounting);
                b.chain.kinetic_energy(&root, q, qd) + b.chain.potential_energy(&root, q, &g)
            };
            let sensitivity =
                (blade_energy(pitch + delta) - blade_energy(pitch - delta)) / (2.0 * delta);
            b.mounting.pitch = pitch;
            prescribed.push(fwt_core::PrescribedInput {
                name: format!("blade_pitch{}", k + 1),
                value: pitch,
                sensitivity,
            });
            if !loads.is_empty() {
                b.evaluate(q, qd, qdd, hub)?;
                let kin = &b.cache.kinematics;
                for (p, l) in &loads {
                    let (m, _) = b.chain.point_motion(kin, p, q, qd, qdd);
                    sections += l.force.dot(&m.velocity) + l.moment.dot(&m.angular_velocity);
                }
                let mut scratch = vec![0.0; n];
                let applied = b.chain.add_point_loads(kin, q, &loads, &mut scratch);
                at_hub -= hub_power(&applied.shifted(&kin.frames[0].position, &hub_m.position));
            }
        }
        let mut report = EnergyReport {
            stored: vec![
                ("kinetic".into(), kinetic),
                ("gravity".into(), gravity),
                ("blade_strain".into(), strain),
            ],
            power: Vec::new(),
            prescribed,
        };
        report.dissipation("blade_damping", damping);
        report.port("hub_motion", root);
        if !self.sections.is_empty() {
            report.port("section_loads", sections);
            report.port("section_loads_at_hub", at_hub);
        }
        Ok(Some(report))
    }

    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    fn write_channels(&mut self, s: &StateView, inputs: PortValues, v: &mut [f64]) {
        if self.set_pitch(&inputs).is_err() {
            v.fill(f64::NAN);
            return;
        }
        let n = self.n_blade();
        let hub = inputs.port(0);
        let per = self.blades[0].channels.len();
        for k in 0..self.blades.len() {
            let r = k * n..(k + 1) * n;
            let (q, qd, qdd) = (&s.q[r.clone()], &s.qd[r.clone()], &s.qdd[r]);
            let mut applied = Loads::default();
            let loads = section_loads(&self.sections, &inputs, k);
            let b = &mut self.blades[k];
            if !loads.is_empty() && b.evaluate(q, qd, qdd, hub).is_ok() {
                let mut scratch = vec![0.0; n];
                applied = b
                    .chain
                    .add_point_loads(&b.cache.kinematics, q, &loads, &mut scratch);
            }
            b.channel_values(q, qd, qdd, hub, &applied, &mut v[k * per..(k + 1) * per]);
        }
    }
}
