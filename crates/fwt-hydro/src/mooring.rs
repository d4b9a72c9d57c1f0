//! Linear mooring (thesis Eq. 2.28-2.29; HydroDyn's `AddF0`, `AddCLin`, `AddBLin`):
//! `F = F0 - K xi - C xi_dot` about the platform reference point, earth components, with
//! `xi = [position; roll, pitch, yaw]` and `xi_dot = [v; omega]`.

use fwt_core::{
    ChannelSpec, Jacobians, PortSpec, PortValues, PortValuesMut, StateView, Subsystem,
    SubsystemError,
};
use nalgebra::{Matrix6, Vector6};

use crate::error::HydroError;
use crate::kinematics::PlatformDofs;
use crate::linear::{add_input_jacobian, linear_load};

/// Parameters of a linear 6-DoF restoring/damping law (SI: N, N m, N/m, N/rad, N s/m, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearMooringParams {
    /// Preload `F0` (N, N m) — HydroDyn `AddF0`.
    pub preload: Vector6<f64>,
    /// Stiffness `K` acting on `[position; Euler angles]` — HydroDyn `AddCLin`, thesis `Kmoor`.
    pub stiffness: Matrix6<f64>,
    /// Damping `C` acting on `[v; omega]` — HydroDyn `AddBLin`, thesis `Cmoor`.
    pub damping: Matrix6<f64>,
}

impl LinearMooringParams {
    /// The thesis' barge mooring matrices, Eq. (2.28) and (2.29), without preload.
    pub fn thesis_iti_barge() -> Self {
        #[rustfmt::skip]
        let k = Matrix6::from_row_slice(&[
            15900.0, 0.0, 0.0, 0.0, 205100.0, 0.0,
            0.0, 15900.0, 0.0, -205200.0, 0.0, 0.0,
            0.0, 0.0, 24900.0, 0.0, 11400.0, 0.0,
            0.0, -208000.0, 0.0, 26445800.0, -10800.0, -3100.0,
            208000.0, 0.0, 0.0, 10700.0, 26443100.0, 0.0,
            0.0, 0.0, 0.0, -666000.0, 0.0, 24657900.0,
        ]);
        #[rustfmt::skip]
        let c = Matrix6::from_row_slice(&[
            33100.0, 0.0, 0.0, 0.0, 231500.0, 0.0,
            0.0, 33100.0, 0.0, -231600.0, 0.0, 0.0,
            0.0, 0.0, 1997900.0, 0.0, 5500.0, 0.0,
            0.0, -232300.0, 0.0, 294004300.0, -1000.0, -94800.0,
            232300.0, 0.0, 4700.0, 1000.0, 293586500.0, 0.0,
            0.0, 0.0, 0.0, 11800.0, 0.0, 19846000.0,
        ]);
        LinearMooringParams {
            preload: Vector6::zeros(),
            stiffness: k,
            damping: c,
        }
    }

    pub(crate) fn validate(&self) -> Result<(), HydroError> {
        let finite = self
            .preload
            .iter()
            .chain(self.stiffness.iter())
            .chain(self.damping.iter())
            .all(|v| v.is_finite());
        if finite {
            Ok(())
        } else {
            Err(HydroError::invalid("linear mooring", "non-finite entry"))
        }
    }

    /// `F0 - K xi - C xi_dot`.
    pub fn loads(&self, dofs: &PlatformDofs) -> Vector6<f64> {
        self.preload + linear_load(dofs, &self.stiffness, &self.damping, &Matrix6::zeros())
    }
}

/// Channel names `<prefix>Fxi .. <prefix>Mzi` with HydroDyn units.
pub(crate) fn load_channels(prefix: &str) -> Vec<ChannelSpec> {
    ["Fxi", "Fyi", "Fzi", "Mxi", "Myi", "Mzi"]
        .iter()
        .enumerate()
        .map(|(k, s)| ChannelSpec::new(format!("{prefix}{s}"), if k < 3 { "N" } else { "N-m" }))
        .collect()
}

pub(crate) fn read_dofs(port: &str, flat: &[f64]) -> Result<PlatformDofs, SubsystemError> {
    let d = PlatformDofs::from_motion(flat);
    if d.is_finite() {
        Ok(d)
    } else {
        Err(SubsystemError::InvalidInput {
            port: port.to_string(),
            reason: "non-finite motion component".into(),
        })
    }
}

/// Subsystem: input `platform_motion` (`Motion(1)`), output `mooring_loads` (`Loads(1)`),
/// channels `B1AddFxi .. B1AddMzi` (N, N-m).
pub struct LinearMooring {
    name: String,
    params: LinearMooringParams,
    inputs: Vec<PortSpec>,
    outputs: Vec<PortSpec>,
    channels: Vec<ChannelSpec>,
}

impl LinearMooring {
    pub fn new(name: impl Into<String>, params: LinearMooringParams) -> Result<Self, HydroError> {
        params.validate()?;
        Ok(LinearMooring {
            name: name.into(),
            params,
            inputs: vec![
                PortSpec::motion("platform_motion", 1)
                    .at("platform reference point")
                    .describe("platform motion"),
            ],
            outputs: vec![
                PortSpec::loads("mooring_loads", 1)
                    .at("platform reference point")
                    .nominal(1e6)
                    .describe("linear mooring loads about the reference point, earth components"),
            ],
            channels: load_channels("B1Add"),
        })
    }
    pub fn params(&self) -> &LinearMooringParams {
        &self.params
    }
}

impl Subsystem for LinearMooring {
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
    fn outputs(
        &mut self,
        _state: &StateView,
        inputs: PortValues,
        mut outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        let f = self
            .params
            .loads(&read_dofs("platform_motion", inputs.port(0))?);
        outputs.port(0).copy_from_slice(f.as_slice());
        Ok(())
    }
    fn jacobians(
        &mut self,
        _state: &StateView,
        inputs: PortValues,
        jac: &mut Jacobians,
    ) -> Result<bool, SubsystemError> {
        let zero = Matrix6::zeros();
        add_input_jacobian(
            inputs.port(0),
            &self.params.stiffness,
            &self.params.damping,
            &zero,
            |r, c, v| jac.y_u[(r, c)] += v,
        );
        Ok(true)
    }
    fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }
    fn write_channels(&mut self, _state: &StateView, inputs: PortValues, values: &mut [f64]) {
        let f = self
            .params
            .loads(&PlatformDofs::from_motion(inputs.port(0)));
        values[..6].copy_from_slice(f.as_slice());
    }
}
