//! A one-degree-of-freedom rigid drivetrain driven by a tabulated steady aerodynamic torque: the
//! plant of the closed-loop controller checks.
//!
//! `J dOmega/dt = 1/2 rho pi R^2 V^3 Cp(lambda, beta) / Omega - N T_g`, `lambda = Omega R / V`,
//! with `J` the drivetrain inertia on the low-speed shaft (rotor plus generator `N^2 J_g`), `N`
//! the gearbox ratio and `T_g` the generator torque on the high-speed shaft. The pitch actuator is
//! ideal (the blades take the commanded angle) and the measured electrical power is
//! `eta T_g N Omega`.
//!
//! It integrates with its own RK4 on purpose: it is an independent reference plant for the
//! controller checks and for the coupled start-up (`tests/rotor_in_the_loop.rs` compares the
//! coordinator's settled state with it). Turbine results come from the coordinator.

use crate::ControlError;
use crate::controller::{Controller, ControllerCommands, ControllerInputs};
use crate::performance::RotorPerformance;

/// The plant.
#[derive(Clone, Debug)]
pub struct Drivetrain {
    /// Low-speed-shaft inertia, kg m^2.
    pub inertia: f64,
    /// Gearbox ratio (generator speed / rotor speed).
    pub gearbox_ratio: f64,
    /// Rotor radius, m.
    pub radius: f64,
    /// Air density, kg/m^3.
    pub air_density: f64,
    /// Generator efficiency (0-1).
    pub generator_efficiency: f64,
    /// Cp table.
    pub performance: RotorPerformance,
}

/// One logged sample of a closed-loop run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClosedLoopSample {
    /// What the controller was given.
    pub inputs: ControllerInputs,
    /// What it commanded.
    pub commands: ControllerCommands,
}

impl Drivetrain {
    /// Aerodynamic torque on the low-speed shaft, N m, at rotor speed `omega` (rad/s), collective
    /// pitch `pitch` (rad) and wind speed `wind` (m/s).
    pub fn aerodynamic_torque(&self, omega: f64, pitch: f64, wind: f64) -> f64 {
        let omega = omega.max(1e-3);
        let tsr = omega * self.radius / wind.max(1e-3);
        let cp = self.performance.cp(pitch.to_degrees(), tsr);
        0.5 * self.air_density
            * std::f64::consts::PI
            * self.radius
            * self.radius
            * wind.powi(3)
            * cp
            / omega
    }

    fn acceleration(&self, omega: f64, pitch: f64, wind: f64, gen_torque: f64) -> f64 {
        (self.aerodynamic_torque(omega, pitch, wind) - self.gearbox_ratio * gen_torque)
            / self.inertia
    }

    /// Runs the plant with `controller` in the loop from rotor speed `omega0` (rad/s) and pitch
    /// `pitch0` (rad) for `duration` s, the wind given by `wind(t)` and the extra measurements
    /// (accelerations, ...) by `extra(t, inputs)`. The rotor is integrated with RK4 at
    /// `substeps` steps per controller sample, commands held in between.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        controller: &mut dyn Controller,
        omega0: f64,
        pitch0: f64,
        duration: f64,
        substeps: usize,
        wind: &dyn Fn(f64) -> f64,
        extra: &dyn Fn(f64, &mut ControllerInputs),
    ) -> Result<Vec<ClosedLoopSample>, ControlError> {
        let dt = controller.sample_period();
        let n = (duration / dt).round() as usize;
        let h = dt / substeps.max(1) as f64;
        let mut omega = omega0;
        let mut cmd = ControllerCommands {
            generator_torque: 0.0,
            blade_pitch: [pitch0; 3],
        };
        let mut log = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let t = k as f64 * dt;
            let gen_speed = omega * self.gearbox_ratio;
            let mut u = ControllerInputs {
                time: t,
                generator_speed: gen_speed,
                rotor_speed: omega,
                generator_torque: cmd.generator_torque,
                electrical_power: self.generator_efficiency * cmd.generator_torque * gen_speed,
                blade_pitch: cmd.blade_pitch,
                hub_wind_speed: wind(t),
                ..Default::default()
            };
            extra(t, &mut u);
            cmd = controller.step(&u)?;
            log.push(ClosedLoopSample {
                inputs: u,
                commands: cmd,
            });
            let pitch = (cmd.blade_pitch[0] + cmd.blade_pitch[1] + cmd.blade_pitch[2]) / 3.0;
            let tg = cmd.generator_torque;
            for s in 0..substeps.max(1) {
                let ts = t + s as f64 * h;
                let f = |tt: f64, w: f64| self.acceleration(w, pitch, wind(tt), tg);
                let k1 = f(ts, omega);
                let k2 = f(ts + h / 2.0, omega + h / 2.0 * k1);
                let k3 = f(ts + h / 2.0, omega + h / 2.0 * k2);
                let k4 = f(ts + h, omega + h * k3);
                omega += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            if !omega.is_finite() {
                return Err(ControlError::InvalidInput {
                    signal: "rotor speed".into(),
                    reason: format!("diverged at t = {t} s"),
                });
            }
        }
        controller.finish()?;
        Ok(log)
    }
}

impl Drivetrain {
    /// The NREL 5-MW drivetrain from ROSCO parameters (inertia `WE_Jtot`, gearbox, radius, air
    /// density, efficiency) and the Cp table.
    pub fn from_rosco(p: &crate::params::RoscoParameters, performance: RotorPerformance) -> Self {
        Drivetrain {
            inertia: p.WE_Jtot,
            gearbox_ratio: p.WE_GearboxRatio,
            radius: p.WE_BladeRadius,
            air_density: p.WE_RhoAir,
            generator_efficiency: p.VS_GenEff / 100.0,
            performance,
        }
    }
}
