//! The validation cases: which case file is compared with which reference output, over which
//! window, and with which tolerances. Later issues add rows to [`CASES`].

/// What is compared on one channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Metric {
    /// `RMS(sim - ref) / (max(ref) - min(ref))` over the case window.
    Nrmse,
    /// `|T_d,sim - T_d,ref| / T_d,ref` of the damped period of a free decay.
    DampedPeriodRelativeError,
    /// `|ζ_sim - ζ_ref|` of the damping ratio from the logarithmic decrement.
    DampingRatioAbsoluteError,
    /// `|A_sim / A_ref - 1|`, `A = (max - min) / 2` over the case window: the amplitude of an
    /// oscillating channel.
    HalfRangeRelativeError,
    /// `|mean_sim / mean_ref - 1|` over the case window (for channels with a clear mean).
    MeanRelativeError,
    /// `|std_sim / std_ref - 1|` over the case window.
    StdRelativeError,
}

impl Metric {
    pub fn label(&self) -> &'static str {
        match self {
            Metric::Nrmse => "NRMSE",
            Metric::DampedPeriodRelativeError => "period rel. error",
            Metric::DampingRatioAbsoluteError => "damping ratio abs. error",
            Metric::HalfRangeRelativeError => "amplitude rel. error",
            Metric::MeanRelativeError => "mean rel. error",
            Metric::StdRelativeError => "std rel. error",
        }
    }
}

/// One line of the validation table.
#[derive(Clone, Copy, Debug)]
pub struct Check {
    pub channel: &'static str,
    pub metric: Metric,
    /// `None`: reported but never failing.
    pub tolerance: Option<f64>,
}

const fn check(channel: &'static str, metric: Metric, tolerance: Option<f64>) -> Check {
    Check {
        channel,
        metric,
        tolerance,
    }
}

/// The `fwt-sim` subcommand that runs a case; each writes `<out>/<case-file stem>.out`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Runner {
    /// `fwt-sim run`: the coupled time-domain simulation.
    Run,
    /// `fwt-sim aero`: the rotor alone with prescribed motion (AeroDyn driver equivalent).
    Aero,
}

impl Runner {
    pub fn subcommand(self) -> &'static str {
        match self {
            Runner::Run => "run",
            Runner::Aero => "aero",
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct ValidationCase {
    /// Also the folder `target/validation/<name>/`.
    pub name: &'static str,
    pub runner: Runner,
    /// Relative to the workspace root.
    pub case_file: &'static str,
    /// `--set key=value` overrides applied to the case (a model setting of the same case);
    /// `{reference}` stands for the reference folder.
    pub overrides: &'static [&'static str],
    /// Relative to the reference folder (`$FWT_REFERENCE_DIR` or `../shared/reference`).
    pub reference: &'static str,
    /// Comparison window `[start, end]` in seconds.
    pub window: (f64, f64),
    /// Free-decay analysis stops at the first peak-to-trough height below this fraction of the
    /// first one (see `fwt_sim::output::metrics::analyse_free_decay`).
    pub decay_min_relative_height: f64,
    pub checks: &'static [Check],
    /// User CPU time of the OpenFAST reference run (from the reference README), for `bench`.
    pub openfast_cpu_seconds: Option<f64>,
}

/// The pitch free decay (3a): the checks of the convolution run hold for the state-space one too.
const FREE_DECAY_CHECKS: &[Check] = &[
    check("PtfmPitch", Metric::Nrmse, Some(0.03)),
    check("PtfmPitch", Metric::DampedPeriodRelativeError, Some(0.01)),
    check("PtfmPitch", Metric::DampingRatioAbsoluteError, None),
    check("PtfmHeave", Metric::Nrmse, Some(0.10)),
    check("PtfmSurge", Metric::Nrmse, Some(0.10)),
];

pub const CASES: &[ValidationCase] = &[
    ValidationCase {
        name: "free_decay_pitch4",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/free_decay_pitch4.toml",
        overrides: &[],
        reference: "openfast/free_decay_pitch4/free_decay_pitch4.out",
        window: (0.0, 200.0),
        decay_min_relative_height: 0.05,
        checks: FREE_DECAY_CHECKS,
        openfast_cpu_seconds: Some(41.8),
    },
    ValidationCase {
        name: "free_decay_pitch4_ss",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/free_decay_pitch4_ss.toml",
        overrides: &[],
        reference: "openfast/free_decay_pitch4/free_decay_pitch4.out",
        window: (0.0, 200.0),
        decay_min_relative_height: 0.05,
        checks: FREE_DECAY_CHECKS,
        openfast_cpu_seconds: Some(41.8),
    },
    // 3a with the barge's catenary mooring (MAP++ file) instead of the linear matrix the
    // reference used. Measured PtfmPitch NRMSE 0.023 %, PtfmSurge 3.05 %; heave is reported only:
    // the lines' 2.06 MN vertical pull moves the equilibrium to -0.137 m, where the reference
    // (linear matrix, no preload) settles at 0.
    ValidationCase {
        name: "free_decay_pitch4_catenary",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/free_decay_pitch4_catenary.toml",
        overrides: &[],
        reference: "openfast/free_decay_pitch4/free_decay_pitch4.out",
        window: (0.0, 200.0),
        decay_min_relative_height: 0.05,
        checks: &[
            check("PtfmPitch", Metric::Nrmse, Some(0.001)),
            check("PtfmPitch", Metric::DampedPeriodRelativeError, Some(0.001)),
            check("PtfmPitch", Metric::DampingRatioAbsoluteError, None),
            check("PtfmHeave", Metric::Nrmse, None),
            check("PtfmSurge", Metric::Nrmse, Some(0.06)),
        ],
        openfast_cpu_seconds: Some(41.8),
    },
    // 3c: AeroDyn driver, rigid rotor on a platform pitching 4 deg / 10 s. The first two periods
    // are left out: the two codes start their dynamic-inflow and stall states differently.
    ValidationCase {
        name: "aero_pitching_platform",
        runner: Runner::Aero,
        case_file: "cases/nrel5mw/aero_pitching_platform.toml",
        overrides: &[],
        reference: "openfast/aero_pitching_platform/aero_pitching_platform.out.gz",
        window: (20.0, 59.9875),
        decay_min_relative_height: 0.05,
        checks: &[
            check("RtAeroMxh", Metric::Nrmse, Some(0.03)),
            check("RtAeroFxh", Metric::Nrmse, Some(0.03)),
            check("RtAeroPwr", Metric::Nrmse, Some(0.03)),
            check("B1N1AxInd", Metric::Nrmse, Some(0.03)),
            check("B1N1Alpha", Metric::Nrmse, Some(0.03)),
            check("B1N1Cl", Metric::Nrmse, Some(0.03)),
            check("B1N1Fx", Metric::Nrmse, Some(0.03)),
        ],
        openfast_cpu_seconds: Some(7.5),
    },
    // 3c again, through `fwt-sim run`: the rotor on the rigid turbine with a prescribed base
    // pitch and a held rotor speed, integrated by the coordinator. Tolerances guard the measured
    // values (RtAeroMxh 0.051 %, RtAeroFxh 0.84 %, AxInd 0.19 %, Alpha 0.10 %); issue target 1 %.
    ValidationCase {
        name: "pitching_platform_run",
        runner: Runner::Run,
        case_file: "cases/nrel5mw/pitching_platform_run.toml",
        overrides: &[],
        reference: "openfast/aero_pitching_platform/aero_pitching_platform.out.gz",
        window: (20.0, 59.9875),
        decay_min_relative_height: 0.05,
        checks: &[
            check("RtAeroMxh", Metric::Nrmse, Some(0.0015)),
            check("RtAeroFxh", Metric::Nrmse, Some(0.015)),
            check("RtAeroPwr", Metric::Nrmse, Some(0.0015)),
            check("B1N1AxInd", Metric::Nrmse, Some(0.006)),
            check("B1N1Alpha", Metric::Nrmse, Some(0.003)),
        ],
        openfast_cpu_seconds: Some(7.5),
    },
    // Fixed-base start-up at 14 m/s from 6 rpm with native ROSCO: rotor DoF, aero and control in
    // the coordinator. Measured NRMSE RotSpeed 0.08 %, GenTq 0.24 %, GenPwr 0.22 %, BldPitch1
    // 0.64 % (the pitch settles 0.14 deg higher: the BEM rotor's above-rated power gap),
    // RotThrust 0.38 %, RotTorq 0.23 %.
    ValidationCase {
        name: "startup_14mps_fixed",
        runner: Runner::Run,
        case_file: "cases/nrel5mw/startup_14mps_fixed.toml",
        overrides: &[],
        reference: "openfast/startup_14mps_fixed/startup_14mps_fixed.out.gz",
        window: (0.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: &[
            check("RotSpeed", Metric::Nrmse, Some(0.003)),
            check("GenTq", Metric::Nrmse, Some(0.008)),
            check("GenPwr", Metric::Nrmse, Some(0.008)),
            check("BldPitch1", Metric::Nrmse, Some(0.02)),
            check("RotThrust", Metric::Nrmse, Some(0.012)),
            check("RotTorq", Metric::Nrmse, Some(0.008)),
        ],
        openfast_cpu_seconds: Some(73.6),
    },
    // 3b: the held barge in OpenFAST's wave record (SeaState's components), excitation by
    // frequency synthesis from Barge.3 and the deck's drag member. Measured NRMSE (Hs 2 / 5 m):
    // Wave1Elev 0.013 / 0.012 %, B1WvsFxi 0.0072 / 0.0067 %, B1WvsFzi 0.0027 / 0.0026 %,
    // B1WvsMyi 0.0035 / 0.0033 %; issue target 1 %.
    ValidationCase {
        name: "wave_excitation_hs2",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/wave_excitation_hs2.toml",
        overrides: &[],
        reference: "openfast/wave_excitation_irregular/Hs2/wave_excitation_irregular_Hs2.out.gz",
        window: (0.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: WAVE_EXCITATION_CHECKS,
        openfast_cpu_seconds: Some(76.8),
    },
    ValidationCase {
        name: "wave_excitation_hs5",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/wave_excitation_hs5.toml",
        overrides: &[],
        reference: "openfast/wave_excitation_irregular/Hs5/wave_excitation_irregular_Hs5.out.gz",
        window: (0.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: WAVE_EXCITATION_CHECKS,
        openfast_cpu_seconds: Some(79.8),
    },
    // 3b with the identified state-space excitation (hydro/Barge.ssexctn, 14 states, tc = 12 s)
    // against the same (frequency-synthesis) reference. Measured NRMSE (Hs 2 / 5 m): B1WvsFxi
    // 3.31 / 3.08 %, B1WvsFzi 0.84 / 0.78 %, B1WvsMyi 1.05 / 0.97 %; issue target 5 %.
    ValidationCase {
        name: "wave_excitation_hs2_ss",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/wave_excitation_hs2_ss.toml",
        overrides: &[],
        reference: "openfast/wave_excitation_irregular/Hs2/wave_excitation_irregular_Hs2.out.gz",
        window: (0.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: WAVE_EXCITATION_SS_CHECKS,
        openfast_cpu_seconds: Some(76.8),
    },
    ValidationCase {
        name: "wave_excitation_hs5_ss",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/wave_excitation_hs5_ss.toml",
        overrides: &[],
        reference: "openfast/wave_excitation_irregular/Hs5/wave_excitation_irregular_Hs5.out.gz",
        window: (0.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: WAVE_EXCITATION_SS_CHECKS,
        openfast_cpu_seconds: Some(79.8),
    },
    // 3d: the floating turbine in Hs 2 m waves at 14 m/s, catenary moorings, ROSCO with floating
    // feedback off / on (statistics and the thrust channel, named RtFld* in OpenFAST v5, are
    // checked in tests/floating_turbine.rs). Measured NRMSE over 100-300 s in the comments.
    ValidationCase {
        name: "controller_14mps_floff",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/controller_14mps_floff.toml",
        overrides: &[],
        reference: "openfast/controller_platform_14mps/FlOff/controller_platform_14mps_FlOff.out.gz",
        window: (100.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: &[
            check("PtfmPitch", Metric::Nrmse, Some(0.012)), // 0.45 %
            check("BldPitch1", Metric::Nrmse, Some(0.025)), // 0.96 %
            check("RotSpeed", Metric::Nrmse, Some(0.016)),  // 0.65 %
            check("GenPwr", Metric::Nrmse, Some(0.02)),     // 0.88 %
            check("GenTq", Metric::Nrmse, Some(0.02)),      // 0.85 %
            check("PtfmSurge", Metric::Nrmse, Some(0.03)),  // 1.27 %
            check("PtfmHeave", Metric::Nrmse, Some(0.004)), // 0.12 %
            check("T[1]", Metric::Nrmse, Some(0.025)),      // 1.10 %
            check("Wave1Elev", Metric::Nrmse, Some(0.0005)), // 0.014 %
        ],
        openfast_cpu_seconds: Some(171.6),
    },
    ValidationCase {
        name: "controller_14mps_flon",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/controller_14mps_flon.toml",
        overrides: &[],
        reference: "openfast/controller_platform_14mps/FlOn/controller_platform_14mps_FlOn.out.gz",
        window: (100.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: &[
            check("PtfmPitch", Metric::Nrmse, Some(0.01)), // 0.38 %; issue target 5 %
            check("BldPitch1", Metric::Nrmse, Some(0.04)), // 2.01 %; target 5 %
            check("RotSpeed", Metric::Nrmse, Some(0.01)),  // 0.44 %; target 5 %
            check("GenPwr", Metric::Nrmse, Some(0.025)),   // 1.17 %; target 5 %
            check("GenTq", Metric::Nrmse, Some(0.02)),     // 0.99 %
            check("PtfmSurge", Metric::Nrmse, Some(0.035)), // 1.69 %
            check("PtfmHeave", Metric::Nrmse, Some(0.004)), // 0.13 %
            check("T[1]", Metric::Nrmse, Some(0.035)),     // 1.69 %
            check("Wave1Elev", Metric::Nrmse, Some(0.0005)), // 0.014 %
        ],
        openfast_cpu_seconds: Some(156.5),
    },
    ValidationCase {
        // Thesis 2.4.4: the rotor at 12.1 rpm under gravity, flexible blades (48 substructures,
        // Timoshenko shear), against BeamDyn. Window t >= 20 s as the reference README.
        name: "rotating_blade_gravity",
        runner: Runner::Run,
        case_file: "cases/nrel5mw/rotating_blade_gravity.toml",
        overrides: &[],
        reference: "openfast/rotating_blade_gravity/rotating_blade_gravity_BD.out.gz",
        window: (20.0, 60.0),
        decay_min_relative_height: 0.05,
        checks: &ROTATING_BLADE_CHECKS,
        openfast_cpu_seconds: Some(225.0),
    },
    ValidationCase {
        // The thesis' 10 substructures x 1/8 modes (96 elements).
        name: "rotating_blade_gravity_10x8",
        runner: Runner::Run,
        case_file: "cases/nrel5mw/rotating_blade_gravity.toml",
        overrides: &[
            "blades.substructures=10",
            "blades.modes=0.125",
            "blades.elements_per_interval=2",
        ],
        reference: "openfast/rotating_blade_gravity/rotating_blade_gravity_BD.out.gz",
        window: (20.0, 60.0),
        decay_min_relative_height: 0.05,
        checks: &ROTATING_BLADE_CHECKS,
        openfast_cpu_seconds: Some(225.0),
    },
    ValidationCase {
        // The fully flexible turbine (tower, blades, drivetrain) on the barge in steady 14 m/s
        // and Hs 2 m waves, against OpenFAST ElastoDyn; statistics over t >= 100 s.
        name: "full_14mps_steady",
        runner: Runner::Run,
        case_file: "cases/nrel5mw_itibarge/full_14mps_steady.toml",
        overrides: &[],
        reference: "openfast/full_14mps_steady/full_14mps_steady.out.gz",
        window: (100.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: &FULL_14MPS_CHECKS,
        openfast_cpu_seconds: Some(162.6),
    },
    ValidationCase {
        // The same test from OpenFAST's own deck (`fwt-sim run X.fst`, docs/decks.md): the
        // reference run's primary file beside the deck's module files, OpenFAST's wave record
        // replayed. The import approximates ElastoDyn's modal members by beam chains with
        // stated EA/GJ ratios and Rayleigh-frequency damping, where the hand-written case takes
        // them from a BeamDyn file; measured within 0.3 points of the hand-written row on every
        // statistic below (mean / std: RotSpeed +0.1 / -4.4 %, GenPwr +0.6 / -7.9 %, BldPitch1
        // +0.4 / -1.3 %, PtfmPitch +1.2 / -4.0 %, PtfmSurge +1.8 / +2.2 %, OoPDefl1 +5.3 / -4.1 %,
        // TTDspFA +7.0 / +2.3 %, RootMyc1 +2.2 / -3.2 %, TwrBsMyt +1.6 / -3.3 %), so the same
        // checks apply.
        name: "full_14mps_steady_deck",
        runner: Runner::Run,
        case_file: "deck:openfast/full_14mps_steady/inputs/full_14mps_steady.fst",
        overrides: &[
            "waves={components=\"{reference}/openfast/wave_excitation_irregular/Hs2/wave_excitation_irregular_Hs2_wave_components.csv\"}",
        ],
        reference: "openfast/full_14mps_steady/full_14mps_steady.out.gz",
        window: (100.0, 300.0),
        decay_min_relative_height: 0.05,
        checks: &FULL_14MPS_CHECKS,
        openfast_cpu_seconds: Some(162.6),
    },
];

/// The full flexible turbine vs OpenFAST: means and standard deviations (t >= 100 s). Measured
/// (blades and tower rigid in torsion, as ElastoDyn): mean / std RotSpeed +0.1 / -4.2 %, GenPwr
/// +0.6 / -7.7 %, BldPitch1 +0.4 / -1.2 %, PtfmPitch +1.1 / -3.8 %, PtfmSurge +1.8 / +2.2 %,
/// OoPDefl1 +5.3 / -4.0 %, TTDspFA +7.0 / +2.5 %, RootMyc1 +2.2 / -3.0 %, TwrBsMyt +1.5 / -3.1 %,
/// T[1] -0.3 / +1.3 %, NacYaw (the yaw bearing's DoF: thousandths of a degree) -14.3 / +5.8 %.
/// The deflection means are above ElastoDyn's because our finite-element blade and tower are
/// softer than its assumed mode shapes (Rayleigh-Ritz upper bounds).
const FULL_14MPS_CHECKS: [Check; 22] = [
    check("RotSpeed", Metric::MeanRelativeError, Some(0.01)),
    check("RotSpeed", Metric::StdRelativeError, Some(0.12)),
    check("GenPwr", Metric::MeanRelativeError, Some(0.02)),
    check("GenPwr", Metric::StdRelativeError, Some(0.15)),
    check("BldPitch1", Metric::MeanRelativeError, Some(0.02)),
    check("BldPitch1", Metric::StdRelativeError, Some(0.06)),
    check("PtfmPitch", Metric::MeanRelativeError, Some(0.04)),
    check("PtfmPitch", Metric::StdRelativeError, Some(0.10)),
    check("PtfmSurge", Metric::MeanRelativeError, Some(0.05)),
    check("PtfmSurge", Metric::StdRelativeError, Some(0.06)),
    check("OoPDefl1", Metric::MeanRelativeError, Some(0.10)),
    check("OoPDefl1", Metric::StdRelativeError, Some(0.10)),
    check("TTDspFA", Metric::MeanRelativeError, Some(0.12)),
    check("TTDspFA", Metric::StdRelativeError, Some(0.08)),
    check("RootMyc1", Metric::MeanRelativeError, Some(0.05)),
    check("RootMyc1", Metric::StdRelativeError, Some(0.08)),
    check("TwrBsMyt", Metric::MeanRelativeError, Some(0.04)),
    check("TwrBsMyt", Metric::StdRelativeError, Some(0.08)),
    check("T[1]", Metric::MeanRelativeError, Some(0.01)),
    check("T[1]", Metric::StdRelativeError, Some(0.04)),
    check("NacYaw", Metric::MeanRelativeError, Some(0.30)),
    check("NacYaw", Metric::StdRelativeError, Some(0.15)),
];

/// Rotating blade vs BeamDyn: issue target 5 % on the amplitudes and means of the tip
/// deflections and root moments. Measured (48 / 10x8 substructures): TipTDxr +1.4 / +2.4 %,
/// TipTDyr +0.5 / +0.9 %, TipTDzr +1.3 / +1.2 %, RootMxr -0.2 / +0.2 %, RootMyr -1.5 / +0.4 %,
/// RootMzr -0.2 / +1.2 %; means TipTDzr +0.5 %, RootFzr +0.06 %.
const ROTATING_BLADE_CHECKS: [Check; 11] = [
    check("B1TipTDxr", Metric::HalfRangeRelativeError, Some(0.05)),
    check("B1TipTDyr", Metric::HalfRangeRelativeError, Some(0.02)),
    check("B1TipTDzr", Metric::HalfRangeRelativeError, Some(0.03)),
    check("B1TipTDzr", Metric::MeanRelativeError, Some(0.015)),
    check("B1RootMxr", Metric::HalfRangeRelativeError, Some(0.01)),
    check("B1RootMyr", Metric::HalfRangeRelativeError, Some(0.04)),
    check("B1RootMzr", Metric::HalfRangeRelativeError, Some(0.03)),
    check("B1RootFzr", Metric::MeanRelativeError, Some(0.003)),
    // the 3P shaft torque of the three blades' gravity deflections, +3.3 % (48 substructures)
    check("RotTorq", Metric::HalfRangeRelativeError, Some(0.07)),
    check("B1TipTDyr", Metric::Nrmse, None),
    check("B1RootMxr", Metric::Nrmse, None),
];

/// Case 3b with the state-space excitation: tolerances above the identification error.
const WAVE_EXCITATION_SS_CHECKS: &[Check] = &[
    check("Wave1Elev", Metric::Nrmse, Some(0.0005)),
    check("B1WvsFxi", Metric::Nrmse, Some(0.05)),
    check("B1WvsFzi", Metric::Nrmse, Some(0.025)),
    check("B1WvsMyi", Metric::Nrmse, Some(0.03)),
];

/// Case 3b (both sea states). The drag member (`MrsnFD*`, no HydroDyn channel of its own) is
/// checked in `tests/wave_excitation.rs` against HydroDyn's `HydroF* - B1Wvs* - B1HdS*`.
const WAVE_EXCITATION_CHECKS: &[Check] = &[
    check("Wave1Elev", Metric::Nrmse, Some(0.0005)),
    check("B1WvsFxi", Metric::Nrmse, Some(0.0003)),
    check("B1WvsFzi", Metric::Nrmse, Some(0.0003)),
    check("B1WvsMyi", Metric::Nrmse, Some(0.0003)),
];

pub fn find(name: &str) -> Option<&'static ValidationCase> {
    CASES.iter().find(|c| c.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case_names_are_unique_and_windows_are_ordered() {
        for (i, a) in CASES.iter().enumerate() {
            assert!(a.window.0 < a.window.1, "{}", a.name);
            assert!(!a.checks.is_empty(), "{}", a.name);
            assert!(
                CASES[i + 1..].iter().all(|b| b.name != a.name),
                "duplicate case {}",
                a.name
            );
        }
    }

    #[test]
    fn every_checked_channel_exists_in_its_reference_file() {
        for case in CASES {
            let Some(path) = crate::reference_path(None, case) else {
                fwt_core::testdata::require_or_skip(&format!(
                    "reference {} not found",
                    case.reference
                ));
                continue;
            };
            let out = fwt_sim::output::read_openfast_out(&path).unwrap();
            for check in case.checks {
                assert!(
                    out.channel(check.channel).is_some(),
                    "{}: no channel {}",
                    case.name,
                    check.channel
                );
            }
            let time = out.time();
            assert!(
                time[0] <= case.window.0 && *time.last().unwrap() >= case.window.1,
                "{}",
                case.name
            );
        }
    }
}
