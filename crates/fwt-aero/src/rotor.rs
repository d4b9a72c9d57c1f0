//! The rotor model: quasi-steady BEM at every section, skewed-wake correction, Oye dynamic
//! inflow and Oye dynamic stall as continuous states, section loads and rotor integrals.

use std::f64::consts::PI;

use nalgebra::Vector3;

use crate::bem::{self, BemOptions, SectionSpec};
use crate::blade::RotorDef;
use crate::error::AeroError;

/// Continuous states per section: dynamic-inflow `z_u, w_u, z_v, w_v` and the separation `f`.
pub const STATES_PER_NODE: usize = 5;
/// Oye's coupling constant `k` of the dynamic inflow model.
pub const OYE_COUPLING: f64 = 0.6;
/// Pitt/Peters skewed-wake constant (AeroDyn's default `SkewRedistrFactor`).
pub const SKEW_FACTOR: f64 = 15.0 * PI / 32.0;

/// Model switches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AeroOptions {
    pub bem: BemOptions,
    /// Oye dynamic inflow (else the quasi-steady induction is used directly).
    pub dynamic_inflow: bool,
    /// Oye one-state dynamic stall (else the static polar).
    pub dynamic_stall: bool,
    /// Pitt/Peters skewed-wake correction of the axial induction (not in the thesis; AeroDyn default).
    pub skewed_wake: bool,
    /// Include the pitching moment coefficient in the section moment.
    pub use_cm: bool,
    /// Air density (kg/m^3).
    pub air_density: f64,
    /// With dynamic inflow on: solve the quasi-steady induction once per time step (at the
    /// converged state, [`RotorModel::update_quasi_steady`]) and hold it as the input of the
    /// dynamic-inflow filter over the next step, as AeroDyn's DBEMT does, instead of solving it
    /// at every evaluation. The hold delays an input of filters with time constants of seconds
    /// by one step.
    pub hold_quasi_steady: bool,
    /// Loads at the blade's end nodes where Prandtl's loss factor is zero (the tip, with the tip
    /// loss on; the hub with the hub loss on).
    pub end_nodes: EndNodes,
}

/// What a node with loss factor `F = 0` carries ([`AeroOptions::end_nodes`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EndNodes {
    /// No loads: the bound circulation vanishes where `F = 0` (the lifting-line limit the loss
    /// factor models). The default.
    #[default]
    Unloaded,
    /// As AeroDyn: `F = 0` makes the axial induction 1 and the tangential induction 0, so the
    /// node sees the tangential speed alone (`phi = 0`, `alpha = -(twist + pitch)`) and carries
    /// the lift and drag there (the steady state of the dynamic-stall model when it is on). At 25 m/s and 23.5 deg pitch the NREL 5-MW tip
    /// node then carries -4.9 kN/m thrust and -1.5 kN/m in-plane (docs/aero.md), which is the
    /// whole difference between the two conventions' steady power (-4.9 %).
    AeroDyn,
}

impl Default for AeroOptions {
    fn default() -> Self {
        AeroOptions {
            bem: BemOptions::default(),
            dynamic_inflow: true,
            dynamic_stall: true,
            skewed_wake: true,
            use_cm: true,
            air_density: 1.225,
            hold_quasi_steady: true,
            end_nodes: EndNodes::Unloaded,
        }
    }
}

/// Quasi-steady induction held over a step.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct HeldInduction {
    u_qs: Vec<f64>,
    v_qs: Vec<f64>,
    phi_qs: Vec<f64>,
    converged: Vec<bool>,
    mean_a: f64,
}

/// Motion of one section: position, the section axes (earth components) and velocity.
///
/// Axes: `x` along the chord towards the trailing edge of the section at zero twist and pitch
/// (opposite to the direction of rotation), `y` normal to it, pointing upwind, `z` along the
/// span towards the tip (thesis Fig. 2.1 blade-root frame; the frame rotates with the blade but
/// does not pitch).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionKinematics {
    pub position: Vector3<f64>,
    pub x: Vector3<f64>,
    pub y: Vector3<f64>,
    pub z: Vector3<f64>,
    pub velocity: Vector3<f64>,
}

/// What the rotor sees at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct RotorKinematics {
    /// Rotor apex (hub centre) position (m).
    pub hub_position: Vector3<f64>,
    /// Unit shaft axis, pointing downwind (hub `x`).
    pub shaft_axis: Vector3<f64>,
    /// Rotor speed about the shaft axis (rad/s).
    pub rotor_speed: f64,
    /// Sections, blade by blade from root to tip.
    pub sections: Vec<SectionKinematics>,
    /// Blade pitch per blade (rad), positive to feather.
    pub pitch: Vec<f64>,
}

/// Everything computed at one section.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SectionResult {
    /// Undisturbed relative velocity normal to the rotor (downwind) and in-plane (m/s).
    pub vx: f64,
    pub vy: f64,
    /// Quasi-steady inflow angle (rad) and induced velocities (m/s, skew-corrected).
    pub phi_qs: f64,
    pub u_qs: f64,
    pub v_qs: f64,
    /// Induced velocities used for the loads (dynamic when dynamic inflow is on).
    pub u: f64,
    pub v: f64,
    /// Axial and tangential induction factors of `u`, `v`.
    pub axial_induction: f64,
    pub tangential_induction: f64,
    /// Inflow angle, angle of attack and local pitch + twist (rad).
    pub phi: f64,
    pub alpha: f64,
    pub theta: f64,
    /// Relative speed (m/s).
    pub vrel: f64,
    pub cl: f64,
    pub cd: f64,
    pub cm: f64,
    /// Separation state and its steady value.
    pub f: f64,
    pub f_st: f64,
    /// Normal (downwind) and tangential (driving) force per unit length (N/m).
    pub fn_: f64,
    pub ft: f64,
    /// Force (N/m) and moment (N m/m) per unit length, earth components.
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
    /// False when the BEM residual had no root (loads computed without induction).
    pub converged: bool,
}

/// Rotor-level results.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RotorResult {
    pub sections: Vec<SectionResult>,
    /// Lumped nodal forces (N) and moments about the node (N m), earth components.
    pub nodal_force: Vec<Vector3<f64>>,
    pub nodal_moment: Vec<Vector3<f64>>,
    /// Total force and moment about the hub centre (earth components).
    pub hub_force: Vector3<f64>,
    pub hub_moment: Vector3<f64>,
    /// Thrust (N), torque (N m) along the shaft, power (W).
    pub thrust: f64,
    pub torque: f64,
    pub power: f64,
    /// Rotor-averaged relative wind along the shaft (m/s), its skew angle (rad), mean axial induction.
    pub disk_speed: f64,
    pub skew: f64,
    pub mean_induction: f64,
    /// Power and thrust coefficients and tip-speed ratio based on `disk_speed`.
    pub cp: f64,
    pub ct: f64,
    pub tsr: f64,
    /// State derivatives.
    pub xdot: Vec<f64>,
}

/// The rotor model; see the crate documentation for the equations.
#[derive(Clone, Debug)]
pub struct RotorModel {
    pub def: RotorDef,
    pub opt: AeroOptions,
    sections: Vec<SectionSpec>,
    /// Per station `1 / (0.39 - 0.26 (r/R)^2)`: the Oye second time constant over the first.
    inv_tau2_shape: Vec<f64>,
    /// Per station `1 / (T_f0 c)` of the Oye stall time constant `T_f = T_f0 c / (2 V_rel)`.
    inv_tf0_chord: Vec<f64>,
    /// Committed quasi-steady inflow angles, one per node (the starting point of the next solve).
    prev_phi: Vec<Option<f64>>,
    /// The two committed angles before `prev_phi`, newer first: the guess of the next solve is
    /// extrapolated from the three in time.
    older_phi: Vec<[Option<f64>; 2]>,
    /// Slopes of the quasi-steady residuals at those angles (see [`bem::solve_tracked`]).
    prev_slope: Vec<Option<f64>>,
    /// The slopes of the update before (for a linear extrapolation of the slope in time).
    prev_slope2: Vec<Option<f64>>,
    slope_scratch: Vec<Option<f64>>,
    held: Option<HeldInduction>,
    /// Section results of the last quasi-steady update (reused between steps).
    scratch: Vec<SectionResult>,
}

impl RotorModel {
    pub fn new(def: RotorDef, opt: AeroOptions) -> Result<Self, AeroError> {
        def.validate()?;
        if !(opt.air_density > 0.0) {
            return Err(AeroError::Invalid("air density must be positive".into()));
        }
        let tip = def.tip_radius();
        let sections: Vec<SectionSpec> = def
            .blade
            .stations
            .iter()
            .map(|s| SectionSpec {
                r: def.hub_radius + s.span,
                chord: s.chord,
                n_blades: def.n_blades as f64,
                hub_radius: def.hub_radius,
                tip_radius: tip,
            })
            .collect();
        let n = def.n_blades * def.blade.stations.len();
        let inv_tau2_shape = sections
            .iter()
            .map(|s| 1.0 / (0.39 - 0.26 * (s.r / tip).powi(2)))
            .collect();
        let inv_tf0_chord = def
            .blade
            .stations
            .iter()
            .map(|s| {
                let t_f0 = def.airfoils[s.airfoil].stall.map_or(1.0, |p| p.t_f0);
                1.0 / (t_f0 * s.chord)
            })
            .collect();
        Ok(RotorModel {
            def,
            opt,
            sections,
            inv_tau2_shape,
            inv_tf0_chord,
            prev_phi: vec![None; n],
            older_phi: vec![[None; 2]; n],
            prev_slope: vec![None; n],
            prev_slope2: vec![None; n],
            slope_scratch: vec![None; n],
            held: None,
            scratch: Vec::new(),
        })
    }

    /// Stations per blade.
    pub fn stations(&self) -> usize {
        self.sections.len()
    }
    /// Sections over all blades.
    pub fn n_nodes(&self) -> usize {
        self.def.n_blades * self.sections.len()
    }
    /// Number of continuous states.
    pub fn n_states(&self) -> usize {
        self.n_nodes() * STATES_PER_NODE
    }
    /// Radius of station `k` from the rotor axis (m).
    pub fn radius(&self, k: usize) -> f64 {
        self.sections[k].r
    }

    fn check(
        &self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
        x: &[f64],
    ) -> Result<(), AeroError> {
        self.check_sizes(kin, wind, x.len())
    }

    /// Size checks; `n_x` is the length of the state vector given (`n_states()` when none is).
    fn check_sizes(
        &self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
        n_x: usize,
    ) -> Result<(), AeroError> {
        let n = self.n_nodes();
        if kin.sections.len() != n
            || wind.len() != n
            || kin.pitch.len() != self.def.n_blades
            || n_x != self.n_states()
        {
            return Err(AeroError::Invalid(format!(
                "rotor evaluation sizes: {} sections, {} winds, {} pitches, {} states; expected {n}, {n}, {}, {}",
                kin.sections.len(),
                wind.len(),
                kin.pitch.len(),
                n_x,
                self.def.n_blades,
                self.n_states()
            )));
        }
        Ok(())
    }

    /// Relative velocities per section and the disk quantities (`disk_speed`, `skew`, unit
    /// in-plane direction of the rotor-averaged relative wind).
    fn relative_flow(
        &self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
    ) -> (Vec<SectionResult>, f64, f64, Vector3<f64>) {
        let mut out = Vec::new();
        let (disk_speed, skew, in_plane_dir) = self.relative_flow_into(kin, wind, &mut out);
        (out, disk_speed, skew, in_plane_dir)
    }

    /// [`Self::relative_flow`] into `out` (resized; every section reset to its default first).
    fn relative_flow_into(
        &self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
        out: &mut Vec<SectionResult>,
    ) -> (f64, f64, Vector3<f64>) {
        let ns = self.stations();
        let n = self.n_nodes();
        let xh = kin.shaft_axis;
        out.clear();
        out.resize(n, SectionResult::default());
        let mut v_disk = Vector3::zeros();
        for i in 0..n {
            let s = &kin.sections[i];
            let vrel0 = wind[i] - s.velocity;
            v_disk += vrel0;
            out[i].vx = -vrel0.dot(&s.y);
            out[i].vy = vrel0.dot(&s.x);
            out[i].theta = self.def.blade.stations[i % ns].twist + kin.pitch[i / ns];
        }
        v_disk /= n as f64;
        let disk_speed = v_disk.dot(&xh);
        let skew = v_disk.cross(&xh).norm().atan2(disk_speed);
        let in_plane = v_disk - xh * disk_speed;
        let in_plane_dir = if in_plane.norm() > 1e-9 {
            in_plane / in_plane.norm()
        } else {
            Vector3::zeros()
        };
        (disk_speed, skew, in_plane_dir)
    }

    /// Quasi-steady induction of every section; returns the area-weighted mean axial induction.
    fn solve_induction(&self, out: &mut [SectionResult]) -> f64 {
        let mut slopes = vec![None; out.len()];
        self.solve_induction_tracked(out, &mut slopes)
    }

    /// [`Self::solve_induction`], each section started from its committed inflow angle and
    /// residual slope; the slopes at the new solutions go to `slopes`.
    fn solve_induction_tracked(
        &self,
        out: &mut [SectionResult],
        slopes: &mut [Option<f64>],
    ) -> f64 {
        let ns = self.stations();
        let mut sum_ar = 0.0;
        let mut sum_r = 0.0;
        for (i, o) in out.iter_mut().enumerate() {
            let k = i % ns;
            let sec = &self.sections[k];
            let polar = &self.def.airfoils[self.def.blade.stations[k].airfoil];
            let (q, slope) = bem::solve_tracked(
                o.vx,
                o.vy,
                o.theta,
                sec,
                polar,
                &self.opt.bem,
                extrapolated_angle(self.prev_phi[i], self.older_phi[i]),
                match (self.prev_slope[i], self.prev_slope2[i]) {
                    // the slope of the last solve, extrapolated linearly from the one before
                    (Some(s1), Some(s2)) if s1 * s2 > 0.0 => Some(2.0 * s1 - s2),
                    (s1, _) => s1,
                },
            );
            slopes[i] = slope;
            o.phi_qs = q.phi;
            o.u_qs = q.u;
            o.v_qs = q.v;
            o.converged = q.converged;
            if !bem::carries_no_circulation(sec, &self.opt.bem) {
                let w = span_weight(&self.sections, k);
                sum_ar += q.a * sec.r * w;
                sum_r += sec.r * w;
            }
        }
        if sum_r > 0.0 { sum_ar / sum_r } else { 0.0 }
    }

    /// Pitt/Peters factor on the axial induction of section `i` with axial induction `a`.
    fn skew_factor(
        &self,
        kin: &RotorKinematics,
        i: usize,
        a: f64,
        disk_speed: f64,
        skew: f64,
        in_plane_dir: &Vector3<f64>,
    ) -> f64 {
        if !(self.opt.skewed_wake && skew > 1e-9 && disk_speed > 0.0 && a.abs() < 1.0) {
            return 1.0;
        }
        let xh = kin.shaft_axis;
        let s = &kin.sections[i];
        let r = self.sections[i % self.stations()].r;
        let radial = s.z - xh * s.z.dot(&xh);
        let cos_psi = if radial.norm() > 1e-12 {
            radial.dot(in_plane_dir) / radial.norm()
        } else {
            0.0
        };
        let chi = ((0.6 * a + 1.0) * skew).min(0.5 * PI - 1e-3);
        1.0 + SKEW_FACTOR * (r / self.def.tip_radius()) * (chi / 2.0).tan() * cos_psi
    }

    fn quasi_steady(
        &self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
    ) -> (Vec<SectionResult>, f64, f64, f64) {
        let (mut out, disk_speed, skew, _) = self.relative_flow(kin, wind);
        let mean_a = self.solve_induction(&mut out);
        (out, disk_speed, skew, mean_a)
    }

    /// What the model carries from one converged step to the next (the committed inflow angles
    /// and residual slopes that start the next solve, the held induction), as checkpoint bytes.
    pub fn save_memory(&self) -> Result<Vec<u8>, fwt_core::SubsystemError> {
        fwt_core::checkpoint::encode(&(
            &self.prev_phi,
            &self.older_phi,
            &self.prev_slope,
            &self.prev_slope2,
            &self.held,
        ))
    }

    /// Restores what [`Self::save_memory`] wrote, on a model of the same rotor.
    pub fn restore_memory(&mut self, bytes: &[u8]) -> Result<(), fwt_core::SubsystemError> {
        type Memory = (
            Vec<Option<f64>>,
            Vec<[Option<f64>; 2]>,
            Vec<Option<f64>>,
            Vec<Option<f64>>,
            Option<HeldInduction>,
        );
        let (phi, older, slope, slope2, held): Memory =
            fwt_core::checkpoint::decode(bytes, "rotor")?;
        let n = self.prev_phi.len();
        if phi.len() != n || older.len() != n || slope.len() != n || slope2.len() != n {
            return Err(fwt_core::SubsystemError::Failed(format!(
                "the checkpoint holds {} rotor nodes, this rotor has {n}",
                phi.len()
            )));
        }
        self.prev_phi = phi;
        self.older_phi = older;
        self.prev_slope = slope;
        self.prev_slope2 = slope2;
        self.held = held;
        Ok(())
    }

    /// Solves the quasi-steady induction at converged inputs: commits the inflow angles as the
    /// next starting point and, with [`AeroOptions::hold_quasi_steady`], holds the induction as
    /// the dynamic-inflow input until the next update.
    pub fn update_quasi_steady(
        &mut self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
    ) -> Result<(), AeroError> {
        self.check_sizes(kin, wind, self.n_states())?;
        let mut secs = std::mem::take(&mut self.scratch);
        let mut slopes = std::mem::take(&mut self.slope_scratch);
        slopes.clear();
        slopes.resize(secs.len().max(self.n_nodes()), None);
        self.relative_flow_into(kin, wind, &mut secs);
        let mean_a = self.solve_induction_tracked(&mut secs, &mut slopes);
        for ((p, older), s) in self.prev_phi.iter_mut().zip(&mut self.older_phi).zip(&secs) {
            *older = [*p, older[0]];
            *p = s.converged.then_some(s.phi_qs);
        }
        for (((p, p2), s), slope) in self
            .prev_slope
            .iter_mut()
            .zip(self.prev_slope2.iter_mut())
            .zip(&secs)
            .zip(&slopes)
        {
            *p2 = *p;
            *p = if s.converged { *slope } else { None };
        }
        self.slope_scratch = slopes;
        let held = self.held.get_or_insert_with(|| HeldInduction {
            u_qs: Vec::new(),
            v_qs: Vec::new(),
            phi_qs: Vec::new(),
            converged: Vec::new(),
            mean_a: 0.0,
        });
        held.u_qs.clear();
        held.u_qs.extend(secs.iter().map(|s| s.u_qs));
        held.v_qs.clear();
        held.v_qs.extend(secs.iter().map(|s| s.v_qs));
        held.phi_qs.clear();
        held.phi_qs.extend(secs.iter().map(|s| s.phi_qs));
        held.converged.clear();
        held.converged.extend(secs.iter().map(|s| s.converged));
        held.mean_a = mean_a;
        self.scratch = secs;
        Ok(())
    }

    /// Evaluates the rotor at states `x` (see [`STATES_PER_NODE`]).
    pub fn evaluate(
        &self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
        x: &[f64],
    ) -> Result<RotorResult, AeroError> {
        let mut result = RotorResult::default();
        self.evaluate_into(kin, wind, x, &mut result)?;
        Ok(result)
    }

    /// [`Self::evaluate`] into an existing result, reusing its buffers (the values are the
    /// same as those of a fresh evaluation; on error `out` is left in an unspecified state).
    pub fn evaluate_into(
        &self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
        x: &[f64],
        out: &mut RotorResult,
    ) -> Result<(), AeroError> {
        self.check(kin, wind, x)?;
        let ns = self.stations();
        let n = self.n_nodes();
        let secs = &mut out.sections;
        let (disk_speed, skew, in_plane_dir) = self.relative_flow_into(kin, wind, secs);
        let mean_a = match &self.held {
            Some(h) if self.opt.hold_quasi_steady && self.opt.dynamic_inflow => {
                for (i, o) in secs.iter_mut().enumerate() {
                    (o.u_qs, o.v_qs, o.phi_qs, o.converged) =
                        (h.u_qs[i], h.v_qs[i], h.phi_qs[i], h.converged[i]);
                }
                h.mean_a
            }
            _ => self.solve_induction(secs),
        };
        let tip = self.def.tip_radius();
        let rho = self.opt.air_density;
        let tau1 = 1.1 / (1.0 - 1.3 * mean_a.clamp(0.0, 0.5)) * tip / disk_speed.abs().max(1.0);
        // (reciprocals: the loop below multiplies; divisions were a tenth of its cost)
        let inv_tau1 = 1.0 / tau1;
        let xdot = &mut out.xdot;
        xdot.clear();
        xdot.resize(self.n_states(), 0.0);
        for i in 0..n {
            let k = i % ns;
            let sec = &self.sections[k];
            let polar = &self.def.airfoils[self.def.blade.stations[k].airfoil];
            let s = &kin.sections[i];
            let xs = &x[i * STATES_PER_NODE..(i + 1) * STATES_PER_NODE];
            let xd = &mut xdot[i * STATES_PER_NODE..(i + 1) * STATES_PER_NODE];
            let o = &mut secs[i];
            // Oye dynamic inflow, per component: tau1 z' = (1 - k) W_qs - z, W_int = z + k W_qs,
            // tau2 W' = W_int - W (thesis Fig. 2.7 "Dynamic inflow model").
            // tau2 = (0.39 - 0.26 (r/R)^2) tau1
            let inv_tau2 = self.inv_tau2_shape[k] * inv_tau1;
            for (j, wqs) in [(0, o.u_qs), (2, o.v_qs)] {
                xd[j] = ((1.0 - OYE_COUPLING) * wqs - xs[j]) * inv_tau1;
                xd[j + 1] = (xs[j] + OYE_COUPLING * wqs - xs[j + 1]) * inv_tau2;
            }
            (o.u, o.v) = if self.opt.dynamic_inflow {
                (xs[1], xs[3])
            } else {
                (o.u_qs, o.v_qs)
            };
            // the skewed-wake redistribution is a geometric, azimuth-dependent correction: it acts
            // on the (filtered) induction seen by the section, not on the filter input
            let a_qs = if o.vx.abs() > 1e-6 {
                o.u_qs / o.vx
            } else {
                0.0
            };
            o.u *= self.skew_factor(kin, i, a_qs, disk_speed, skew, &in_plane_dir);
            let vxe = o.vx - o.u;
            let vye = o.vy + o.v;
            // (`hypot` is several times slower and guards against an overflow that velocities
            // cannot reach; the same value to within an ulp)
            o.vrel = (vxe * vxe + vye * vye).sqrt();
            // sin and cos of the inflow angle phi = atan2(vxe, vye) are the velocity ratios
            // (no sin_cos call: it was 5 % of a fixed-base run)
            let mut sin_cos_phi = None;
            o.phi = if o.vrel > 1e-12 {
                let inv = 1.0 / o.vrel;
                sin_cos_phi = Some((vxe * inv, vye * inv));
                vxe.atan2(vye)
            } else {
                o.phi_qs
            };
            o.alpha = crate::polar::wrap_angle(o.phi - o.theta);
            o.axial_induction = if o.vx.abs() > 1e-6 { o.u / o.vx } else { 0.0 };
            o.tangential_induction = if o.vy.abs() > 1e-6 { o.v / o.vy } else { 0.0 };
            let pt = polar.at(o.alpha);
            o.f_st = pt.f_st;
            o.f = xs[4];
            // Oye dynamic stall: f' = (f_st - f) / T_f, T_f = T_f0 c / (2 V_rel);
            // Cl = f Cl_att + (1 - f) Cl_fs, written as Cl_st + (f - f_st)(Cl_att - Cl_fs) so that
            // it is the static polar exactly whenever f = f_st.
            // 1 / T_f = 2 V_rel / (T_f0 c)
            xd[4] = (pt.f_st - xs[4]) * (2.0 * o.vrel.max(1.0) * self.inv_tf0_chord[k]);
            o.cl = if self.opt.dynamic_stall {
                let blend = xs[4] * pt.cl_att + (1.0 - xs[4]) * pt.cl_fs;
                pt.ua_weight * blend + (1.0 - pt.ua_weight) * pt.cl
            } else {
                pt.cl
            };
            o.cd = pt.cd;
            o.cm = if self.opt.use_cm { pt.cm } else { 0.0 };
            if crate::bem::carries_no_circulation(sec, &self.opt.bem) {
                // F = 0 (a blade tip with the tip loss on): its lagged induction and stall
                // states are meaningless and, on a vibrating flexible blade, their inflow swings
                // through +-90 deg of angle of attack: hold them.
                xd.fill(0.0);
                match self.opt.end_nodes {
                    // No bound circulation, so no loads whatever the inflow.
                    EndNodes::Unloaded => {
                        o.cl = 0.0;
                        o.cd = 0.0;
                        o.cm = 0.0;
                    }
                    // a = 1, a' = 0: only the tangential speed remains; static polar.
                    EndNodes::AeroDyn => {
                        o.u = o.vx;
                        o.v = 0.0;
                        o.vrel = o.vy.abs();
                        o.phi = 0.0f64.atan2(o.vy);
                        sin_cos_phi = None;
                        o.alpha = crate::polar::wrap_angle(o.phi - o.theta);
                        o.axial_induction = if o.vx.abs() > 1e-6 { 1.0 } else { 0.0 };
                        o.tangential_induction = 0.0;
                        let pt = polar.at(o.alpha);
                        o.f_st = pt.f_st;
                        // With dynamic stall, its steady state (f = f_st): the attached line
                        // where f_st is clipped at 1, as AeroDyn's Oye model gives there; the
                        // state itself is held (quasi-steady).
                        o.cl = if self.opt.dynamic_stall {
                            let blend = pt.f_st * pt.cl_att + (1.0 - pt.f_st) * pt.cl_fs;
                            pt.ua_weight * blend + (1.0 - pt.ua_weight) * pt.cl
                        } else {
                            pt.cl
                        };
                        o.cd = pt.cd;
                        o.cm = if self.opt.use_cm { pt.cm } else { 0.0 };
                    }
                }
            }
            let q = 0.5 * rho * o.vrel * o.vrel * sec.chord;
            let (sp, cp) = sin_cos_phi.unwrap_or_else(|| o.phi.sin_cos());
            o.fn_ = q * (o.cl * cp + o.cd * sp);
            o.ft = q * (o.cl * sp - o.cd * cp);
            o.force = -s.y * o.fn_ - s.x * o.ft;
            o.moment = s.z * (q * sec.chord * o.cm);
        }
        // Exact integration of linearly varying loads per unit length over each element, lumped
        // to its end nodes (consistent lumping: totals and first moments are exact).
        let nodal_force = &mut out.nodal_force;
        let nodal_moment = &mut out.nodal_moment;
        nodal_force.clear();
        nodal_force.resize(n, Vector3::zeros());
        nodal_moment.clear();
        nodal_moment.resize(n, Vector3::zeros());
        for b in 0..self.def.n_blades {
            for k in 0..ns - 1 {
                let (i, j) = (b * ns + k, b * ns + k + 1);
                let d = kin.sections[j].position - kin.sections[i].position;
                let len = d.norm();
                let (fi, fj) = (secs[i].force, secs[j].force);
                nodal_force[i] += (2.0 * fi + fj) * (len / 6.0);
                nodal_force[j] += (fi + 2.0 * fj) * (len / 6.0);
                let couple = d.cross(&(fi + fj)) * (len / 12.0);
                let (mi, mj) = (secs[i].moment, secs[j].moment);
                nodal_moment[i] += couple + (2.0 * mi + mj) * (len / 6.0);
                nodal_moment[j] += -couple + (mi + 2.0 * mj) * (len / 6.0);
            }
        }
        let mut hub_force = Vector3::zeros();
        let mut hub_moment = Vector3::zeros();
        for i in 0..n {
            hub_force += nodal_force[i];
            hub_moment += nodal_moment[i]
                + (kin.sections[i].position - kin.hub_position).cross(&nodal_force[i]);
        }
        let thrust = hub_force.dot(&kin.shaft_axis);
        let torque = hub_moment.dot(&kin.shaft_axis);
        let power = torque * kin.rotor_speed;
        let area = PI * tip * tip;
        let u = disk_speed;
        let (cp, ct, tsr) = if u.abs() > 1e-6 {
            (
                power / (0.5 * rho * area * u.powi(3)),
                thrust / (0.5 * rho * area * u * u),
                kin.rotor_speed * tip / u,
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        out.hub_force = hub_force;
        out.hub_moment = hub_moment;
        out.thrust = thrust;
        out.torque = torque;
        out.power = power;
        out.disk_speed = disk_speed;
        out.skew = skew;
        out.mean_induction = mean_a;
        out.cp = cp;
        out.ct = ct;
        out.tsr = tsr;
        Ok(())
    }

    /// States in equilibrium with the given inputs: induction equal to the quasi-steady value and
    /// separation equal to its steady value (iterated, since `f_st` depends on the induction).
    pub fn equilibrium_states(
        &self,
        kin: &RotorKinematics,
        wind: &[Vector3<f64>],
    ) -> Result<Vec<f64>, AeroError> {
        let mut x = vec![0.0; self.n_states()];
        let (secs, ..) = self.quasi_steady(kin, wind);
        for (i, s) in secs.iter().enumerate() {
            let xs = &mut x[i * STATES_PER_NODE..(i + 1) * STATES_PER_NODE];
            xs[0] = (1.0 - OYE_COUPLING) * s.u_qs;
            xs[1] = s.u_qs;
            xs[2] = (1.0 - OYE_COUPLING) * s.v_qs;
            xs[3] = s.v_qs;
        }
        let r = self.evaluate(kin, wind, &x)?;
        for (i, s) in r.sections.iter().enumerate() {
            x[i * STATES_PER_NODE + 4] = s.f_st;
        }
        Ok(x)
    }

    /// Commits the quasi-steady inflow angles of a converged evaluation as the next starting point.
    pub fn commit(&mut self, result: &RotorResult) {
        for (p, s) in self.prev_phi.iter_mut().zip(&result.sections) {
            *p = s.converged.then_some(s.phi_qs);
        }
        self.older_phi.iter_mut().for_each(|p| *p = [None; 2]);
        self.prev_slope.iter_mut().for_each(|p| *p = None);
        self.prev_slope2.iter_mut().for_each(|p| *p = None);
    }

    /// Forgets the committed inflow angles and the held induction.
    pub fn reset_history(&mut self) {
        self.prev_phi.iter_mut().for_each(|p| *p = None);
        self.older_phi.iter_mut().for_each(|p| *p = [None; 2]);
        self.prev_slope.iter_mut().for_each(|p| *p = None);
        self.prev_slope2.iter_mut().for_each(|p| *p = None);
        self.held = None;
    }
}

/// The starting angle of a quasi-steady solve: the committed angles of the last three updates
/// extrapolated quadratically in time (two: linearly; one: itself). Only a starting point: the
/// solve accepts it only where the residual vanishes there (within `skip_tolerance`), and the
/// inflow of a steadily turning rotor is smooth in time, so the extrapolation lands on the root
/// closer than the last angle alone: in the 300 s start-up 2.02 residual evaluations per
/// solve instead of 3.31 (docs/turbine.md, Cost).
fn extrapolated_angle(last: Option<f64>, older: [Option<f64>; 2]) -> Option<f64> {
    match (last, older) {
        (Some(p1), [Some(p2), Some(p3)]) if same_half_plane(&[p1, p2, p3]) => {
            Some(3.0 * (p1 - p2) + p3)
        }
        (Some(p1), [Some(p2), _]) if same_half_plane(&[p1, p2]) => Some(2.0 * p1 - p2),
        (p1, _) => p1,
    }
}

/// The angles lie on one side of phi = 0 (the BEM residual is singular there; an extrapolation
/// across it is no guess).
fn same_half_plane(angles: &[f64]) -> bool {
    angles.iter().all(|p| *p > 0.0) || angles.iter().all(|p| *p < 0.0)
}

/// Trapezoidal span weight of station `k` (m).
fn span_weight(sections: &[SectionSpec], k: usize) -> f64 {
    let lo = if k > 0 {
        sections[k - 1].r
    } else {
        sections[k].r
    };
    let hi = if k + 1 < sections.len() {
        sections[k + 1].r
    } else {
        sections[k].r
    };
    0.5 * (hi - lo)
}
