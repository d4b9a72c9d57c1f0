//! A controller chosen by configuration (case files): native ROSCO or an external library,
//! built into a `Box<dyn Controller>` so that a coordinator handles both alike.

use crate::ControlError;
use crate::continuous_pi::{ContinuousPi, ContinuousPiParameters};
use crate::controller::{Controller, ControllerCommands};
use crate::discon::{DisconConfig, DisconLibrary, find_rosco_library};
use crate::params::RoscoParameters;
use crate::rosco::{FloatingFeedbackSignal, Rosco};
use crate::subsystem::ControllerSubsystem;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Which implementation runs.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// The Rust ROSCO of this crate.
    Native,
    /// A Bladed-style shared library called through `DISCON`.
    Library,
    /// ROSCO's speed loops as continuous states ([`crate::ContinuousPi`]): the closed loop in a
    /// linearisation.
    #[serde(rename = "continuous_pi")]
    ContinuousPi,
}

/// Where the native floating feedback takes its rotation rate from.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum FloatingSignal {
    /// As `Fl_Mode` in the parameter file says (integrated tower-top acceleration).
    #[default]
    ParameterFile,
    /// The measured platform pitch rate.
    PlatformPitchRate,
}

/// A controller section of a case file (`deny_unknown_fields`; paths relative to the case file).
#[derive(Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// `"native"` or `"library"`.
    pub controller: ControllerKind,
    /// The controller's parameter file (ROSCO `DISCON.IN`).
    pub parameters: PathBuf,
    /// Library only: its path, or `"auto"` (default): `$FWT_DISCON_LIB`, else the `rosco`
    /// Python package's `libdiscon.so`.
    pub library: Option<String>,
    /// Library only: exported procedure (default `"DISCON"`).
    pub procedure: Option<String>,
    /// Library only: blade pitch limits written to avrSWAP records 6/7, rad (default
    /// `[0, pi/2]`).
    pub pitch_limits: Option<[f64; 2]>,
    /// Native only: floating-feedback signal (`"parameter_file"` default, or
    /// `"platform_pitch_rate"`).
    pub floating_feedback_signal: Option<FloatingSignal>,
    /// `continuous_pi` only: factor on the pitch gains (default 1).
    pub gain_scale: Option<f64>,
    /// `continuous_pi` only: `[scale, until]`, the gains scaled by `scale` for `t < until` s.
    pub run_up_gain_scale: Option<[f64; 2]>,
}

impl ControllerConfig {
    /// Builds the controller with sample period `dt` (s); `base` is the folder relative paths
    /// refer to, `output_root` where a library may write (ROSCO: `<root>.RO.dbg`).
    pub fn build(
        &self,
        base: &Path,
        dt: f64,
        output_root: &Path,
    ) -> Result<Box<dyn Controller>, ControlError> {
        let parameters = base.join(&self.parameters);
        let misplaced = |key: &str| ControlError::InvalidInput {
            signal: key.into(),
            reason: format!(
                "`{key}` is not used with controller = {:?}",
                self.controller
            ),
        };
        for (key, used) in [
            ("gain_scale", self.gain_scale.is_some()),
            ("run_up_gain_scale", self.run_up_gain_scale.is_some()),
        ] {
            if used && self.controller != ControllerKind::ContinuousPi {
                return Err(misplaced(key));
            }
        }
        match self.controller {
            ControllerKind::ContinuousPi => Err(ControlError::InvalidInput {
                signal: "controller".into(),
                reason: "continuous_pi is a subsystem with states, not a sampled controller: \
                         build it with ControllerConfig::build_subsystem"
                    .into(),
            }),
            ControllerKind::Native => {
                if self.library.is_some() {
                    return Err(misplaced("library"));
                }
                if self.procedure.is_some() {
                    return Err(misplaced("procedure"));
                }
                if self.pitch_limits.is_some() {
                    return Err(misplaced("pitch_limits"));
                }
                let signal = match self.floating_feedback_signal.unwrap_or_default() {
                    FloatingSignal::ParameterFile => FloatingFeedbackSignal::FromParameterFile,
                    FloatingSignal::PlatformPitchRate => FloatingFeedbackSignal::PlatformPitchRate,
                };
                Ok(Box::new(
                    Rosco::from_file(&parameters, dt)?.with_floating_feedback_signal(signal),
                ))
            }
            ControllerKind::Library => {
                if self.floating_feedback_signal.is_some() {
                    return Err(misplaced("floating_feedback_signal"));
                }
                let library = match self.library.as_deref() {
                    None | Some("auto") => {
                        find_rosco_library().map_err(|reason| ControlError::LibraryLoad {
                            path: PathBuf::from("auto"),
                            reason,
                        })?
                    }
                    Some(p) => base.join(p),
                };
                let [lo, hi] = self
                    .pitch_limits
                    .unwrap_or([0.0, std::f64::consts::FRAC_PI_2]);
                Ok(Box::new(DisconLibrary::load(DisconConfig {
                    library,
                    procedure: self.procedure.clone().unwrap_or_else(|| "DISCON".into()),
                    input_file: parameters,
                    output_root: output_root.to_path_buf(),
                    dt,
                    pitch_limits: (lo, hi),
                })?))
            }
        }
    }
}

impl ControllerConfig {
    /// The controller as a coordinator subsystem named `name`: a sampled controller wrapped in
    /// [`ControllerSubsystem`] (holding `initial` until its first sample), or the continuous
    /// loops ([`ContinuousPi`]) started at the initial commands' pitch and
    /// `initial_generator_speed` (rad/s). `generator_efficiency` (0-1) gives the sampled
    /// controller its measured electrical power.
    #[allow(clippy::too_many_arguments)]
    pub fn build_subsystem(
        &self,
        name: &str,
        base: &Path,
        dt: f64,
        output_root: &Path,
        initial: ControllerCommands,
        initial_generator_speed: f64,
        generator_efficiency: f64,
    ) -> Result<Box<dyn fwt_core::Subsystem>, ControlError> {
        if self.controller != ControllerKind::ContinuousPi {
            let controller = self.build(base, dt, output_root)?;
            return Ok(Box::new(ControllerSubsystem::new(
                name,
                controller,
                initial,
                generator_efficiency,
            )));
        }
        for (key, used) in [
            ("library", self.library.is_some()),
            ("procedure", self.procedure.is_some()),
            ("pitch_limits", self.pitch_limits.is_some()),
            (
                "floating_feedback_signal",
                self.floating_feedback_signal.is_some(),
            ),
        ] {
            if used {
                return Err(ControlError::InvalidInput {
                    signal: key.into(),
                    reason: format!("`{key}` is not used with controller = \"continuous_pi\""),
                });
            }
        }
        let (parameters, _) = RoscoParameters::read(&base.join(&self.parameters))?;
        let mut loops = ContinuousPiParameters::from_rosco(&parameters)?;
        let bad = |key: &str, reason: String| ControlError::InvalidInput {
            signal: key.into(),
            reason,
        };
        if let Some(scale) = self.gain_scale {
            if !(scale.is_finite() && scale >= 0.0) {
                return Err(bad("gain_scale", format!("must be >= 0, got {scale}")));
            }
            loops.gain_scale = scale;
        }
        if let Some([scale, until]) = self.run_up_gain_scale {
            if !(scale.is_finite() && scale >= 0.0 && until.is_finite()) {
                return Err(bad(
                    "run_up_gain_scale",
                    format!("[scale >= 0, until (s)] expected, got [{scale}, {until}]"),
                ));
            }
            loops.run_up = Some((scale, until));
        }
        Ok(Box::new(ContinuousPi::new(
            name,
            loops,
            initial_generator_speed,
            initial.blade_pitch[0],
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuous_pi_keys_belong_to_it_alone() {
        let Some(discon) = fwt_core::testdata::reference_file("openfast/deck/DISCON.IN") else {
            return;
        };
        let base = discon.parent().unwrap().to_path_buf();
        let native: ControllerConfig = toml::from_str(
            "controller = \"native\"\nparameters = \"DISCON.IN\"\ngain_scale = 0.5\n",
        )
        .unwrap();
        let e = native
            .build(&base, 0.0125, Path::new("/tmp/x"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("gain_scale"), "{e}");
        let initial = ControllerCommands {
            generator_torque: 0.0,
            blade_pitch: [0.1; 3],
        };
        let build = |text: &str| {
            let c: ControllerConfig = toml::from_str(text).unwrap();
            c.build_subsystem(
                "control",
                &base,
                0.0125,
                Path::new("/tmp/x"),
                initial,
                100.0,
                0.944,
            )
        };
        let s = build(
            "controller = \"continuous_pi\"\nparameters = \"DISCON.IN\"\nrun_up_gain_scale = [0.25, 100.0]\n",
        )
        .unwrap();
        assert_eq!(s.states().len(), 2);
        let e =
            build("controller = \"continuous_pi\"\nparameters = \"DISCON.IN\"\ngain_scale = -1\n")
                .err()
                .unwrap();
        assert!(e.to_string().contains("gain_scale"), "{e}");
    }

    #[test]
    fn native_config_builds_and_misplaced_or_unknown_keys_are_refused() {
        // The ROSCO parameter files are third-party deck files, read from ../shared.
        let Some(discon) = fwt_core::testdata::reference_file("openfast/deck/DISCON.IN") else {
            return;
        };
        let base = discon.parent().unwrap().to_path_buf();
        let c: ControllerConfig = toml::from_str("controller = \"native\"\nparameters = \"DISCON.IN\"\nfloating_feedback_signal = \"platform_pitch_rate\"\n").unwrap();
        let built = c.build(&base, 0.0125, Path::new("/tmp/x")).unwrap();
        assert_eq!(built.sample_period(), 0.0125);
        assert!(built.describe().contains("native"));
        let bad = ControllerConfig {
            library: Some("auto".into()),
            ..c
        };
        let e = bad
            .build(&base, 0.0125, Path::new("/tmp/x"))
            .err()
            .expect("refused")
            .to_string();
        assert!(e.contains("library"), "{e}");
        let e = toml::from_str::<ControllerConfig>(
            "controller = \"native\"\nparameters = \"x\"\ngain = 2\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("gain"), "{e}");
    }
}
