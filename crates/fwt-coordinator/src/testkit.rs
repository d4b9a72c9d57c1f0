//! Canonical linear subsystems with known exact solutions, for testing the coordinator and for
//! downstream crates that want to test their own subsystems in an assembly.

use fwt_core::{
    DynamicsOut, PortKind, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError, VariableSpec,
};
use nalgebra::{DMatrix, DVector};

/// `M q'' + C q' + K q = f_in + B_f u` on `n` coordinates; output `position` (the vector `q`).
/// With `with_force_input`, an input port `force` (vector of length `n`) is added to the right side.
pub struct LinearSecondOrder {
    name: String,
    pub mass: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    q0: Vec<f64>,
    qd0: Vec<f64>,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    coords: Vec<VariableSpec>,
}

impl LinearSecondOrder {
    pub fn new(
        name: &str,
        mass: DMatrix<f64>,
        damping: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        q0: Vec<f64>,
        qd0: Vec<f64>,
        with_force_input: bool,
    ) -> Self {
        let n = q0.len();
        let inputs = if with_force_input {
            vec![PortSpec::new("force", PortKind::Vector(n), "N")]
        } else {
            vec![]
        };
        let outputs = vec![PortSpec::new("position", PortKind::Vector(n), "m")];
        let kmax = stiffness.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let coords = (0..n)
            .map(|i| VariableSpec::new(format!("q{i}"), "m", 1.0, kmax))
            .collect();
        LinearSecondOrder {
            name: name.into(),
            mass,
            damping,
            stiffness,
            q0,
            qd0,
            inputs,
            outputs,
            coords,
        }
    }
}

impl Subsystem for LinearSecondOrder {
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
        q.copy_from_slice(&self.q0);
        qd.copy_from_slice(&self.qd0);
    }
    fn feedthrough(&self, _o: usize, _i: usize) -> bool {
        false
    }
    fn outputs(
        &mut self,
        s: &StateView,
        _u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        y.port(0).copy_from_slice(s.q);
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        u: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        let q = DVector::from_column_slice(s.q);
        let qd = DVector::from_column_slice(s.qd);
        let qdd = DVector::from_column_slice(s.qdd);
        let mut r = &self.mass * qdd + &self.damping * qd + &self.stiffness * q;
        if !self.inputs.is_empty() {
            r -= DVector::from_column_slice(u.port(0));
        }
        out.residual.copy_from_slice(r.as_slice());
        Ok(())
    }
}

/// `x' = A x + B u`, `y = C x + D u` with input port `u` (unit `in_unit`) and output `y`
/// (unit `out_unit`); without inputs when `B` has no columns.
pub struct LinearFirstOrder {
    name: String,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    x0: Vec<f64>,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    states: Vec<VariableSpec>,
}

impl LinearFirstOrder {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        x0: Vec<f64>,
        in_unit: &str,
        out_unit: &str,
    ) -> Self {
        let inputs = if b.ncols() > 0 {
            vec![PortSpec::new("u", PortKind::Vector(b.ncols()), in_unit)]
        } else {
            vec![]
        };
        let outputs = vec![PortSpec::new("y", PortKind::Vector(c.nrows()), out_unit)];
        let amax = a.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let states = (0..x0.len())
            .map(|i| VariableSpec::new(format!("x{i}"), "-", 1.0, amax))
            .collect();
        LinearFirstOrder {
            name: name.into(),
            a,
            b,
            c,
            d,
            x0,
            inputs,
            outputs,
            states,
        }
    }
}

impl Subsystem for LinearFirstOrder {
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
    fn states(&self) -> &[VariableSpec] {
        &self.states
    }
    fn initial_conditions(&self, _q: &mut [f64], _qd: &mut [f64], x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }
    fn feedthrough(&self, _o: usize, _i: usize) -> bool {
        self.d.iter().any(|v| *v != 0.0)
    }
    fn outputs(
        &mut self,
        s: &StateView,
        u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let x = DVector::from_column_slice(s.x);
        let mut out = &self.c * x;
        if !self.inputs.is_empty() {
            out += &self.d * DVector::from_column_slice(u.port(0));
        }
        y.port(0).copy_from_slice(out.as_slice());
        Ok(())
    }
    fn dynamics(
        &mut self,
        s: &StateView,
        u: PortValues,
        out: DynamicsOut,
    ) -> Result<(), SubsystemError> {
        let x = DVector::from_column_slice(s.x);
        let mut xdot = &self.a * x;
        if !self.inputs.is_empty() {
            xdot += &self.b * DVector::from_column_slice(u.port(0));
        }
        out.xdot.copy_from_slice(xdot.as_slice());
        Ok(())
    }
}

/// A constant vector output `value` (unit `unit`).
pub struct Constant {
    name: String,
    value: Vec<f64>,
    outputs: Vec<PortSpec>,
}

impl Constant {
    pub fn new(name: &str, value: Vec<f64>, unit: &str) -> Self {
        let outputs = vec![PortSpec::new("value", PortKind::Vector(value.len()), unit)];
        Constant {
            name: name.into(),
            value,
            outputs,
        }
    }
}

impl Subsystem for Constant {
    fwt_core::stateless_checkpoint!();

    fn name(&self) -> &str {
        &self.name
    }
    fn input_ports(&self) -> &[PortSpec] {
        &[]
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn outputs(
        &mut self,
        _s: &StateView,
        _u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        y.port(0).copy_from_slice(&self.value);
        Ok(())
    }
}
