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
//! i.e. a positive `RootFzr` is tension).

use std::f64::consts::PI;

use fwt_core::rigid::{Loads, MOTION_LEN, RigidMotion};
use fwt_core::{
    ChannelSpec, DynamicsOut, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::StructError;
use crate::flexible_chain::{FlexibleChain, ResidualCache};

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
    let rh = hub.orientation.to_rotation_matrix().into_inner();
    let d = rh * d_hub;
    let (w, a) = (hub.angular_velocity, hub.angular_acceleration);
    RigidMotion {
        position: hub.position + d,
        orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            rh * r_rel,
        )),
        velocity: hub.velocity + w.cross(&d),
        angular_velocity: w,
        acceleration: hub.acceleration + a.cross(&d) + w.cross(&w.cross(&d)),
        angular_acceleration: a,
    }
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
        let load = self.root_load(s, &inputs)?;
        load.write(outputs.port(0));
        Ok(())
    }

    fn dynamics(
        &mut self,
        s: &StateView,
        inputs: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        let e = self.evaluate(s, &inputs)?;
        out.residual.copy_from_slice(&e.residual);
        Ok(())
    }

    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    fn write_channels(&mut self, s: &StateView, inputs: PortValues, v: &mut [f64]) {
        let Ok(root) = self.root(&inputs) else {
            v.fill(f64::NAN);
            return;
        };
        let rr = root.orientation.to_rotation_matrix().into_inner();
        let kin = self.chain.kinematics(&root, s.q, s.qd, s.qdd);
        let tip = kin.frames.last().expect("a chain has a tip");
        let tip_r = kin.rotations.last().expect("a chain has a tip");
        let undeflected = root.position + rr * Vector3::new(0.0, 0.0, self.length);
        let td = rr.transpose() * (tip.position - undeflected);
        let rd = wiener_milenkovic(&(rr.transpose() * tip_r));
        let Ok(reaction) = self.evaluate(s, &inputs).map(|e| e.reaction) else {
            v.fill(f64::NAN);
            return;
        };
        // the chain returns what the support must supply; the blade loads the hub with minus that
        let f = rr.transpose() * (-reaction.force);
        let m = rr.transpose() * (-reaction.moment);
        for i in 0..3 {
            v[i] = td[i];
            v[3 + i] = rd[i];
            v[6 + i] = f[i];
            v[9 + i] = m[i];
        }
    }
}

impl FlexibleBlade {
    /// The chain's residual and root reaction at this state (cached).
    fn evaluate(
        &mut self,
        s: &StateView,
        inputs: &PortValues,
    ) -> Result<&ResidualCache, SubsystemError> {
        let root = self.root(inputs)?;
        let g = self.gravity();
        let name = &self.name;
        self.cache
            .evaluate(
                &self.chain,
                s.q,
                s.qd,
                s.qdd,
                inputs.port(0),
                &root,
                &g,
                &[],
            )
            .ok_or_else(|| SubsystemError::NonFinite {
                what: format!("{name} residual"),
            })
    }

    fn root(&self, inputs: &PortValues) -> Result<RigidMotion, SubsystemError> {
        let hub = inputs.port(0);
        if hub.len() < MOTION_LEN || hub.iter().any(|v| !v.is_finite()) {
            return Err(SubsystemError::InvalidInput {
                port: "hub_motion".into(),
                reason: "missing or non-finite hub motion".into(),
            });
        }
        Ok(root_motion(&RigidMotion::read(hub), &self.mounting))
    }

    /// The load the blade applies to the hub, about the hub frame's origin (the rotor apex),
    /// earth frame.
    fn root_load(&mut self, s: &StateView, inputs: &PortValues) -> Result<Loads, SubsystemError> {
        let reaction = self.evaluate(s, inputs)?.reaction;
        let hub = RigidMotion::read(inputs.port(0));
        let root = root_motion(&hub, &self.mounting);
        let at_root = Loads {
            force: -reaction.force,
            moment: -reaction.moment,
        };
        Ok(at_root.shifted(&root.position, &hub.position))
    }
}
