//! The floating turbine in wind and waves (case 3d of the reference): the NREL 5-MW on the ITI
//! barge, rigid turbine with the generator DoF, steady 14 m/s, JONSWAP Hs 2 m from the 3b wave
//! components, the deck's catenary moorings and drag member, ROSCO with floating feedback off and
//! on — all through `fwt-sim run` (the one coordinator), against OpenFAST.

use fwt_integration_tests::{channel, have_reference, mean_between, run_case};
use fwt_sim::output::metrics::{Window, nrmse};
use fwt_sim::output::{OutFile, read_openfast_out};
use fwt_sim::runner::MemorySink;

/// Channels compared, ours and the reference's name (OpenFAST v5 calls the rotor loads RtFld*).
const CHANNELS: &[(&str, &str)] = &[
    ("BldPitch1", "BldPitch1"),
    ("RotSpeed", "RotSpeed"),
    ("GenPwr", "GenPwr"),
    ("GenTq", "GenTq"),
    ("PtfmPitch", "PtfmPitch"),
    ("PtfmSurge", "PtfmSurge"),
    ("PtfmHeave", "PtfmHeave"),
    ("RtAeroFxh", "RtFldFxh"),
    ("T[1]", "T[1]"),
];

/// Mean and standard deviation from `from` on (the one metric module's window statistics).
fn stats(t: &[f64], v: &[f64], from: f64) -> (f64, f64) {
    let end = t.last().copied().unwrap_or(from);
    let s = fwt_sim::output::metrics::window_statistics(
        t,
        v,
        fwt_sim::output::metrics::Window::new(from - 1e-9, end),
    )
    .expect("a window with samples");
    (s.mean, s.std)
}

struct Comparison {
    /// (channel, our mean, their mean, our std, their std, NRMSE over 100-300 s)
    rows: Vec<(&'static str, f64, f64, f64, f64, f64)>,
}

impl Comparison {
    fn of(sink: &MemorySink, r: &OutFile) -> Self {
        let rows = CHANNELS
            .iter()
            .map(|&(ours, theirs)| {
                let v = channel(sink, ours);
                let rv = r
                    .channel(theirs)
                    .unwrap_or_else(|| panic!("{theirs} not in the reference"));
                let (m, s) = stats(&sink.time, &v, 100.0);
                let (rm, rs) = stats(r.time(), rv, 100.0);
                let e = nrmse(&sink.time, &v, r.time(), rv, Window::new(100.0, 300.0)).unwrap();
                (ours, m, rm, s, rs, e)
            })
            .collect();
        Comparison { rows }
    }
    fn print(&self, label: &str) {
        println!(
            "{label}: channel, mean (ours / OpenFAST), std (ours / OpenFAST), NRMSE 100-300 s"
        );
        for (n, m, rm, s, rs, e) in &self.rows {
            println!(
                "  {n:10} {m:12.5} / {rm:12.5} ({:+.2}%)   {s:11.5} / {rs:11.5} ({:+.1}%)   {:.2}%",
                100.0 * (m / rm - 1.0),
                100.0 * (s / rs - 1.0),
                100.0 * e
            );
        }
    }
    fn get(&self, name: &str) -> (f64, f64, f64, f64, f64) {
        let r = self.rows.iter().find(|r| r.0 == name).unwrap();
        (r.1, r.2, r.3, r.4, r.5)
    }
    /// Issue targets: means within 2 %, standard deviations within 10 %.
    fn assert_statistics(&self) {
        for (n, m, rm, s, rs, _) in &self.rows {
            assert!((m / rm - 1.0).abs() < 0.02, "{n}: mean {m} vs {rm}");
            assert!((s / rs - 1.0).abs() < 0.10, "{n}: std {s} vs {rs}");
        }
    }
}

fn reference(run: &str) -> Option<OutFile> {
    let p = have_reference(&format!(
        "openfast/controller_platform_14mps/{run}/controller_platform_14mps_{run}.out.gz"
    ))?;
    Some(read_openfast_out(p).unwrap())
}

#[test]
fn floating_feedback_off_and_on_match_openfast_statistics_and_time_series() {
    let (Some(r_off), Some(r_on)) = (reference("FlOff"), reference("FlOn")) else {
        return;
    };
    let (off, s_off) = run_case("nrel5mw_itibarge/controller_14mps_floff.toml", &[]);
    let (on, s_on) = run_case("nrel5mw_itibarge/controller_14mps_flon.toml", &[]);
    println!("FlOff: {}\nFlOn:  {}", s_off.line(), s_on.line());
    let c_off = Comparison::of(&off, &r_off);
    let c_on = Comparison::of(&on, &r_on);
    c_off.print("FlOff");
    c_on.print("FlOn");
    c_off.assert_statistics();
    c_on.assert_statistics();
    // FlOn time series (issue target 5 % each). Measured: PtfmPitch 0.38 %, BldPitch1 2.0 %,
    // RotSpeed 0.44 %, GenPwr 1.17 %.
    for (name, guard) in [
        ("PtfmPitch", 0.01),
        ("BldPitch1", 0.04),
        ("RotSpeed", 0.01),
        ("GenPwr", 0.025),
    ] {
        let e = c_on.get(name).4;
        assert!(e < guard, "FlOn {name} NRMSE {e}");
    }
    // FlOff, measured: PtfmPitch 0.45 %, BldPitch1 0.96 %, RotSpeed 0.65 %, GenPwr 0.88 %.
    for (name, guard) in [
        ("PtfmPitch", 0.012),
        ("BldPitch1", 0.025),
        ("RotSpeed", 0.016),
        ("GenPwr", 0.02),
    ] {
        let e = c_off.get(name).4;
        assert!(e < guard, "FlOff {name} NRMSE {e}");
    }
    // Floating feedback cuts the platform-pitch standard deviation (reference: 3.2x; issue: >= 2.5x).
    let ratio = c_off.get("PtfmPitch").2 / c_on.get("PtfmPitch").2;
    let ref_ratio = c_off.get("PtfmPitch").3 / c_on.get("PtfmPitch").3;
    println!("PtfmPitch std FlOff / FlOn: {ratio:.2} (OpenFAST {ref_ratio:.2})");
    assert!(ratio >= 2.5 && (ratio / ref_ratio - 1.0).abs() < 0.05);
}

#[test]
fn the_remaining_pitch_offset_comes_from_the_rotor_aerodynamics_shown_by_replaying_openfasts_platform_motion()
 {
    // Swap: OpenFAST's FlOff platform motion prescribed to our aero + control (no hydro, no
    // mooring). If the blade-pitch mean offset stays, hydrodynamics, mooring and structure are
    // not its cause.
    let Some(r) = reference("FlOff") else {
        return;
    };
    let motion = have_reference(
        "openfast/controller_platform_14mps/FlOff/controller_platform_14mps_FlOff.out.gz",
    )
    .unwrap();
    let text = format!(
        r#"
[simulation]
duration = 300.0
dt = 0.0125
output_dt = 0.05
outputs = ["out"]
[structure]
file = "{structure}"
[rotor]
gearbox_ratio = 97.0
generator_inertia = 534.116
generator_efficiency = 0.944
initial_speed = "6 rpm"
imu_offset = [-3.09528, 0.0, 2.23336]
[base_motion]
mode = "prescribed"
file = "{motion}"
[wind]
type = "uniform"
speed = 14.0
[aero]
rotor = "{rotor}"
[control]
controller = "native"
parameters = "{discon}"
"#,
        structure = fwt_integration_tests::case_path("nrel5mw_itibarge/structure.toml").display(),
        rotor = fwt_integration_tests::case_path("nrel5mw/nrel5mw_rotor.toml").display(),
        motion = motion.display(),
        discon = have_reference("openfast/deck/DISCON.IN").unwrap().display(),
    );
    let dir = std::env::temp_dir().join(format!("fwt_swap_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("swap.toml");
    std::fs::write(&path, text).unwrap();
    let case = fwt_sim::case::Case::load(&path, &[]).unwrap();
    let mut sink = MemorySink::default();
    fwt_sim::runner::run_with_sink(&case, &mut sink, false).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let t = &sink.time;
    let pitch = mean_between(t, &channel(&sink, "BldPitch1"), 100.0, 300.0);
    let ref_pitch = mean_between(r.time(), r.channel("BldPitch1").unwrap(), 100.0, 300.0);
    let e_pitch = nrmse(
        t,
        &channel(&sink, "BldPitch1"),
        r.time(),
        r.channel("BldPitch1").unwrap(),
        Window::new(100.0, 300.0),
    )
    .unwrap();
    let e_speed = nrmse(
        t,
        &channel(&sink, "RotSpeed"),
        r.time(),
        r.channel("RotSpeed").unwrap(),
        Window::new(100.0, 300.0),
    )
    .unwrap();
    println!(
        "OpenFAST's platform motion replayed: BldPitch1 mean {pitch:.4} vs {ref_pitch:.4} deg ({:+.2}%), NRMSE BldPitch1 {:.2}%, RotSpeed {:.2}%",
        100.0 * (pitch / ref_pitch - 1.0),
        100.0 * e_pitch,
        100.0 * e_speed
    );
    // Measured +1.35 % (the coupled run: +1.33 %): the offset is the aerodynamics' (the native
    // controller equals the DISCON library to 1e-8).
    assert!(pitch / ref_pitch - 1.0 > 0.008 && pitch / ref_pitch - 1.0 < 0.02);
    // With the platform motion equal, the time-series gap shrinks (coupled: 0.96 %, 0.65 %).
    assert!(e_pitch < 0.0096 && e_speed < 0.0065, "{e_pitch} {e_speed}");
}

#[test]
fn native_rosco_equals_the_discon_library_in_the_floating_loop() {
    if reference("FlOn").is_none() {
        return;
    }
    if fwt_core::testdata::or_skip(fwt_control::find_rosco_library(), "no ROSCO library").is_none()
    {
        return;
    }
    let (native, _) = run_case(
        "nrel5mw_itibarge/controller_14mps_flon.toml",
        &["simulation.duration=100"],
    );
    let (library, _) = run_case(
        "nrel5mw_itibarge/controller_14mps_flon.toml",
        &["simulation.duration=100", "control.controller=library"],
    );
    for name in ["BldPitch1", "GenTq"] {
        let e = nrmse(
            &native.time,
            &channel(&native, name),
            &library.time,
            &channel(&library, name),
            Window::new(0.0, 100.0),
        )
        .unwrap();
        println!("floating loop, native vs library {name}: NRMSE {e:.2e}");
        // Issue target 0.5 %.
        assert!(e < 0.005, "{name} {e}");
    }
}

#[test]
fn rough_sea_and_25_mps_wind_stay_finite_for_300_s() {
    let Some(hs5) = have_reference(
        "openfast/wave_excitation_irregular/Hs5/wave_excitation_irregular_Hs5_wave_components.csv",
    ) else {
        return;
    };
    let (sink, summary) = run_case(
        "nrel5mw_itibarge/controller_14mps_floff.toml",
        &[
            "wind.speed=25",
            &format!("waves.components={}", hs5.display()),
        ],
    );
    println!("Hs 5 m, 25 m/s: {}", summary.line());
    assert!((summary.simulated_time - 300.0).abs() < 1e-9);
    for name in ["PtfmPitch", "PtfmSurge", "BldPitch1", "RotSpeed", "T[1]"] {
        let v = channel(&sink, name);
        assert!(v.iter().all(|x| x.is_finite()), "{name}");
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            });
        println!("  {name:10} {lo:12.4} .. {hi:12.4}");
    }
    // Above rated the controller keeps the rotor near 12.1 rpm.
    let rpm = mean_between(&sink.time, &channel(&sink, "RotSpeed"), 100.0, 300.0);
    assert!((rpm - 12.1).abs() < 0.5, "{rpm}");
}
