//! The rigid turbine as a small multibody chain on the platform (thesis 2.2.2, the 7-DoF model of
//! Table 2.4): platform (6 DoF, or fixed, or prescribed) carrying a rigid tower and nacelle, the
//! shaft tilted by `ShftTilt`, the rotor apex `OverHang` along it, the rotor (hub and coned blades)
//! turning about the shaft by the azimuth `psi`, and the generator turning at `N psi'` through an
//! ideal gearbox of ratio `N`. Blade pitch angles are prescribed kinematic inputs.
//!
//! ## Frames and coordinates
//! Platform (body) frame: origin at the platform reference point, axes the earth axes at zero
//! displacement, rotation `R = Rx(phi) Ry(theta) Rz(psi_yaw)` (see [`fwt_core::rigid`]). Shaft
//! axis `e = R (cos t, 0, sin t)` with `t` = `ShftTilt` (OpenFAST sign: -5 deg lifts the rotor
//! end); apex `p_a = (0, 0, TowerHt + Twr2Shft) + OverHang (cos t, 0, sin t)` in the body frame.
//! Hub frame: `R Ry(-t) Rx(psi)` (x = shaft axis, downwind; blade 1 up at `psi = 0`, rotation
//! positive about `+x`, i.e. clockwise seen from upwind). Blade `k` at azimuth
//! `psi_k = psi + 2 pi k / B` has radial unit vector `n_k = R Ry(-t) (0, -sin psi_k, cos psi_k)`
//! and span axis `s_k = cos(c) n_k + sin(c) e` (`c` = `PreCone`); its section frame (the frame
//! `fwt-aero` expects) is `x = n_k x e / |n_k x e|` (towards the trailing edge), `y = s_k x x`
//! (upwind), `z = s_k`; it turns with the rotor but does not pitch.
//!
//! Coordinates: `[PtfmSurge, PtfmSway, PtfmHeave, PtfmRoll, PtfmPitch, PtfmYaw]` when the base is
//! free, then a flexible tower's (`tower`), then `NacYaw` with a yaw bearing on it
//! (`yaw_bearing`: the nacelle frame is the tower's carried base turned about its z axis, and
//! the yaw equation is the support's axial moment against ServoDyn's spring and damper; see
//! docs/structure.md "The yaw bearing"), then `Azimuth` (and `GenAzimuth` with drivetrain
//! torsion) when the rotor speed is free. A fixed base stays at its pose; a prescribed
//! base follows given signals `q(t)` with their analytic rates; a held rotor turns at a constant
//! speed.
//!
//! ## Equations (exact for the chain; no small-angle or small-speed approximation)
//! For `B >= 3` identical, equally spaced blades the rotor's mass centre is on the shaft axis and
//! its inertia tensor is axisymmetric about it (`sum_k n_k n_k^T = B/2 (1 - e e^T)` and
//! `sum_k n_k = 0`), so the mass distribution seen from the platform does not change with `psi`.
//! Blades are line masses on their pitch axes (as ElastoDyn's rigid blades), so pitch moves no mass.
//! With `J_r` the rotor inertia about the shaft, `J_g` the generator inertia about the high-speed
//! shaft, `omega` the platform angular velocity, the kinetic energy is
//!
//! ```text
//!   T = T_body(q, q') + J_s (omega . e) psi' + 1/2 J_psi psi'^2,
//!   J_s = J_r + N J_g,   J_psi = J_r + N^2 J_g,
//! ```
//!
//! where `T_body` is that of the whole turbine frozen at its current azimuth (platform, tower,
//! nacelle, rotor and the generator's axial inertia `J_g e e^T`). Lagrange's equations give the
//! platform's Newton-Euler equations (those of [`crate::RigidBody6`], which projects the moment
//! equation with `H^T`) with the rotor's relative angular momentum `h = J_s psi' e` added,
//!
//! ```text
//!   rigid-body residual(q, q', q'';  F,  M - dh/dt),   dh/dt = J_s (psi'' e + psi' omega x e),
//!   J_psi psi'' + J_s (alpha . e) = M_aero . e - N T_gen,
//! ```
//!
//! `F`, `M` the platform loads plus the aerodynamic hub loads moved from the apex to the reference
//! point (`M_ref = M_apex + (p_apex - p_ref) x F_aero`), `alpha` the platform angular acceleration,
//! `T_gen` the generator torque on the high-speed shaft. The gyroscopic moment of the spinning rotor
//! under a platform rotation rate, `J_s psi' omega x e`, is the term that couples them. The test
//! `residual_equals_lagrange_equations_of_the_component_energies` checks these equations against
//! finite differences of the kinetic energy summed over the components at their actual azimuth
//! (blade by blade, no axisymmetry assumed).
//!
//! ## Outputs
//! Hub and blade-section motions (position, orientation, velocity, acceleration) for `fwt-aero`;
//! generator and rotor speed, measured pitch, and the floating-feedback signals ROSCO uses (tower-top
//! fore-aft acceleration, nacelle fore-aft rotational acceleration, platform pitch rate) for
//! `fwt-control`. Channels in OpenFAST names and units (ElastoDyn and ServoDyn).

use std::f64::consts::PI;

use fwt_core::rigid::{self, Loads, MOTION_LEN, RigidMotion};
use fwt_core::{
    ChannelSpec, DynamicsOut, EnergyReport, PortKind, PortSpec, PortValues, PortValuesMut,
    StateView, Subsystem, SubsystemError, VariableSpec,
};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::StructError;
use crate::mass::MassProperties;
use crate::rigid_body::RigidBody6;
use crate::turbine::{TurbineMass, TurbineMassInput};

/// A prescribed signal of one platform degree of freedom (m or rad).
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// `mean + amplitude sin(2 pi frequency t + phase)`; frequency in Hz, phase in rad.
    Sinusoid {
        mean: f64,
        amplitude: f64,
        frequency: f64,
        phase: f64,
    },
    /// Samples `(t_i, value_i)` joined by a cubic Hermite spline with Catmull-Rom slopes (C1: the
    /// rate is continuous, the acceleration piecewise linear); held constant outside.
    Series { time: Vec<f64>, value: Vec<f64> },
}

impl Signal {
    /// Value, rate and second derivative at `t`.
    pub fn evaluate(&self, t: f64) -> (f64, f64, f64) {
        match self {
            Signal::Sinusoid {
                mean,
                amplitude,
                frequency,
                phase,
            } => {
                let w = 2.0 * PI * frequency;
                let (s, c) = (w * t + phase).sin_cos();
                (
                    mean + amplitude * s,
                    amplitude * w * c,
                    -amplitude * w * w * s,
                )
            }
            Signal::Series { time, value } => series(time, value, t),
        }
    }

    /// Checks a series (increasing times, finite values, at least two samples).
    pub fn validate(&self, what: &str) -> Result<(), StructError> {
        match self {
            Signal::Sinusoid {
                mean,
                amplitude,
                frequency,
                phase,
            } => {
                if ![mean, amplitude, frequency, phase]
                    .iter()
                    .all(|v| v.is_finite())
                {
                    return Err(StructError::invalid(what, "non-finite sinusoid parameter"));
                }
                Ok(())
            }
            Signal::Series { time, value } => {
                if time.len() < 2 || time.len() != value.len() {
                    return Err(StructError::invalid(
                        what,
                        format!(
                            "a series needs at least two samples and as many times as values (got {} and {})",
                            time.len(),
                            value.len()
                        ),
                    ));
                }
                // NaN times fail `>` too and are refused here.
                if let Some(i) = (1..time.len()).find(|&i| {
                    time[i].partial_cmp(&time[i - 1]) != Some(std::cmp::Ordering::Greater)
                }) {
                    return Err(StructError::invalid(
                        what,
                        format!("times must increase (sample {i}: {} s)", time[i]),
                    ));
                }
                if time.iter().chain(value.iter()).any(|v| !v.is_finite()) {
                    return Err(StructError::invalid(what, "non-finite sample"));
                }
                Ok(())
            }
        }
    }
}

fn series(time: &[f64], value: &[f64], t: f64) -> (f64, f64, f64) {
    let n = time.len();
    if t <= time[0] {
        return (value[0], 0.0, 0.0);
    }
    if t >= time[n - 1] {
        return (value[n - 1], 0.0, 0.0);
    }
    let i = time
        .partition_point(|&ti| ti <= t)
        .saturating_sub(1)
        .min(n - 2);
    let slope = |k: usize| {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        (value[b] - value[a]) / (time[b] - time[a])
    };
    let h = time[i + 1] - time[i];
    let s = (t - time[i]) / h;
    let (p0, p1, m0, m1) = (value[i], value[i + 1], slope(i) * h, slope(i + 1) * h);
    let h00 = 2.0 * s * s * s - 3.0 * s * s + 1.0;
    let h10 = s * s * s - 2.0 * s * s + s;
    let h01 = -2.0 * s * s * s + 3.0 * s * s;
    let h11 = s * s * s - s * s;
    let v = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
    let d = (6.0 * s * s - 6.0 * s) * p0
        + (3.0 * s * s - 4.0 * s + 1.0) * m0
        + (-6.0 * s * s + 6.0 * s) * p1
        + (3.0 * s * s - 2.0 * s) * m1;
    let dd = (12.0 * s - 6.0) * p0
        + (6.0 * s - 4.0) * m0
        + (-12.0 * s + 6.0) * p1
        + (6.0 * s - 2.0) * m1;
    (v, d / h, dd / (h * h))
}

/// How the platform moves.
#[derive(Clone, Debug, PartialEq)]
pub enum BaseMotion {
    /// Six free degrees of freedom from the initial pose and rates.
    Free,
    /// Held at the initial pose.
    Fixed,
    /// Each degree of freedom follows its signal (`None`: held at the initial pose value).
    Prescribed(Box<[Option<Signal>; 6]>),
}

/// How the rotor turns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RotorSpeed {
    /// The azimuth is a coordinate, starting at this speed (rad/s).
    Free { initial: f64 },
    /// Constant speed (rad/s), no rotor equation.
    Held { speed: f64 },
}

/// Where the blade pitch comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PitchSource {
    /// Constant angles (rad).
    Fixed([f64; 3]),
    /// An input port `blade_pitch_command` (ideal actuator: the blades take the command).
    Commanded,
}

/// Where the generator torque comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GeneratorTorqueSource {
    /// Constant torque on the high-speed shaft (N m).
    Constant(f64),
    /// An input port `generator_torque`.
    Input,
}

/// Everything that defines a rigid turbine besides its mass figures.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidTurbineSettings {
    /// Gravity (m/s^2, along -Z).
    pub gravity: f64,
    /// Gearbox ratio `N` (generator speed / rotor speed).
    pub gearbox_ratio: f64,
    /// Generator inertia about the high-speed shaft (kg m^2), ElastoDyn's GenIner.
    pub generator_inertia: f64,
    /// Generator efficiency (0-1) for the electrical power channel.
    pub generator_efficiency: f64,
    pub base: BaseMotion,
    pub rotor_speed: RotorSpeed,
    /// Azimuth of blade 1 at t = 0 (rad, 0 = up).
    pub initial_azimuth: f64,
    pub pitch: PitchSource,
    pub generator_torque: GeneratorTorqueSource,
    /// Whether an `aero_loads` input (hub loads about the apex) exists.
    pub aero_loads: bool,
    /// Names of `Loads(1)` inputs acting on the platform about its reference point (free base only).
    pub platform_loads: Vec<String>,
    /// Names and sizes `(name, n)` of `Loads(n)` inputs acting on the rotor about the apex
    /// (earth frame), all `n` added to the aerodynamic loads: the root loads of flexible blades
    /// ([`crate::FlexibleBlade`]: `n = 1`; [`crate::FlexibleRotor`]: one per blade), whose mass
    /// is then carried by their chains (give the structure's blades zero mass).
    pub rotor_loads: Vec<(String, usize)>,
    /// A flexible tower between the platform and the nacelle ([`crate::FlexibleTower`]): its
    /// coordinates follow the platform's, the structure's tower mass is then carried by the
    /// chain (the structure file's tower line mass is not used) and everything above the tower
    /// top rides on its top frame. `None`: rigid tower.
    pub tower: Option<crate::FlexibleTower>,
    /// Initial platform pose `[x, y, z, roll, pitch, yaw]` (m, rad) and rates.
    pub initial_pose: [f64; 6],
    pub initial_rates: [f64; 6],
    /// Distances from the apex along the coned blade of the sections output for aerodynamics (m).
    pub section_radii: Vec<f64>,
    /// Nacelle IMU position from the tower top in the nacelle frame (m): NcIMUxn, NcIMUyn, NcIMUzn.
    pub imu_offset: [f64; 3],
    /// Drivetrain torsion (ElastoDyn DrTrDOF): a low-speed-shaft spring and damper between the
    /// rotor and the generator, which then get an azimuth each. Needs a free rotor.
    pub drivetrain_torsion: Option<DrivetrainTorsion>,
    /// The yaw bearing as a degree of freedom (ElastoDyn YawDOF with ServoDyn's yaw spring and
    /// damper, YCMode 0): the nacelle turns about the tower-top z axis relative to the tower top.
    /// Needs a flexible tower (with a rigid one the turbine is one frozen body). `None`: the
    /// bearing is rigid.
    pub yaw_bearing: Option<YawBearing>,
    /// With a free base: the platform DoFs (surge, sway, heave, roll, pitch, yaw) held at the
    /// initial pose with zero rate. `[false, true, false, true, false, true]` is the planar
    /// joint of thesis 4.4 (surge, heave and pitch free). A held DoF's equation is replaced by
    /// `M_kk q''_k = 0`: for the holonomic constraint `q_k = const` the free DoFs' equations are
    /// exactly the rows of the unconstrained ones at `q_k' = q_k'' = 0`, and the loads in a held
    /// direction are the joint's reaction.
    pub held_platform_dofs: [bool; 6],
}

/// Torsional flexibility of the drivetrain, as seen on the low-speed shaft (ElastoDyn DTTorSpr,
/// DTTorDmp).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrivetrainTorsion {
    /// N m/rad.
    pub stiffness: f64,
    /// N m s/rad.
    pub damping: f64,
}

/// The nacelle-yaw spring and damper (ServoDyn YawSpr, YawDamp, YawNeut; ElastoDyn NacYaw):
/// the bearing's moment on the nacelle about the tower-top z axis is
/// `-stiffness (yaw - neutral) - damping yaw'`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YawBearing {
    /// N m/rad.
    pub stiffness: f64,
    /// N m s/rad.
    pub damping: f64,
    /// Yaw angle at which the spring is relaxed (rad).
    pub neutral: f64,
    /// Yaw angle at t = 0 (rad); the yaw rate starts at zero.
    pub initial: f64,
}

/// Geometry of the chain in the body frame.
#[derive(Clone, Debug, PartialEq)]
struct Geometry {
    tower_top: Vector3<f64>,
    apex: Vector3<f64>,
    shaft: Vector3<f64>,
    /// Body-to-shaft rotation `Ry(-t)`.
    shaft_rotation: Matrix3<f64>,
    precone: f64,
    blades: usize,
    imu: Vector3<f64>,
}

/// Kinematics of the platform at one instant (earth components).
#[derive(Clone, Copy, Debug)]
struct BaseState {
    q: [f64; 6],
    qd: [f64; 6],
    qdd: [f64; 6],
    rotation: Matrix3<f64>,
    omega: Vector3<f64>,
    alpha: Vector3<f64>,
}

fn v3(s: &[f64]) -> Vector3<f64> {
    Vector3::new(s[0], s[1], s[2])
}

impl BaseState {
    fn new(q: [f64; 6], qd: [f64; 6], qdd: [f64; 6]) -> Self {
        let ang = v3(&q[3..]);
        let rate = v3(&qd[3..]);
        let h = rigid::angular_velocity_map(&ang);
        BaseState {
            rotation: rigid::rotation_xyz(&ang),
            omega: h * rate,
            alpha: h * v3(&qdd[3..]) + rigid::angular_acceleration_bias(&ang, &rate),
            q,
            qd,
            qdd,
        }
    }
    fn origin(&self) -> Vector3<f64> {
        v3(&self.q)
    }
    /// The frame's motion.
    fn motion(&self) -> RigidMotion {
        RigidMotion {
            position: self.origin(),
            orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                self.rotation,
            )),
            velocity: v3(&self.qd),
            angular_velocity: self.omega,
            acceleration: v3(&self.qdd),
            angular_acceleration: self.alpha,
        }
    }
    /// The base state of a frame moving as `m` (Euler x-y-z coordinates, |pitch| < 90 deg).
    fn from_motion(m: &RigidMotion) -> Self {
        let r = m.orientation.to_rotation_matrix().into_inner();
        let ang = rigid::euler_xyz_from_rotation(&r);
        let h = rigid::angular_velocity_map(&ang);
        let h_inv = h.try_inverse().unwrap_or_else(Matrix3::identity);
        let rate = h_inv * m.angular_velocity;
        let acc = h_inv * (m.angular_acceleration - rigid::angular_acceleration_bias(&ang, &rate));
        let pack = |a: Vector3<f64>, b: Vector3<f64>| [a.x, a.y, a.z, b.x, b.y, b.z];
        BaseState {
            q: pack(m.position, ang),
            qd: pack(m.velocity, rate),
            qdd: pack(m.acceleration, acc),
            rotation: r,
            omega: m.angular_velocity,
            alpha: m.angular_acceleration,
        }
    }
    /// Motion of a point fixed in the body at body-frame position `p`.
    fn point(&self, p: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let r = self.rotation * p;
        (
            self.origin() + r,
            v3(&self.qd) + self.omega.cross(&r),
            v3(&self.qdd) + self.alpha.cross(&r) + self.omega.cross(&self.omega.cross(&r)),
        )
    }
}

/// Rotor and generator state at one instant (the generator's angle, speed and acceleration in
/// low-speed-shaft terms; equal to the rotor's with a rigid drivetrain).
#[derive(Clone, Copy, Debug)]
struct RotorState {
    azimuth: f64,
    speed: f64,
    acceleration: f64,
    generator_azimuth: f64,
    generator_speed: f64,
    generator_acceleration: f64,
}

/// Input port roles.
#[derive(Clone, Debug, Default)]
struct InputIndex {
    aero: Option<usize>,
    rotor: Vec<usize>,
    generator_torque: Option<usize>,
    pitch: Option<usize>,
    platform: Vec<usize>,
}

/// Output port indices of [`RigidTurbine`].
pub mod output {
    pub const PLATFORM_MOTION: usize = 0;
    pub const HUB_MOTION: usize = 1;
    pub const SECTION_MOTION: usize = 2;
    pub const BLADE_PITCH: usize = 3;
    pub const GENERATOR_SPEED: usize = 4;
    pub const ROTOR_SPEED: usize = 5;
    pub const TOWER_TOP_FA_ACCELERATION: usize = 6;
    pub const NACELLE_FA_ANGULAR_ACCELERATION: usize = 7;
    pub const PLATFORM_PITCH_RATE: usize = 8;
}

/// The rigid turbine on its platform (see the module documentation).
pub struct RigidTurbine {
    name: String,
    settings: RigidTurbineSettings,
    geometry: Geometry,
    /// The whole turbine frozen at its azimuth, generator axial inertia included.
    body: RigidBody6,
    rotor_mass: f64,
    /// Rotor inertia about the shaft `J_r` (hub and blades).
    rotor_inertia: f64,
    /// Per platform DoF: the diagonal mass (kg, or kg m^2 about the reference point) of a held
    /// DoF's replacement equation, `None` for a free one.
    held: [Option<f64>; 6],
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    coords: Vec<VariableSpec>,
    channels: Vec<ChannelSpec>,
    index: InputIndex,
    /// With a flexible tower: the platform alone (the tower is the chain, and `body` is then
    /// what the tower top carries: nacelle, rotor, generator).
    platform_body: Option<RigidBody6>,
}

impl RigidTurbine {
    /// Builds the turbine from the mass figures (`input`) and the settings.
    pub fn new(
        name: impl Into<String>,
        input: &TurbineMassInput,
        settings: RigidTurbineSettings,
    ) -> Result<Self, StructError> {
        let mass = input.assemble()?;
        let r = &input.rotor;
        if r.blades < 3 {
            return Err(StructError::invalid(
                "rotor.blades",
                "the rigid turbine needs at least 3 blades (its rotor inertia is then axisymmetric); 1- and 2-bladed rotors are not supported",
            ));
        }
        if r.blades > 3 {
            return Err(StructError::invalid(
                "rotor.blades",
                "pitch inputs and channels are for 3 blades",
            ));
        }
        for (what, v, pos) in [
            ("gravity", settings.gravity, false),
            ("gearbox_ratio", settings.gearbox_ratio, true),
            ("generator_inertia", settings.generator_inertia, false),
        ] {
            if !v.is_finite() || v < 0.0 || (pos && v <= 0.0) {
                return Err(StructError::invalid(
                    what,
                    format!(
                        "must be finite and {}, got {v}",
                        if pos { "positive" } else { "non-negative" }
                    ),
                ));
            }
        }
        if !(settings.generator_efficiency > 0.0 && settings.generator_efficiency <= 1.0) {
            return Err(StructError::invalid(
                "generator_efficiency",
                format!("must be in (0, 1], got {}", settings.generator_efficiency),
            ));
        }
        if settings
            .section_radii
            .iter()
            .any(|v| !v.is_finite() || *v < 0.0)
        {
            return Err(StructError::invalid(
                "section_radii",
                "must be finite and >= 0",
            ));
        }
        if !matches!(settings.base, BaseMotion::Free) && !settings.platform_loads.is_empty() {
            return Err(StructError::invalid(
                "platform_loads",
                "loads on the platform need a free base (base motion fixed or prescribed takes none)",
            ));
        }
        if let BaseMotion::Prescribed(signals) = &settings.base {
            for (k, s) in signals.iter().enumerate() {
                if let Some(s) = s {
                    s.validate(&format!("base_motion dof {}", k + 1))?;
                }
            }
        }
        let tilt = r.shaft_tilt_deg.to_radians();
        let shaft_body = Vector3::new(tilt.cos(), 0.0, tilt.sin());
        let tower_top = Vector3::new(0.0, 0.0, input.tower.top_height);
        let geometry = Geometry {
            tower_top,
            apex: tower_top + Vector3::new(0.0, 0.0, r.twr2shft) + shaft_body * r.overhang,
            shaft: shaft_body,
            shaft_rotation: *Rotation3::from_axis_angle(&Vector3::y_axis(), -tilt).matrix(),
            precone: r.precone_deg.to_radians(),
            blades: r.blades,
            imu: tower_top + Vector3::from(settings.imu_offset),
        };
        let (rotor_mass, rotor_inertia) = rotor_figures(&mass, &geometry);
        let generator = MassProperties {
            mass: 0.0,
            center_of_mass: geometry.apex,
            inertia_about_cm: shaft_body * shaft_body.transpose() * settings.generator_inertia,
        };
        // With a flexible tower the body is what the tower top carries; the platform is its own
        // body and the tower's mass is in its chain.
        let (total, platform_body) = match &settings.tower {
            None => (mass.total.combine(&generator), None),
            Some(_) => {
                let mut carried = mass.nacelle.combine(&mass.hub).combine(&generator);
                for b in &mass.blades {
                    carried = carried.combine(b);
                }
                let platform = RigidBody6::new(
                    "platform",
                    mass.platform,
                    settings.gravity,
                    &[],
                    settings.initial_pose,
                    settings.initial_rates,
                );
                (carried, Some(platform))
            }
        };
        let body = RigidBody6::new(
            "body",
            total,
            settings.gravity,
            &[],
            settings.initial_pose,
            settings.initial_rates,
        );
        let mut coords = Vec::new();
        if matches!(settings.base, BaseMotion::Free) {
            coords.extend_from_slice(fwt_core::Subsystem::coordinates(&body));
        }
        if let Some(tower) = &settings.tower {
            if (tower.top_height() - input.tower.top_height).abs() > 1e-6 * tower.top_height() {
                return Err(StructError::invalid(
                    "tower",
                    format!(
                        "the flexible tower's top is at {} m, the structure's at {} m",
                        tower.top_height(),
                        input.tower.top_height
                    ),
                ));
            }
            coords.extend(tower.coordinates());
        }
        if let Some(y) = settings.yaw_bearing {
            if settings.tower.is_none() {
                return Err(StructError::invalid(
                    "yaw_bearing",
                    "needs a flexible tower (with a rigid tower the turbine is one frozen body; the yaw bearing is then rigid)",
                ));
            }
            if !(y.stiffness.is_finite()
                && y.stiffness > 0.0
                && y.damping.is_finite()
                && y.damping >= 0.0
                && y.neutral.is_finite()
                && y.initial.is_finite())
            {
                return Err(StructError::invalid(
                    "yaw_bearing",
                    format!(
                        "stiffness must be > 0, damping >= 0 and the angles finite, got {}, {}, {}, {}",
                        y.stiffness, y.damping, y.neutral, y.initial
                    ),
                ));
            }
            // What turns on the bearing, about the tower axis; a moment scale of 1 % of it
            // rad/s^2, as the azimuth's.
            let yaw_inertia = total.inertia_about(&tower_top)[(2, 2)];
            coords.push(VariableSpec::new(
                "NacYaw",
                "rad",
                0.01,
                0.01 * yaw_inertia.max(1.0),
            ));
        }
        let j_psi = rotor_inertia + settings.gearbox_ratio.powi(2) * settings.generator_inertia;
        if let RotorSpeed::Free { .. } = settings.rotor_speed {
            // A torque scale of 1 % of J_psi rad/s^2, as the platform's rotations.
            coords.push(VariableSpec::new(
                "Azimuth",
                "rad",
                0.1,
                0.01 * j_psi.max(1.0),
            ));
            if settings.drivetrain_torsion.is_some() {
                // The generator's angle in low-speed-shaft terms (ElastoDyn GeAz).
                coords.push(VariableSpec::new(
                    "GenAzimuth",
                    "rad",
                    0.1,
                    0.01 * j_psi.max(1.0),
                ));
            }
        } else if settings.drivetrain_torsion.is_some() {
            return Err(StructError::invalid(
                "drivetrain_torsion",
                "needs a free rotor (a held rotor speed leaves the drivetrain nothing to twist)",
            ));
        }
        if let Some(d) = settings.drivetrain_torsion
            && !(d.stiffness.is_finite()
                && d.stiffness > 0.0
                && d.damping.is_finite()
                && d.damping >= 0.0)
        {
            return Err(StructError::invalid(
                "drivetrain_torsion",
                format!(
                    "stiffness must be > 0 and damping >= 0, got {} and {}",
                    d.stiffness, d.damping
                ),
            ));
        }
        let weight = total.mass * settings.gravity.max(1.0);
        let mut inputs = Vec::new();
        let mut index = InputIndex::default();

        if settings.aero_loads {
            index.aero = Some(inputs.len());
            inputs.push(
                PortSpec::loads("aero_loads", 1)
                    .at("rotor apex")
                    .nominal(1e6)
                    .describe("aerodynamic loads on the rotor about the apex"),
            );
        }
        if settings.generator_torque == GeneratorTorqueSource::Input {
            index.generator_torque = Some(inputs.len());
            inputs.push(
                PortSpec::new("generator_torque", PortKind::Scalar, "N m")
                    .nominal(4e4)
                    .describe("generator torque on the high-speed shaft"),
            );
        }
        if settings.pitch == PitchSource::Commanded {
            index.pitch = Some(inputs.len());
            inputs.push(
                PortSpec::new("blade_pitch_command", PortKind::Vector(3), "rad")
                    .nominal(0.1)
                    .describe("demanded blade pitch (ideal actuator)"),
            );
        }
        for (n, count) in &settings.rotor_loads {
            index.rotor.push(inputs.len());
            inputs.push(
                PortSpec::loads(n.clone(), *count)
                    .at("rotor apex")
                    .nominal(weight * 0.1)
                    .describe("loads on the rotor about the apex (a flexible blade's root)"),
            );
        }
        for n in &settings.platform_loads {
            index.platform.push(inputs.len());
            inputs.push(
                PortSpec::loads(n.clone(), 1)
                    .at("platform reference point")
                    .nominal(weight),
            );
        }
        let n_sections = r.blades * settings.section_radii.len();
        let outputs = vec![
            PortSpec::motion("platform_motion", 1).at("platform reference point"),
            PortSpec::motion("hub_motion", 1)
                .at("rotor apex")
                .describe("hub frame: x = shaft axis downwind, rotating with the azimuth")
                .nominal(10.0),
            PortSpec::motion("section_motion", n_sections)
                .at("blade sections")
                .describe("x: towards trailing edge, y: upwind normal, z: span")
                .nominal(10.0),
            PortSpec::new("blade_pitch", PortKind::Vector(3), "rad").nominal(0.1),
            PortSpec::new("generator_speed", PortKind::Scalar, "rad/s").nominal(100.0),
            PortSpec::new("rotor_speed", PortKind::Scalar, "rad/s").nominal(1.0),
            PortSpec::new("tower_top_fa_acceleration", PortKind::Scalar, "m/s^2")
                .describe("yaw-bearing fore-aft translational acceleration, nacelle x"),
            PortSpec::new(
                "nacelle_fa_angular_acceleration",
                PortKind::Scalar,
                "rad/s^2",
            )
            .nominal(0.01)
            .describe("nacelle rotational acceleration about nacelle y (NcIMURAys)"),
            PortSpec::new("platform_pitch_rate", PortKind::Scalar, "rad/s").nominal(0.01),
        ];
        let mut channels: Vec<ChannelSpec> = fwt_core::Subsystem::channels(&body).to_vec();
        for (n, u) in [
            ("Azimuth", "deg"),
            ("RotSpeed", "rpm"),
            ("GenSpeed", "rpm"),
            ("RotAccel", "deg/s^2"),
            ("BldPitch1", "deg"),
            ("BldPitch2", "deg"),
            ("BldPitch3", "deg"),
            ("GenPwr", "kW"),
            ("RotThrust", "kN"),
            ("RotTorq", "kN-m"),
            ("NcIMURVys", "deg/s"),
            ("NcIMURAys", "deg/s^2"),
            ("NcIMUTAxs", "m/s^2"),
        ] {
            channels.push(ChannelSpec::new(n, u));
        }
        if settings.tower.is_some() {
            channels.extend(crate::flexible_tower::FlexibleTower::channels());
        }
        let held = if matches!(settings.base, BaseMotion::Free) {
            // The diagonal of the whole turbine's mass matrix at the initial pose, from the
            // residual's change with a unit acceleration (zero rates and loads).
            let q = settings.initial_pose;
            let mut r0 = [0.0; 6];
            body.residual(&q, &[0.0; 6], &[0.0; 6], &Loads::default(), &mut r0);
            std::array::from_fn(|k| {
                settings.held_platform_dofs[k].then(|| {
                    let (mut a, mut r1) = ([0.0; 6], [0.0; 6]);
                    a[k] = 1.0;
                    body.residual(&q, &[0.0; 6], &a, &Loads::default(), &mut r1);
                    r1[k] - r0[k]
                })
            })
        } else if settings.held_platform_dofs.iter().any(|&h| h) {
            return Err(StructError::invalid(
                "held_platform_dofs",
                "platform DoFs can be held only with a free base",
            ));
        } else {
            [None; 6]
        };
        Ok(RigidTurbine {
            held,
            name: name.into(),
            geometry,
            body,
            rotor_mass,
            rotor_inertia,
            inputs,
            outputs,
            coords,
            channels,
            index,
            platform_body,
            settings,
        })
    }

    /// Rotor inertia about the shaft `J_r` (kg m^2).
    pub fn rotor_inertia(&self) -> f64 {
        self.rotor_inertia
    }
    /// Rotor mass (hub and blades, kg).
    pub fn rotor_mass(&self) -> f64 {
        self.rotor_mass
    }
    /// Inertia of the azimuth equation `J_r + N^2 J_g` (low-speed shaft, kg m^2).
    pub fn drivetrain_inertia(&self) -> f64 {
        self.rotor_inertia + self.settings.gearbox_ratio.powi(2) * self.settings.generator_inertia
    }
    /// Mass properties of the whole turbine (body frame, at zero displacement).
    pub fn total_mass(&self) -> &MassProperties {
        self.body.mass_properties()
    }
    /// The settings it was built with.
    pub fn settings(&self) -> &RigidTurbineSettings {
        &self.settings
    }

    fn base_free(&self) -> bool {
        matches!(self.settings.base, BaseMotion::Free)
    }

    /// Coordinates of the flexible tower: (first index, count); (0, 0) without one.
    fn tower_slice(&self) -> (usize, usize) {
        match &self.settings.tower {
            Some(t) => (
                if self.base_free() { 6 } else { 0 },
                t.chain.n_coordinates(),
            ),
            None => (0, 0),
        }
    }

    /// The yaw bearing and the index of its coordinate (after the tower's).
    fn yaw(&self) -> Option<(YawBearing, usize)> {
        self.settings.yaw_bearing.map(|y| {
            let (o, n) = self.tower_slice();
            (y, o + n)
        })
    }

    /// The nacelle's frame: the carried base `m` of a flexible tower turned by the yaw angle
    /// about its own z axis (the tower-top axis, on which the carried base's origin lies):
    /// `R Rz(yaw)`, `omega + yaw' z`, `alpha + yaw'' z + omega x yaw' z`; the origin's motion
    /// is the carried base's. Without a yaw bearing `m` itself.
    fn yawed(&self, m: &RigidMotion, q: &[f64], qd: &[f64], qdd: &[f64]) -> RigidMotion {
        let Some((_, k)) = self.yaw() else {
            return *m;
        };
        let z = m.orientation * Vector3::z();
        let rate = z * qd[k];
        RigidMotion {
            orientation: m.orientation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[k]),
            angular_velocity: m.angular_velocity + rate,
            angular_acceleration: m.angular_acceleration
                + z * qdd[k]
                + m.angular_velocity.cross(&rate),
            ..*m
        }
    }

    /// The frame everything above the tower top (above the yaw bearing) is computed in: the
    /// platform frame with a rigid tower, the carried base of a flexible one
    /// ([`crate::flexible_tower`]) turned by the yaw angle when the bearing is a DoF.
    fn base_state(&self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) -> BaseState {
        let platform = self.platform_state(t, q, qd, qdd);
        match &self.settings.tower {
            None => platform,
            Some(tower) => {
                let (o, n) = self.tower_slice();
                let kin = tower.kinematics(
                    &platform.motion(),
                    &q[o..o + n],
                    &qd[o..o + n],
                    &qdd[o..o + n],
                );
                BaseState::from_motion(&self.yawed(&kin.carried_base, q, qd, qdd))
            }
        }
    }

    /// The platform reference frame's state.
    fn platform_state(&self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) -> BaseState {
        let pose = self.settings.initial_pose;
        match &self.settings.base {
            BaseMotion::Free => {
                let (mut a, mut b, mut c) = ([0.0; 6], [0.0; 6], [0.0; 6]);
                a.copy_from_slice(&q[..6]);
                b.copy_from_slice(&qd[..6]);
                c.copy_from_slice(&qdd[..6]);
                BaseState::new(a, b, c)
            }
            BaseMotion::Fixed => BaseState::new(pose, [0.0; 6], [0.0; 6]),
            BaseMotion::Prescribed(signals) => {
                let (mut a, mut b, mut c) = (pose, [0.0; 6], [0.0; 6]);
                for k in 0..6 {
                    if let Some(s) = &signals[k] {
                        (a[k], b[k], c[k]) = s.evaluate(t);
                    }
                }
                BaseState::new(a, b, c)
            }
        }
    }

    fn rotor_state(&self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) -> RotorState {
        match (self.settings.rotor_speed, self.settings.drivetrain_torsion) {
            (RotorSpeed::Free { .. }, None) => {
                let k = q.len() - 1;
                RotorState {
                    azimuth: q[k],
                    speed: qd[k],
                    acceleration: qdd[k],
                    generator_azimuth: q[k],
                    generator_speed: qd[k],
                    generator_acceleration: qdd[k],
                }
            }
            (RotorSpeed::Free { .. }, Some(_)) => {
                let k = q.len() - 2;
                RotorState {
                    azimuth: q[k],
                    speed: qd[k],
                    acceleration: qdd[k],
                    generator_azimuth: q[k + 1],
                    generator_speed: qd[k + 1],
                    generator_acceleration: qdd[k + 1],
                }
            }
            (RotorSpeed::Held { speed }, _) => {
                let azimuth = self.settings.initial_azimuth + speed * t;
                RotorState {
                    azimuth,
                    speed,
                    acceleration: 0.0,
                    generator_azimuth: azimuth,
                    generator_speed: speed,
                    generator_acceleration: 0.0,
                }
            }
        }
    }

    /// Rate of the rotor's and generator's angular momentum relative to the platform,
    /// `d/dt [(J_r psi_r' + N J_g psi_g') e]`.
    fn spin_momentum_rate(&self, base: &BaseState, rotor: &RotorState) -> Vector3<f64> {
        let e = self.shaft_axis(base);
        let ng = self.settings.gearbox_ratio * self.settings.generator_inertia;
        let h = self.rotor_inertia * rotor.speed + ng * rotor.generator_speed;
        let h_dot = self.rotor_inertia * rotor.acceleration + ng * rotor.generator_acceleration;
        e * h_dot + base.omega.cross(&e) * h
    }

    /// Low-speed-shaft torque carried by the torsion spring and damper (N m), with torsion.
    fn shaft_torque(&self, rotor: &RotorState) -> Option<f64> {
        self.settings.drivetrain_torsion.map(|d| {
            d.stiffness * (rotor.azimuth - rotor.generator_azimuth)
                + d.damping * (rotor.speed - rotor.generator_speed)
        })
    }

    fn pitch(&self, inputs: &PortValues) -> [f64; 3] {
        match (self.settings.pitch, self.index.pitch) {
            (PitchSource::Commanded, Some(i)) => {
                let p = inputs.port(i);
                [p[0], p[1], p[2]]
            }
            (PitchSource::Fixed(p), _) => p,
            (PitchSource::Commanded, None) => [0.0; 3],
        }
    }

    fn generator_torque(&self, inputs: &PortValues) -> f64 {
        match (self.settings.generator_torque, self.index.generator_torque) {
            (GeneratorTorqueSource::Input, Some(i)) => inputs.port(i)[0],
            (GeneratorTorqueSource::Constant(v), _) => v,
            (GeneratorTorqueSource::Input, None) => 0.0,
        }
    }

    /// Loads on the rotor about the apex: aerodynamic plus those of flexible blades.
    fn aero(&self, inputs: &PortValues) -> Loads {
        let mut l = self
            .index
            .aero
            .map(|i| Loads::read(inputs.port(i)))
            .unwrap_or_default();
        for &i in &self.index.rotor {
            for b in inputs.port(i).chunks_exact(fwt_core::rigid::LOADS_LEN) {
                let b = Loads::read(b);
                l.force += b.force;
                l.moment += b.moment;
            }
        }
        l
    }

    /// Shaft axis in earth components.
    fn shaft_axis(&self, base: &BaseState) -> Vector3<f64> {
        base.rotation * self.geometry.shaft
    }

    /// Hub motion (apex; orientation = hub frame) and the rotor's angular velocity/acceleration.
    fn hub_motion(&self, base: &BaseState, rotor: &RotorState) -> RigidMotion {
        let e = self.shaft_axis(base);
        let (position, velocity, acceleration) = base.point(&self.geometry.apex);
        let hub = base.rotation
            * self.geometry.shaft_rotation
            * Rotation3::from_axis_angle(&Vector3::x_axis(), rotor.azimuth).matrix();
        RigidMotion {
            position,
            orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                hub,
            )),
            velocity,
            angular_velocity: base.omega + e * rotor.speed,
            acceleration,
            angular_acceleration: base.alpha
                + e * rotor.acceleration
                + base.omega.cross(&e) * rotor.speed,
        }
    }

    /// Writes the section motions, blade by blade from root to tip.
    fn write_sections(
        &self,
        base: &BaseState,
        rotor: &RotorState,
        hub: &RigidMotion,
        out: &mut [f64],
    ) {
        let e = self.shaft_axis(base);
        let shaft = base.rotation * self.geometry.shaft_rotation;
        let (sc, cc) = self.geometry.precone.sin_cos();
        let nb = self.geometry.blades;
        let ns = self.settings.section_radii.len();
        for b in 0..nb {
            let psi = rotor.azimuth + 2.0 * PI * b as f64 / nb as f64;
            let radial = shaft * Vector3::new(0.0, -psi.sin(), psi.cos());
            let span = radial * cc + e * sc;
            let te = radial.cross(&e).normalize();
            let upwind = span.cross(&te);
            let frame = Matrix3::from_columns(&[te, upwind, span]);
            let orientation =
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(frame));
            for (k, &radius) in self.settings.section_radii.iter().enumerate() {
                let d = span * radius;
                let w = hub.angular_velocity;
                let at = MOTION_LEN * (b * ns + k);
                RigidMotion {
                    position: hub.position + d,
                    orientation,
                    velocity: hub.velocity + w.cross(&d),
                    angular_velocity: w,
                    acceleration: hub.acceleration
                        + hub.angular_acceleration.cross(&d)
                        + w.cross(&w.cross(&d)),
                    angular_acceleration: hub.angular_acceleration,
                }
                .write(&mut out[at..at + MOTION_LEN]);
            }
        }
    }

    /// Platform residual (6, when free) and azimuth residual (when free) for given loads.
    fn residual(
        &self,
        base: &BaseState,
        rotor: &RotorState,
        aero: &Loads,
        platform: &Loads,
        generator_torque: f64,
        r: &mut [f64],
    ) {
        if self.base_free() {
            let total = self.body_loads(base, rotor, aero, platform);
            self.body
                .residual(&base.q, &base.qd, &base.qdd, &total, &mut r[..6]);
        }
        self.rotor_residual(base, rotor, aero, generator_torque, r);
    }

    /// The rotor (and generator) equations, the last rows of `r`.
    fn rotor_residual(
        &self,
        base: &BaseState,
        rotor: &RotorState,
        aero: &Loads,
        generator_torque: f64,
        r: &mut [f64],
    ) {
        let e = self.shaft_axis(base);
        let n = self.settings.gearbox_ratio;
        let j_g = self.settings.generator_inertia;
        let j_s = self.rotor_inertia + n * j_g;
        let j_psi = self.drivetrain_inertia();
        match (self.settings.rotor_speed, self.shaft_torque(rotor)) {
            (RotorSpeed::Free { .. }, None) => {
                let k = r.len() - 1;
                r[k] = j_psi * rotor.acceleration + j_s * base.alpha.dot(&e)
                    - (aero.moment.dot(&e) - n * generator_torque);
            }
            (RotorSpeed::Free { .. }, Some(shaft)) => {
                // rotor:     J_r (psi_r'' + alpha.e)          = M_aero.e - T_shaft
                // generator: N J_g (N psi_g'' + alpha.e)      = T_shaft - N T_gen
                let k = r.len() - 2;
                r[k] = self.rotor_inertia * (rotor.acceleration + base.alpha.dot(&e))
                    - (aero.moment.dot(&e) - shaft);
                r[k + 1] = n * j_g * (n * rotor.generator_acceleration + base.alpha.dot(&e))
                    - (shaft - n * generator_torque);
            }
            (RotorSpeed::Held { .. }, _) => {}
        }
    }

    /// The tower's pass at a state: its residual into `r` (length of the tower's coordinates)
    /// under the load of what it carries (the carried body's Newton-Euler residual with no
    /// support is what the tower top supplies; minus that acts on the tower), with the platform
    /// and carried-base (nacelle) states it used, and the support's moment about the tower-top
    /// z axis (what the yaw bearing must supply).
    fn tower_pass(
        &self,
        tower: &crate::FlexibleTower,
        t: f64,
        s: &StateView,
        aero: &Loads,
        r: &mut [f64],
    ) -> (
        crate::flexible_tower::TowerPass,
        BaseState,
        BaseState,
        RotorState,
        f64,
    ) {
        let platform = self.platform_state(t, s.q, s.qd, s.qdd);
        let (o, n) = self.tower_slice();
        let pm = platform.motion();
        let kin = tower.kinematics(&pm, &s.q[o..o + n], &s.qd[o..o + n], &s.qdd[o..o + n]);
        let base = BaseState::from_motion(&self.yawed(&kin.carried_base, s.q, s.qd, s.qdd));
        let rotor = self.rotor_state(t, s.q, s.qd, s.qdd);
        let total = self.body_loads(&base, &rotor, aero, &Loads::default());
        let support = self
            .body
            .unbalanced_loads(&base.q, &base.qd, &base.qdd, &total);
        let (top, _, _) = base.point(&self.geometry.tower_top);
        // About the base origin, which lies on the tower-top z axis: the same axial moment as
        // about the tower top.
        let yaw_moment = support.moment.dot(&(base.rotation * Vector3::z()));
        let on_tower = Loads {
            force: -support.force,
            moment: -support.moment,
        }
        .shifted(&base.origin(), &top);
        let g = Vector3::new(0.0, 0.0, -self.settings.gravity);
        let pass = tower.pass(
            &pm,
            kin,
            &s.q[o..o + n],
            &s.qd[o..o + n],
            &s.qdd[o..o + n],
            &on_tower,
            &g,
            r,
        );
        (pass, platform, base, rotor, yaw_moment)
    }

    /// The equations with a flexible tower: the platform (free base) under its loads and the
    /// tower's, the tower chain under the load of what it carries, the rotor on the carried base.
    #[allow(clippy::too_many_arguments)]
    fn residual_with_tower(
        &self,
        tower: &crate::FlexibleTower,
        t: f64,
        s: &StateView,
        aero: &Loads,
        platform_loads: &Loads,
        generator_torque: f64,
        r: &mut [f64],
    ) {
        let (o, n) = self.tower_slice();
        let (pass, platform, base, rotor, yaw_moment) =
            self.tower_pass(tower, t, s, aero, &mut r[o..o + n]);
        // The bearing supplies the axial moment -k (yaw - neutral) - c yaw'.
        if let Some((y, k)) = self.yaw() {
            r[k] = yaw_moment + y.stiffness * (s.q[k] - y.neutral) + y.damping * s.qd[k];
        }
        if self.base_free() {
            let body = self.platform_body.as_ref().expect("built with the tower");
            let loads = Loads {
                force: platform_loads.force + pass.on_platform.force,
                moment: platform_loads.moment + pass.on_platform.moment,
            };
            body.residual(
                &platform.q,
                &platform.qd,
                &platform.qdd,
                &loads,
                &mut r[..6],
            );
        }
        self.rotor_residual(&base, &rotor, aero, generator_torque, r);
    }

    /// The tower's channel values at a state.
    fn tower_channels(&self, t: f64, s: &StateView, inputs: &PortValues, v: &mut [f64]) {
        let Some(tower) = &self.settings.tower else {
            return;
        };
        let mut scratch = vec![0.0; self.tower_slice().1];
        let (pass, platform, _, _, _) =
            self.tower_pass(tower, t, s, &self.aero(inputs), &mut scratch);
        let yaw = self.yaw().map_or(0.0, |(_, k)| s.q[k]);
        tower.write_channels(&platform.motion(), &pass, yaw, v);
    }

    /// The energy audit's report ([`Subsystem::energy`]): the stored energy from the chain's own
    /// expressions and the power at every input port.
    ///
    /// Stored: the frozen body (whole turbine, or with a flexible tower what the tower top
    /// carries, and the platform alone) `1/2 m v_G^2 + 1/2 omega^T I_G omega + m g z_G`; the
    /// rotor's and generator's spin relative to the body `(J_r psi_r' + N J_g psi_g') (omega . e)
    /// + 1/2 J_r psi_r'^2 + 1/2 N^2 J_g psi_g'^2`; the drivetrain spring `1/2 k (psi_r - psi_g)^2`;
    /// the flexible tower's chain (kinetic, gravity, strain). Power: rotor loads at the apex
    /// `F . v_apex + M . (omega + psi_r' e)`, platform loads `F . v_ref + M . omega`, the
    /// generator `-N T_gen psi_g'`, the drivetrain damper `-c (psi_r' - psi_g')^2` and the
    /// tower's structural damping `-q'^T D q'`.
    fn energy_report(
        &self,
        s: &StateView,
        inputs: &PortValues,
    ) -> Result<EnergyReport, SubsystemError> {
        if matches!(self.settings.base, BaseMotion::Prescribed(_)) {
            return Err(SubsystemError::Failed(
                "energy audit: a prescribed base motion does work through its support, which is not modelled; use a free or fixed base".into(),
            ));
        }
        if matches!(self.settings.rotor_speed, RotorSpeed::Held { .. }) {
            return Err(SubsystemError::Failed(
                "energy audit: a held rotor speed is driven by an unmodelled motor; use a free rotor".into(),
            ));
        }
        self.check_inputs(inputs)?;
        let platform = self.platform_state(s.t, s.q, s.qd, s.qdd);
        let base = self.base_state(s.t, s.q, s.qd, s.qdd);
        let rotor = self.rotor_state(s.t, s.q, s.qd, s.qdd);
        let mut report = EnergyReport::default();
        let body_kinetic = self.body.kinetic_energy(&base.q, &base.qd);
        let body_gravity = self.body.gravitational_energy(&base.q);
        let e = self.shaft_axis(&base);
        let (n, j_g, j_r) = (
            self.settings.gearbox_ratio,
            self.settings.generator_inertia,
            self.rotor_inertia,
        );
        let spin = (j_r * rotor.speed + n * j_g * rotor.generator_speed) * base.omega.dot(&e)
            + 0.5 * j_r * rotor.speed.powi(2)
            + 0.5 * n * n * j_g * rotor.generator_speed.powi(2);
        report.stored.push(("kinetic".into(), body_kinetic + spin));
        report.stored.push(("gravity".into(), body_gravity));
        if let Some(d) = self.settings.drivetrain_torsion {
            let twist = rotor.azimuth - rotor.generator_azimuth;
            let rate = rotor.speed - rotor.generator_speed;
            report.stored.push((
                "drivetrain_spring".into(),
                0.5 * d.stiffness * twist * twist,
            ));
            report.dissipation("drivetrain_damper", -d.damping * rate * rate);
        }
        if let Some((y, k)) = self.yaw() {
            let turn = s.q[k] - y.neutral;
            report
                .stored
                .push(("yaw_spring".into(), 0.5 * y.stiffness * turn * turn));
            report.dissipation("yaw_damper", -y.damping * s.qd[k] * s.qd[k]);
        }
        if let (Some(tower), Some(platform_body)) = (&self.settings.tower, &self.platform_body) {
            let (o, len) = self.tower_slice();
            let (q, qd) = (&s.q[o..o + len], &s.qd[o..o + len]);
            let zero = vec![0.0; len];
            let root = tower.kinematics(&platform.motion(), q, qd, &zero).root;
            let g = Vector3::new(0.0, 0.0, -self.settings.gravity);
            let strain = tower.chain.strain_energy(q);
            report.stored[0].1 += platform_body.kinetic_energy(&platform.q, &platform.qd)
                + tower.chain.kinetic_energy(&root, q, qd);
            report.stored[1].1 += platform_body.gravitational_energy(&platform.q)
                + tower.chain.potential_energy(&root, q, &g)
                - strain;
            report.stored.push(("tower_strain".into(), strain));
            report.dissipation("tower_damping", tower.chain.damping_power(q, qd));
        }
        let hub = self.hub_motion(&base, &rotor);
        let rotor_power =
            |l: &Loads| l.force.dot(&hub.velocity) + l.moment.dot(&hub.angular_velocity);
        if let Some(i) = self.index.aero {
            report.port(
                self.inputs[i].name.clone(),
                rotor_power(&Loads::read(inputs.port(i))),
            );
        }
        for &i in &self.index.rotor {
            let p: f64 = inputs
                .port(i)
                .chunks_exact(rigid::LOADS_LEN)
                .map(|b| rotor_power(&Loads::read(b)))
                .sum();
            report.port(self.inputs[i].name.clone(), p);
        }
        let omega = platform.omega;
        let v_ref = v3(&platform.qd);
        for &i in &self.index.platform {
            let l = Loads::read(inputs.port(i));
            report.port(
                self.inputs[i].name.clone(),
                l.force.dot(&v_ref) + l.moment.dot(&omega),
            );
        }
        // The generator torque acts on the high-speed shaft, turning at N psi_g'.
        let generator = -self.generator_torque(inputs) * n * rotor.generator_speed;
        match self.index.generator_torque {
            Some(i) => report.port(self.inputs[i].name.clone(), generator),
            None => report.port("generator_torque", generator),
        }
        Ok(report)
    }

    /// The loads the support must apply at the platform reference point (earth components, about
    /// the reference point's current position) to make a fixed or prescribed base move as it does,
    /// with the aerodynamic loads `aero` on the rotor; gravity included. For a free base this is
    /// the residual of its equations (zero when they hold).
    pub fn base_reaction(&self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], aero: &Loads) -> Loads {
        let base = self.base_state(t, q, qd, qdd);
        let rotor = self.rotor_state(t, q, qd, qdd);
        let total = self.body_loads(&base, &rotor, aero, &Loads::default());
        // Newton-Euler of the whole turbine with no support: what is left over is the support.
        self.body
            .unbalanced_loads(&base.q, &base.qd, &base.qdd, &total)
    }

    /// The loads on the frozen whole-turbine body about the platform reference point: the
    /// platform loads, the aerodynamic hub loads moved from the apex, and the rotor's relative
    /// angular-momentum rate as an inertial moment (`- dh/dt`).
    fn body_loads(
        &self,
        base: &BaseState,
        rotor: &RotorState,
        aero: &Loads,
        platform: &Loads,
    ) -> Loads {
        let (apex, _, _) = base.point(&self.geometry.apex);
        let aero_ref = aero.shifted(&apex, &base.origin());
        Loads {
            force: platform.force + aero_ref.force,
            moment: platform.moment + aero_ref.moment - self.spin_momentum_rate(base, rotor),
        }
    }

    fn check_inputs(&self, inputs: &PortValues) -> Result<(), SubsystemError> {
        for i in 0..inputs.len() {
            if inputs.port(i).iter().any(|v| !v.is_finite()) {
                return Err(SubsystemError::InvalidInput {
                    port: self.inputs[i].name.clone(),
                    reason: "non-finite value".into(),
                });
            }
        }
        Ok(())
    }

    /// All outputs at a state (for priming other subsystems before a coordinator exists): the flat
    /// output buffer in port order, with the pitch input (if any) given.
    pub fn outputs_at(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        pitch: [f64; 3],
    ) -> Vec<f64> {
        let offsets = fwt_core::port_offsets(&self.outputs);
        let mut y = vec![0.0; *offsets.last().unwrap_or(&0)];
        let platform = self.platform_state(t, q, qd, qdd);
        let base = self.base_state(t, q, qd, qdd);
        let rotor = self.rotor_state(t, q, qd, qdd);
        self.fill_outputs(
            &platform,
            &base,
            &rotor,
            pitch,
            PortValuesMut::new(&mut y, &offsets),
        );
        y
    }

    /// Initial coordinates and rates (as [`Subsystem::initial_conditions`] gives them).
    pub fn initial_state(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.coords.len();
        let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
        fwt_core::Subsystem::initial_conditions(self, &mut q, &mut qd, &mut []);
        (q, qd)
    }

    fn fill_outputs(
        &self,
        platform: &BaseState,
        base: &BaseState,
        rotor: &RotorState,
        pitch: [f64; 3],
        mut y: PortValuesMut,
    ) {
        platform.motion().write(y.port(output::PLATFORM_MOTION));
        let hub = self.hub_motion(base, rotor);
        hub.write(y.port(output::HUB_MOTION));
        self.write_sections(base, rotor, &hub, y.port(output::SECTION_MOTION));
        y.port(output::BLADE_PITCH).copy_from_slice(&pitch);
        y.port(output::GENERATOR_SPEED)[0] = rotor.generator_speed * self.settings.gearbox_ratio;
        y.port(output::ROTOR_SPEED)[0] = rotor.speed;
        let (_, _, a_top) = base.point(&self.geometry.tower_top);
        y.port(output::TOWER_TOP_FA_ACCELERATION)[0] = (base.rotation.transpose() * a_top)[0];
        y.port(output::NACELLE_FA_ANGULAR_ACCELERATION)[0] =
            (base.rotation.transpose() * base.alpha)[1];
        y.port(output::PLATFORM_PITCH_RATE)[0] = platform.qd[4];
    }
}

/// Rotor mass and inertia about the shaft from the assembled breakdown.
fn rotor_figures(mass: &TurbineMass, g: &Geometry) -> (f64, f64) {
    let mut parts = vec![mass.hub];
    parts.extend(mass.blades.iter().copied());
    let rotor = MassProperties::sum(parts.iter());
    let inertia = rotor.inertia_about(&g.apex);
    (rotor.mass, (g.shaft.transpose() * inertia * g.shaft)[0])
}

impl Subsystem for RigidTurbine {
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
        &self.coords
    }
    fn initial_conditions(&self, q: &mut [f64], qd: &mut [f64], _x: &mut [f64]) {
        if self.base_free() {
            q[..6].copy_from_slice(&self.settings.initial_pose);
            qd[..6].copy_from_slice(&self.settings.initial_rates);
        }
        if let Some((y, k)) = self.yaw() {
            q[k] = y.initial;
            qd[k] = 0.0;
        }
        if let RotorSpeed::Free { initial } = self.settings.rotor_speed {
            let first = if self.base_free() { 6 } else { 0 }
                + self.tower_slice().1
                + usize::from(self.yaw().is_some());
            // The generator (with torsion) starts untwisted at the rotor's angle and speed.
            for k in first..q.len() {
                q[k] = self.settings.initial_azimuth;
                qd[k] = initial;
            }
        }
    }
    /// Only the measured pitch follows an input (the command); motions follow the coordinates.
    fn feedthrough(&self, output: usize, input: usize) -> bool {
        output == output::BLADE_PITCH && Some(input) == self.index.pitch
    }
    fn outputs(
        &mut self,
        s: &StateView,
        inputs: PortValues,
        outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        self.check_inputs(&inputs)?;
        let platform = self.platform_state(s.t, s.q, s.qd, s.qdd);
        let base = self.base_state(s.t, s.q, s.qd, s.qdd);
        let rotor = self.rotor_state(s.t, s.q, s.qd, s.qdd);
        self.fill_outputs(&platform, &base, &rotor, self.pitch(&inputs), outputs);
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        inputs: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        if out.residual.is_empty() {
            return Ok(());
        }
        self.check_inputs(&inputs)?;
        let base = self.base_state(s.t, s.q, s.qd, s.qdd);
        let rotor = self.rotor_state(s.t, s.q, s.qd, s.qdd);
        let mut platform = Loads::default();
        for &i in &self.index.platform {
            let l = Loads::read(inputs.port(i));
            platform.force += l.force;
            platform.moment += l.moment;
        }
        if let Some(tower) = &self.settings.tower {
            self.residual_with_tower(
                tower,
                s.t,
                s,
                &self.aero(&inputs),
                &platform,
                self.generator_torque(&inputs),
                out.residual,
            );
        } else {
            self.residual(
                &base,
                &rotor,
                &self.aero(&inputs),
                &platform,
                self.generator_torque(&inputs),
                out.residual,
            );
        }
        // Held platform DoFs (the planar joint): the platform coordinates come first.
        for (k, m) in self.held.iter().enumerate() {
            if let Some(m) = m {
                out.residual[k] = m * s.qdd[k];
            }
        }
        Ok(())
    }
    fn energy(
        &mut self,
        s: &StateView,
        inputs: PortValues,
    ) -> Result<Option<EnergyReport>, SubsystemError> {
        self.energy_report(s, &inputs).map(Some)
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    fn write_channels(&mut self, s: &StateView, inputs: PortValues, v: &mut [f64]) {
        let platform = self.platform_state(s.t, s.q, s.qd, s.qdd);
        let base = self.base_state(s.t, s.q, s.qd, s.qdd);
        let rotor = self.rotor_state(s.t, s.q, s.qd, s.qdd);
        let nb = fwt_core::Subsystem::channels(&self.body).len();
        let view = StateView {
            t: s.t,
            q: &platform.q,
            qd: &platform.qd,
            qdd: &platform.qdd,
            x: &[],
        };
        self.body.write_channels(&view, inputs, &mut v[..nb]);
        let rpm = 30.0 / PI;
        let n = self.settings.gearbox_ratio;
        let pitch = self.pitch(&inputs);
        let tg = self.generator_torque(&inputs);
        let aero = self.aero(&inputs);
        let e = self.shaft_axis(&base);
        // Low-speed-shaft loads on the rotor side (ElastoDyn RotThrust, RotTorq): what the shaft
        // carries to accelerate the rotor against its aerodynamic loads and weight.
        let hub = self.hub_motion(&base, &rotor);
        let g = Vector3::new(0.0, 0.0, -self.settings.gravity);
        let thrust = (aero.force + self.rotor_mass * (g - hub.acceleration)).dot(&e);
        let torque =
            aero.moment.dot(&e) - self.rotor_inertia * (rotor.acceleration + base.alpha.dot(&e));
        let nacelle_omega = base.rotation.transpose() * base.omega;
        let nacelle_alpha = base.rotation.transpose() * base.alpha;
        let (_, _, a_imu) = base.point(&self.geometry.imu);
        let values = [
            rotor.azimuth.to_degrees().rem_euclid(360.0),
            rotor.speed * rpm,
            rotor.generator_speed * n * rpm,
            rotor.acceleration.to_degrees(),
            pitch[0].to_degrees(),
            pitch[1].to_degrees(),
            pitch[2].to_degrees(),
            self.settings.generator_efficiency * tg * n * rotor.generator_speed / 1000.0,
            thrust / 1000.0,
            torque / 1000.0,
            nacelle_omega[1].to_degrees(),
            nacelle_alpha[1].to_degrees(),
            (base.rotation.transpose() * a_imu)[0],
        ];
        v[nb..nb + values.len()].copy_from_slice(&values);
        let done = nb + values.len();
        self.tower_channels(s.t, s, &inputs, &mut v[done..]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nrel5mw() -> TurbineMassInput {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../cases/nrel5mw_itibarge/structure.toml"
        ))
        .expect("shipped structure file");
        toml::from_str(&text).expect("valid structure file")
    }

    fn settings(base: BaseMotion, rotor_speed: RotorSpeed) -> RigidTurbineSettings {
        RigidTurbineSettings {
            held_platform_dofs: [false; 6],
            gravity: 9.80665,
            gearbox_ratio: 97.0,
            generator_inertia: 534.116,
            generator_efficiency: 0.944,
            base,
            rotor_speed,
            initial_azimuth: 0.3,
            pitch: PitchSource::Fixed([0.0; 3]),
            generator_torque: GeneratorTorqueSource::Constant(0.0),
            aero_loads: false,
            platform_loads: vec![],
            rotor_loads: vec![],
            tower: None,
            initial_pose: [0.0; 6],
            initial_rates: [0.0; 6],
            section_radii: vec![10.0, 40.0, 63.0],
            imu_offset: [-3.09528, 0.0, 2.23336],
            drivetrain_torsion: None,
            yaw_bearing: None,
        }
    }

    #[test]
    fn rotor_inertia_is_axisymmetric_and_matches_elastodyn() {
        let input = nrel5mw();
        let t = RigidTurbine::new(
            "t",
            &input,
            settings(BaseMotion::Free, RotorSpeed::Free { initial: 1.0 }),
        )
        .unwrap();
        // ElastoDyn's summary of this deck (free_decay_pitch4.ED.sum): rotor mass 109 389.842 kg,
        // rotor inertia 38 677 040.613 kg m^2; with 97^2 x 534.116 kg m^2 of generator the
        // low-speed-shaft inertia is the deck's DISCON.IN WE_Jtot = 43 702 538.057 kg m^2.
        let j = t.rotor_inertia();
        assert!((j / 38_677_040.613 - 1.0).abs() < 1e-9, "J_r = {j}");
        assert!(
            (t.rotor_mass() / 109_389.842 - 1.0).abs() < 1e-8,
            "m_r = {}",
            t.rotor_mass()
        );
        assert!((t.drivetrain_inertia() / 43_702_538.057 - 1.0).abs() < 1e-9);
        // Axisymmetry: the rotor inertia tensor about the apex does not change with the azimuth.
        let mut a = input.clone();
        let mut inertia = Vec::new();
        for az in [0.0, 17.0, 45.0, 90.0] {
            a.rotor.azimuth_deg = az;
            let m = a.assemble().unwrap();
            let mut parts = vec![m.hub];
            parts.extend(m.blades.iter().copied());
            inertia.push(MassProperties::sum(parts.iter()).inertia_about(&t.geometry.apex));
        }
        for i in &inertia[1..] {
            assert!(
                (i - inertia[0]).norm() < 1e-9 * inertia[0].norm(),
                "{i} vs {}",
                inertia[0]
            );
        }
    }

    /// Kinetic energy of the components at their actual azimuth: the body without the rotor, the
    /// hub and each blade as rigid bodies turning at `omega + psi' e`, the generator.
    fn component_energy(t: &RigidTurbine, input: &TurbineMassInput, q: &[f64], qd: &[f64]) -> f64 {
        let base = BaseState::new(
            q[..6].try_into().unwrap(),
            qd[..6].try_into().unwrap(),
            [0.0; 6],
        );
        let (psi, psi_d) = (q[6], qd[6]);
        let mut a = input.clone();
        a.rotor.azimuth_deg = psi.to_degrees();
        let m = a.assemble().unwrap();
        let e = t.shaft_axis(&base);
        let rigid = |p: &MassProperties,
                     omega: Vector3<f64>,
                     about: Vector3<f64>,
                     v_about: Vector3<f64>| {
            // velocity of the mass centre: v_about + omega x (R (c - about))
            let arm = base.rotation * (p.center_of_mass - about);
            let v = v_about + omega.cross(&arm);
            let i = base.rotation * p.inertia_about_cm * base.rotation.transpose();
            0.5 * p.mass * v.norm_squared() + 0.5 * omega.dot(&(i * omega))
        };
        let v0 = v3(&base.qd);
        let mut energy = 0.0;
        for p in [m.platform, m.tower, m.nacelle] {
            energy += rigid(&p, base.omega, Vector3::zeros(), v0);
        }
        let (_, v_apex, _) = base.point(&t.geometry.apex);
        let omega_r = base.omega + e * psi_d;
        energy += rigid(&m.hub, omega_r, t.geometry.apex, v_apex);
        for b in &m.blades {
            energy += rigid(b, omega_r, t.geometry.apex, v_apex);
        }
        let w_g = base.omega.dot(&e) + t.settings.gearbox_ratio * psi_d;
        energy + 0.5 * t.settings.generator_inertia * w_g * w_g
    }

    #[test]
    fn residual_equals_lagrange_equations_of_the_component_energies() {
        let input = nrel5mw();
        let mut s = settings(BaseMotion::Free, RotorSpeed::Free { initial: 1.0 });
        s.gravity = 0.0;
        let t = RigidTurbine::new("t", &input, s).unwrap();
        let q0 = [0.5, -0.3, 0.2, 0.3, -0.4, 0.7, 1.1];
        let qd0 = [0.2, 0.1, -0.3, 0.05, 0.08, -0.06, 1.3];
        let qdd = [0.3, -0.2, 0.1, -0.04, 0.06, 0.02, 0.5];
        let at = |h: f64| {
            let mut q = [0.0; 7];
            let mut qd = [0.0; 7];
            for i in 0..7 {
                q[i] = q0[i] + qd0[i] * h + 0.5 * qdd[i] * h * h;
                qd[i] = qd0[i] + qdd[i] * h;
            }
            (q, qd)
        };
        let eps = 1e-5;
        let dt_dqd = |q: &[f64; 7], qd: &[f64; 7], j: usize| {
            let (mut p, mut m) = (*qd, *qd);
            p[j] += eps;
            m[j] -= eps;
            (component_energy(&t, &input, q, &p) - component_energy(&t, &input, q, &m))
                / (2.0 * eps)
        };
        let base = t.base_state(0.0, &q0, &qd0, &qdd);
        let rotor = t.rotor_state(0.0, &q0, &qd0, &qdd);
        let mut r = [0.0; 7];
        t.residual(
            &base,
            &rotor,
            &Loads::default(),
            &Loads::default(),
            0.0,
            &mut r,
        );
        let h = 1e-4;
        for j in 0..7 {
            let (qp, qdp) = at(h);
            let (qm, qdm) = at(-h);
            let ddt = (dt_dqd(&qp, &qdp, j) - dt_dqd(&qm, &qdm, j)) / (2.0 * h);
            let (mut qpj, mut qmj) = (q0, q0);
            qpj[j] += eps;
            qmj[j] -= eps;
            let dtdq = (component_energy(&t, &input, &qpj, &qd0)
                - component_energy(&t, &input, &qmj, &qd0))
                / (2.0 * eps);
            let lagrange = ddt - dtdq;
            // The energy is ~1e8 J, so finite differences carry ~1e-3 relative noise.
            let scale = 1e-4 * (1.0 + r[j].abs()) + 1e-6 * 4e7;
            assert!(
                (lagrange - r[j]).abs() < scale,
                "coordinate {j}: Lagrange {lagrange:.6e} vs residual {:.6e}",
                r[j]
            );
        }
    }

    #[test]
    fn sections_lie_on_the_coned_blades_and_move_with_the_rotor() {
        let input = nrel5mw();
        let t = RigidTurbine::new(
            "t",
            &input,
            settings(BaseMotion::Fixed, RotorSpeed::Held { speed: 1.2 }),
        )
        .unwrap();
        let y = t.outputs_at(0.0, &[], &[], &[], [0.0; 3]);
        let offsets = fwt_core::port_offsets(&t.outputs);
        let hub = RigidMotion::read(&y[offsets[1]..]);
        // Hub height 90 m (TowerHt + Twr2Shft - OverHang sin 5 deg), 5 m upwind of the tower.
        assert!((hub.position.z - 90.0).abs() < 0.01, "{}", hub.position);
        assert!((hub.position.x + 5.0).abs() < 0.01, "{}", hub.position);
        let sec = &y[offsets[2]..offsets[3]];
        for b in 0..3 {
            for k in 0..3 {
                let m = RigidMotion::read(&sec[MOTION_LEN * (b * 3 + k)..]);
                let d = m.position - hub.position;
                assert!((d.norm() - t.settings.section_radii[k]).abs() < 1e-9);
                // velocity = rotor angular velocity x arm, orthogonal to the arm
                assert!(m.velocity.dot(&d).abs() < 1e-9 * m.velocity.norm() * d.norm() + 1e-12);
                // centripetal acceleration Omega^2 times the distance to the axis
                let e = hub.orientation * Vector3::x();
                let off_axis = d - e * d.dot(&e);
                let a = m.acceleration + off_axis * 1.44;
                assert!(a.norm() < 1e-9 * (1.0 + off_axis.norm()), "{a}");
                // section axes: z along the span, y upwind (opposite to the shaft)
                let r = m.orientation.to_rotation_matrix();
                assert!((r.matrix().column(2) - d / d.norm()).norm() < 1e-12);
                assert!(r.matrix().column(1).dot(&e) < -0.99);
            }
        }
    }

    #[test]
    fn spinning_rotor_under_a_yaw_rate_needs_the_gyroscopic_moment_j_omega_psi_dot() {
        // Base yawing at a constant rate r (a linear series), rotor held at Omega: the support
        // must supply, on top of what the non-spinning turbine needs, M = J_s Omega (r z x e),
        // the classic gyroscopic moment I Omega psi_dot (about the pitch axis for e ~ x).
        let input = nrel5mw();
        let r = 0.05; // rad/s yaw rate
        let yaw = Signal::Series {
            time: vec![-10.0, 0.0, 10.0, 20.0],
            value: vec![-10.0 * r, 0.0, 10.0 * r, 20.0 * r],
        };
        let base = BaseMotion::Prescribed(Box::new([None, None, None, None, None, Some(yaw)]));
        let omega = 12.1 * PI / 30.0;
        let spinning = RigidTurbine::new(
            "t",
            &input,
            settings(base.clone(), RotorSpeed::Held { speed: omega }),
        )
        .unwrap();
        let parked =
            RigidTurbine::new("t", &input, settings(base, RotorSpeed::Held { speed: 0.0 }))
                .unwrap();
        let j_s = spinning.rotor_inertia() + 97.0 * 534.116;
        for t in [1.0, 4.0, 7.5] {
            let a = spinning.base_reaction(t, &[], &[], &[], &Loads::default());
            let b = parked.base_reaction(t, &[], &[], &[], &Loads::default());
            let base_state = spinning.base_state(t, &[], &[], &[]);
            let e = spinning.shaft_axis(&base_state);
            let expect = Vector3::new(0.0, 0.0, r).cross(&e) * (j_s * omega);
            let got = a.moment - b.moment;
            assert!(
                (got - expect).norm() < 1e-9 * expect.norm(),
                "t {t}: {got} vs {expect}"
            );
            assert!((a.force - b.force).norm() < 1e-6, "the spin adds no force");
            // magnitude J Omega psi_dot cos(tilt) (the shaft is tilted 5 deg out of the yaw plane)
            let tilt = 5f64.to_radians();
            assert!((expect.norm() / (j_s * omega * r * tilt.cos()) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn prescribed_series_interpolates_with_continuous_rate() {
        let s = Signal::Series {
            time: vec![0.0, 1.0, 2.0, 3.0],
            value: vec![0.0, 1.0, 4.0, 9.0],
        };
        s.validate("x").unwrap();
        let (v, d, _) = s.evaluate(1.5);
        // t^2 sampled: Catmull-Rom reproduces quadratics in the interior intervals
        assert!(
            (v - 2.25).abs() < 1e-12 && (d - 3.0).abs() < 1e-12,
            "{v} {d}"
        );
        let left = s.evaluate(1.0 - 1e-9).1;
        let right = s.evaluate(1.0 + 1e-9).1;
        assert!((left - right).abs() < 1e-6);
        assert!(
            Signal::Series {
                time: vec![0.0, 0.0],
                value: vec![1.0, 2.0]
            }
            .validate("x")
            .is_err()
        );
    }

    #[test]
    fn bad_settings_are_refused_with_the_field_named() {
        let input = nrel5mw();
        let mut s = settings(BaseMotion::Fixed, RotorSpeed::Held { speed: 1.0 });
        s.platform_loads = vec!["hydro_loads".into()];
        let e = RigidTurbine::new("t", &input, s).err().unwrap();
        assert_eq!(e.field, "platform_loads");
        let mut s = settings(BaseMotion::Free, RotorSpeed::Held { speed: 1.0 });
        s.gearbox_ratio = 0.0;
        assert_eq!(
            RigidTurbine::new("t", &input, s).err().unwrap().field,
            "gearbox_ratio"
        );
        let mut s = settings(BaseMotion::Free, RotorSpeed::Held { speed: 1.0 });
        s.generator_efficiency = f64::NAN;
        assert!(RigidTurbine::new("t", &input, s).is_err());
    }

    #[test]
    fn undeflected_flexible_sections_equal_the_rigid_turbine_sections() {
        use crate::beam::{BeamMember, BeamSection, ModeSelection, ReducedMember};
        use crate::{BladeMounting, FlexibleBlade, FlexibleChain, FlexibleRotor};
        let input = nrel5mw();
        let mut s = settings(BaseMotion::Free, RotorSpeed::Free { initial: 1.0 });
        s.initial_pose = [0.5, -0.3, 0.2, 0.05, -0.08, 0.3];
        s.initial_rates = [0.2, 0.1, -0.3, 0.05, 0.08, -0.06];
        s.pitch = PitchSource::Fixed([0.1, 0.2, 0.3]);
        let t = RigidTurbine::new("t", &input, s).unwrap();
        let (q, qd) = t.initial_state();
        let qdd = vec![0.3, -0.2, 0.1, -0.04, 0.06, 0.02, 0.5];
        let y = t.outputs_at(0.7, &q, &qd, &qdd, [0.1, 0.2, 0.3]);
        let off = fwt_core::port_offsets(fwt_core::Subsystem::output_ports(&t));
        let hub = &y[off[output::HUB_MOTION]..off[output::HUB_MOTION + 1]];
        let rigid = &y[off[output::SECTION_MOTION]..off[output::SECTION_MOTION + 1]];
        let r = &input.rotor;
        let length = r.tip_radius - r.hub_radius;
        let member = BeamMember::uniform(
            length,
            BeamSection::centred(300.0, 1.0, 1.0, 1e10, 1e10, 1e10, 1e9),
            12,
        )
        .unwrap();
        let reduced = ReducedMember::split_evenly(&member, 3, ModeSelection::Count(1)).unwrap();
        let chain = FlexibleChain::new(&member, &reduced).unwrap();
        let blades = (0..3)
            .map(|k| {
                let m = BladeMounting {
                    index: k,
                    blades: 3,
                    hub_radius: r.hub_radius,
                    precone: r.precone_deg.to_radians(),
                    pitch: 0.0,
                    gravity: 9.81,
                };
                FlexibleBlade::new("b", chain.clone(), m, length).unwrap()
            })
            .collect();
        let spans: Vec<f64> = [10.0, 40.0, 63.0]
            .iter()
            .map(|x| x - r.hub_radius)
            .collect();
        let mut rotor = FlexibleRotor::new("rotor", blades, &spans).unwrap();
        let n = fwt_core::Subsystem::coordinates(&rotor).len();
        let zero = vec![0.0; n];
        let in_specs = fwt_core::Subsystem::input_ports(&rotor).to_vec();
        let in_off = fwt_core::port_offsets(&in_specs);
        let mut u = vec![0.0; in_off[in_off.len() - 1]];
        u[in_off[0]..in_off[1]].copy_from_slice(hub);
        u[in_off[1]..in_off[2]].copy_from_slice(&[0.1, 0.2, 0.3]);
        let out_specs = fwt_core::Subsystem::output_ports(&rotor).to_vec();
        let out_off = fwt_core::port_offsets(&out_specs);
        let mut yr = vec![0.0; out_off[out_off.len() - 1]];
        let state = StateView {
            t: 0.7,
            q: &zero,
            qd: &zero,
            qdd: &zero,
            x: &[],
        };
        fwt_core::Subsystem::outputs(
            &mut rotor,
            &state,
            PortValues::new(&u, &in_off),
            PortValuesMut::new(&mut yr, &out_off),
        )
        .unwrap();
        let flex = &yr[out_off[1]..out_off[2]];
        assert_eq!(flex.len(), rigid.len());
        for (k, (a, b)) in rigid
            .chunks(MOTION_LEN)
            .zip(flex.chunks(MOTION_LEN))
            .enumerate()
        {
            let (ma, mb) = (RigidMotion::read(a), RigidMotion::read(b));
            let d = [
                (ma.position - mb.position).norm(),
                ma.orientation.angle_to(&mb.orientation),
                (ma.velocity - mb.velocity).norm(),
                (ma.angular_velocity - mb.angular_velocity).norm(),
                (ma.acceleration - mb.acceleration).norm(),
                (ma.angular_acceleration - mb.angular_acceleration).norm(),
            ];
            assert!(d.iter().all(|x| *x < 1e-9), "section {k}: {d:?}");
        }
    }
}
