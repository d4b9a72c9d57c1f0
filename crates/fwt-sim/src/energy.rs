//! The energy audit of a run (`fwt-sim run --energy`, docs/turbine.md "Energy audit"): the
//! structure's stored energy against the time integral of the power entering it at its ports.
//!
//! Every subsystem that stores mechanical energy reports it from its own expressions
//! ([`fwt_core::Subsystem::energy`]: kinetic, gravitational and strain energy), together with the
//! power of the loads at each of its input ports on the motion of the points they act at and its
//! internal dissipation. With exact dynamics
//!
//! ```text
//!   E(t) - E(t0) = int_t0^t (P_aero + P_hydro + P_mooring + P_gen + P_damping + P_interface) dt
//! ```
//!
//! (`P_gen` and `P_damping` are negative; the interface terms between two reporting subsystems,
//! e.g. the flexible blades' root loads on the hub, cancel). The powers are integrated by the
//! trapezoidal rule over every coordinator step; what is left, the residual, is the integrator's
//! numerical dissipation and the time discretisation of the power integral (both vanish as the
//! step shrinks, and the first with `rho_inf = 1`) unless a port's power or a stored energy is
//! inconsistent with the equations of motion.

use std::path::Path;

use anyhow::{Context, Result};
use fwt_core::{EnergyReport, PowerKind};

/// Number of [`PowerGroup`]s.
const NG: usize = PowerGroup::ALL.len();

/// The group a power term is summed into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PowerGroup {
    /// Aerodynamic loads on the rotor (hub loads of rigid blades; section loads of flexible
    /// blades and the hub share of their resultant).
    Aero,
    /// Hydrodynamic loads on the platform (potential flow, hydrostatics, drag, nonlinear parts).
    Hydro,
    /// Mooring loads on the platform.
    Mooring,
    /// The generator torque on the high-speed shaft (negative: energy taken out).
    Generator,
    /// Internal dissipation of the structure (drivetrain damper, structural damping).
    Damping,
    /// Loads between two subsystems that both report energy (cancel in the sum).
    Interface,
    /// Work of prescribed kinematic inputs whose rate the equations do not see (the flexible
    /// blades' ideal pitch): `int dE/dp dp`, see [`fwt_core::PrescribedInput`].
    Prescribed,
    /// Any other port.
    Other,
}

impl PowerGroup {
    /// All groups, in the order of [`EnergyAudit::group_integrals`].
    pub const ALL: [PowerGroup; 8] = [
        PowerGroup::Aero,
        PowerGroup::Hydro,
        PowerGroup::Mooring,
        PowerGroup::Generator,
        PowerGroup::Damping,
        PowerGroup::Interface,
        PowerGroup::Prescribed,
        PowerGroup::Other,
    ];

    /// The group's name in summaries and channel names.
    pub fn name(self) -> &'static str {
        match self {
            PowerGroup::Aero => "Aero",
            PowerGroup::Hydro => "Hydro",
            PowerGroup::Mooring => "Moor",
            PowerGroup::Generator => "Gen",
            PowerGroup::Damping => "Damp",
            PowerGroup::Interface => "Intf",
            PowerGroup::Prescribed => "Presc",
            PowerGroup::Other => "Other",
        }
    }

    /// The group of a term, from its kind and the port name the runner gives the load (see
    /// `runner::build` and `turbine::add_turbine`).
    pub fn of(kind: PowerKind, name: &str) -> Self {
        if kind == PowerKind::Dissipation {
            return PowerGroup::Damping;
        }
        match name {
            "aero_loads" | "section_loads" | "section_loads_at_hub" => PowerGroup::Aero,
            "generator_torque" => PowerGroup::Generator,
            "blade_loads" | "hub_motion" => PowerGroup::Interface,
            // one `Loads(1)` input per `FlexibleBlade` (`blade1_loads`, ...)
            n if n.starts_with("blade") && n.ends_with("_loads") => PowerGroup::Interface,
            n if n.contains("mooring") => PowerGroup::Mooring,
            n if n.contains("hydro") || n.contains("drag") => PowerGroup::Hydro,
            _ => PowerGroup::Other,
        }
    }
}

/// One term of the audit: `subsystem.name`, its group, and its power integral.
#[derive(Clone, Debug)]
pub struct AuditTerm {
    pub name: String,
    pub group: PowerGroup,
    /// Integral of the power from the start (J).
    pub integral: f64,
    /// Power at the last recorded state (W); for a prescribed input the rate of its work
    /// over the last step.
    pub power: f64,
    /// For a prescribed input: its value and energy sensitivity at the last recorded state.
    pub prescribed: Option<(f64, f64)>,
}

/// One written row of the audit (at the output rate).
#[derive(Clone, Debug)]
pub struct AuditRow {
    pub time: f64,
    /// Stored energy minus the initial one (J).
    pub stored_change: f64,
    /// Integrals of each group from the start (J), in [`PowerGroup::ALL`] order.
    pub group_integrals: [f64; NG],
    /// Power of each group (W).
    pub group_powers: [f64; NG],
}

impl AuditRow {
    /// `E(t) - E(t0) - sum of the integrals` (J).
    pub fn residual(&self) -> f64 {
        self.stored_change - self.group_integrals.iter().sum::<f64>()
    }
}

/// The audit, fed with the converged state after every step ([`EnergyAudit::record`]).
#[derive(Clone, Debug, Default)]
pub struct EnergyAudit {
    /// Stored-energy names (`subsystem.name`) and their values at the last state (J).
    pub stored: Vec<(String, f64)>,
    /// Their values at the first state (J).
    pub stored_initial: Vec<f64>,
    pub terms: Vec<AuditTerm>,
    /// Time of the first and last state (s).
    pub t0: f64,
    pub t: f64,
    /// Rows kept by [`EnergyAudit::keep_row`].
    pub rows: Vec<AuditRow>,
    started: bool,
}

impl EnergyAudit {
    /// An empty audit.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the state at time `t` (the coordinator's [`fwt_coordinator::Coordinator::energy`]):
    /// the first call sets the initial energy, every later one integrates the powers from the
    /// last state by the trapezoidal rule.
    pub fn record(&mut self, t: f64, reports: &[(String, EnergyReport)]) -> Result<()> {
        let stored: Vec<(String, f64)> = reports
            .iter()
            .flat_map(|(s, r)| r.stored.iter().map(move |(n, e)| (format!("{s}.{n}"), *e)))
            .collect();
        let terms: Vec<(String, PowerKind, f64)> = reports
            .iter()
            .flat_map(|(s, r)| {
                r.power
                    .iter()
                    .map(move |p| (format!("{s}.{}", p.name), p.kind, p.watts))
            })
            .collect();
        let prescribed: Vec<(String, f64, f64)> = reports
            .iter()
            .flat_map(|(s, r)| {
                r.prescribed
                    .iter()
                    .map(move |p| (format!("{s}.{}", p.name), p.value, p.sensitivity))
            })
            .collect();
        if let Some((n, _, _)) = prescribed
            .iter()
            .find(|(_, v, e)| !(v.is_finite() && e.is_finite()))
        {
            anyhow::bail!("energy audit: prescribed input {n} is not finite at t = {t} s");
        }
        if let Some((n, _)) = stored.iter().find(|(_, e)| !e.is_finite()) {
            anyhow::bail!("energy audit: stored energy {n} is not finite at t = {t} s");
        }
        if let Some((n, _, _)) = terms.iter().find(|(_, _, w)| !w.is_finite()) {
            anyhow::bail!("energy audit: power {n} is not finite at t = {t} s");
        }
        if !self.started {
            if stored.is_empty() {
                anyhow::bail!(
                    "energy audit: no subsystem of this assembly reports its energy (a structure is needed)"
                );
            }
            self.stored_initial = stored.iter().map(|(_, e)| *e).collect();
            self.terms = terms
                .iter()
                .map(|(name, kind, w)| AuditTerm {
                    group: PowerGroup::of(*kind, name.rsplit('.').next().unwrap_or(name)),
                    name: name.clone(),
                    integral: 0.0,
                    power: *w,
                    prescribed: None,
                })
                .collect();
            self.terms
                .extend(prescribed.iter().map(|(name, v, e)| AuditTerm {
                    name: name.clone(),
                    group: PowerGroup::Prescribed,
                    integral: 0.0,
                    power: 0.0,
                    prescribed: Some((*v, *e)),
                }));
            self.stored = stored;
            self.t0 = t;
            self.t = t;
            self.started = true;
            return Ok(());
        }
        let names = terms
            .iter()
            .map(|x| &x.0)
            .chain(prescribed.iter().map(|x| &x.0));
        let same = stored.len() == self.stored.len()
            && terms.len() + prescribed.len() == self.terms.len()
            && names.zip(&self.terms).all(|(a, b)| *a == b.name);
        if !same {
            anyhow::bail!("energy audit: the reported terms changed during the run at t = {t} s");
        }
        let h = t - self.t;
        let (ports, inputs) = self.terms.split_at_mut(terms.len());
        for (term, (_, _, w)) in ports.iter_mut().zip(&terms) {
            term.integral += 0.5 * h * (term.power + w);
            term.power = *w;
        }
        // The trapezoidal rule in the input: int dE/dp dp over the step.
        for (term, (_, v, e)) in inputs.iter_mut().zip(&prescribed) {
            let (v0, e0) = term.prescribed.unwrap_or((*v, *e));
            let work = 0.5 * (e0 + e) * (v - v0);
            term.integral += work;
            term.power = if h > 0.0 { work / h } else { 0.0 };
            term.prescribed = Some((*v, *e));
        }
        self.stored = stored;
        self.t = t;
        Ok(())
    }

    /// Total stored energy minus the initial one (J).
    pub fn stored_change(&self) -> f64 {
        self.stored.iter().map(|(_, e)| e).sum::<f64>() - self.stored_initial.iter().sum::<f64>()
    }

    /// Integral of each group's power from the start (J), in [`PowerGroup::ALL`] order.
    pub fn group_integrals(&self) -> [f64; NG] {
        let mut g = [0.0; NG];
        for term in &self.terms {
            g[PowerGroup::ALL
                .iter()
                .position(|x| *x == term.group)
                .unwrap_or(NG - 1)] += term.integral;
        }
        g
    }

    fn group_powers(&self) -> [f64; NG] {
        let mut g = [0.0; NG];
        for term in &self.terms {
            g[PowerGroup::ALL
                .iter()
                .position(|x| *x == term.group)
                .unwrap_or(NG - 1)] += term.power;
        }
        g
    }

    /// Integral of one group's power (J).
    pub fn integral(&self, group: PowerGroup) -> f64 {
        self.terms
            .iter()
            .filter(|x| x.group == group)
            .map(|x| x.integral)
            .sum()
    }

    /// `E(t) - E(t0) - int sum(P) dt` (J).
    pub fn residual(&self) -> f64 {
        self.stored_change() - self.terms.iter().map(|x| x.integral).sum::<f64>()
    }

    /// The residual as a fraction of the aerodynamic energy input `int P_aero dt` (the issue's
    /// closure figure); of the largest group integral in magnitude when there is no rotor.
    pub fn closure(&self) -> f64 {
        let aero = self.integral(PowerGroup::Aero);
        let scale = if aero.abs() > 0.0 {
            aero.abs()
        } else {
            self.group_integrals()
                .iter()
                .chain([self.stored_change()].iter())
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        self.residual() / scale
    }

    /// Keeps the current state as a row (for [`EnergyAudit::write_csv`]).
    pub fn keep_row(&mut self) {
        self.rows.push(AuditRow {
            time: self.t,
            stored_change: self.stored_change(),
            group_integrals: self.group_integrals(),
            group_powers: self.group_powers(),
        });
    }

    /// Writes the kept rows as the result `.csv` files are written (one header line of
    /// `<name> [<unit>]`, shortest round-trip numbers): `Time` (s), `EnStored` (change of the
    /// stored energy, kJ), per group `P<group>` (kW) and `E<group>` (its integral, kJ), and
    /// `EnResid` (kJ).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut text = String::from("Time [s],EnStored [kJ]");
        for g in PowerGroup::ALL {
            text.push_str(&format!(",P{} [kW]", g.name()));
        }
        for g in PowerGroup::ALL {
            text.push_str(&format!(",E{} [kJ]", g.name()));
        }
        text.push_str(",EnResid [kJ]\n");
        for r in &self.rows {
            text.push_str(&format!("{},{}", r.time, r.stored_change / 1e3));
            for p in r.group_powers {
                text.push_str(&format!(",{}", p / 1e3));
            }
            for e in r.group_integrals {
                text.push_str(&format!(",{}", e / 1e3));
            }
            text.push_str(&format!(",{}\n", r.residual() / 1e3));
        }
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
    }

    /// A few lines for the terminal: the energy input by group, the stored change, the residual
    /// and the closure fraction.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "energy audit {:.3}-{:.3} s (MJ): stored change {:.6}",
            self.t0,
            self.t,
            self.stored_change() / 1e6
        );
        for (g, e) in PowerGroup::ALL.iter().zip(self.group_integrals()) {
            if self.terms.iter().any(|x| x.group == *g) {
                s.push_str(&format!(", {} {:.6}", g.name(), e / 1e6));
            }
        }
        for ((n, e), e0) in self.stored.iter().zip(&self.stored_initial) {
            s.push_str(&format!("\n  stored {n}: change {:.6} MJ", (e - e0) / 1e6));
        }
        for x in &self.terms {
            s.push_str(&format!(
                "\n  {} {}: {:.6} MJ",
                x.group.name(),
                x.name,
                x.integral / 1e6
            ));
        }
        s.push_str(&format!(
            "\nresidual {:.6} MJ = {:.3e} of int P_aero dt (or of the largest term without a rotor)",
            self.residual() / 1e6,
            self.closure()
        ));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fwt_core::PrescribedInput;

    /// A report with one stored energy, one port power and one prescribed input.
    fn report(
        stored: f64,
        watts: f64,
        value: f64,
        sensitivity: f64,
    ) -> Vec<(String, EnergyReport)> {
        let mut r = EnergyReport {
            stored: vec![("kinetic".into(), stored)],
            ..Default::default()
        };
        r.port("aero_loads", watts);
        r.prescribed.push(PrescribedInput {
            name: "blade_pitch1".into(),
            value,
            sensitivity,
        });
        vec![("turbine".into(), r)]
    }

    #[test]
    fn trapezoids_integrate_linear_power_and_sensitivity_exactly() {
        // P = t (W) on 0..2 s: 2 J; E_p = p^2 with p = t / 2: dE/dp = 2 p, work 1 J over 0..2 s.
        let mut a = EnergyAudit::new();
        for n in 0..=8 {
            let t = 0.25 * n as f64;
            let p = t / 2.0;
            a.record(t, &report(3.0 + t * t / 2.0 + p * p, t, p, 2.0 * p))
                .unwrap();
        }
        assert!((a.integral(PowerGroup::Aero) - 2.0).abs() < 1e-14);
        a.keep_row();
        let path = std::env::temp_dir().join(format!("fwt_energy_{}.csv", std::process::id()));
        a.write_csv(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        let mut lines = text.lines();
        assert!(
            lines
                .next()
                .unwrap()
                .starts_with("Time [s],EnStored [kJ],PAero [kW]")
        );
        // t = 2 s: stored change 3 J = 0.003 kJ, EAero 0.002 kJ, residual 0
        let row: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!((row[0], row[1]), (2.0, 0.003));
        assert!((row[1 + PowerGroup::ALL.len() + 1] - 0.002).abs() < 1e-15);
        assert!((a.integral(PowerGroup::Prescribed) - 1.0).abs() < 1e-14);
        // stored change 2 + 1 J: the balance closes
        assert!(a.residual().abs() < 1e-14, "{}", a.residual());
        assert!(a.closure().abs() < 1e-14);
    }

    #[test]
    fn a_wrong_term_shows_in_the_residual_and_changed_terms_are_refused() {
        let mut a = EnergyAudit::new();
        a.record(0.0, &report(0.0, 1.0, 0.0, 0.0)).unwrap();
        // 1 W for 1 s but the stored energy grew by 2 J: 1 J unaccounted
        a.record(1.0, &report(2.0, 1.0, 0.0, 0.0)).unwrap();
        assert!((a.residual() - 1.0).abs() < 1e-15);
        assert!((a.closure() - 1.0).abs() < 1e-15);
        let err = a.record(2.0, &[]).unwrap_err().to_string();
        assert!(err.contains("terms changed"), "{err}");
        let err = a
            .record(2.0, &report(f64::NAN, 1.0, 0.0, 0.0))
            .unwrap_err()
            .to_string();
        assert!(err.contains("not finite"), "{err}");
        assert!(EnergyAudit::new().record(0.0, &[]).is_err(), "no structure");
    }

    #[test]
    fn port_names_fall_into_their_groups() {
        use PowerKind::{Dissipation, Port};
        for (kind, name, group) in [
            (Port, "aero_loads", PowerGroup::Aero),
            (Port, "section_loads_at_hub", PowerGroup::Aero),
            (Port, "hydro_nl_loads", PowerGroup::Hydro),
            (Port, "drag_loads", PowerGroup::Hydro),
            (Port, "mooring_linear_loads", PowerGroup::Mooring),
            (Port, "generator_torque", PowerGroup::Generator),
            (Port, "blade_loads", PowerGroup::Interface),
            (Port, "blade2_loads", PowerGroup::Interface),
            (Dissipation, "tower_damping", PowerGroup::Damping),
            (Port, "wind_on_the_nacelle", PowerGroup::Other),
        ] {
            assert_eq!(PowerGroup::of(kind, name), group, "{name}");
        }
    }
}
