//! Figures of `docs/control.md`: `docs/control_equivalence.png` (native ROSCO against the ROSCO
//! library over the shipped region sweep) and `docs/control_closed_loop.png` (1-DoF drivetrain
//! from 6 rpm at 14 m/s with either controller). The library part is drawn when the library is
//! installed (`pip install --no-deps rosco` or `FWT_DISCON_LIB`).
//!
//! `cargo run --release -p fwt-control --example control_figures`
use fwt_control::drivetrain::{ClosedLoopSample, Drivetrain};
use fwt_control::replay::{read_sequence, replay};
use fwt_control::{
    Controller, ControllerInputs, DisconConfig, DisconLibrary, Rosco, RoscoParameters,
    RotorPerformance,
};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

type Res<T> = Result<T, Box<dyn std::error::Error>>;
/// A named, coloured (t, y) series.
type Series<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

fn register_font(root: &Path) -> bool {
    for p in [
        root.join("xtask/assets/DejaVuSans.ttf"),
        PathBuf::from("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"),
    ] {
        if let Ok(bytes) = std::fs::read(&p) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return true;
            }
        }
    }
    false
}

fn library(discon: &Path, out: &Path, dt: f64) -> Option<DisconLibrary> {
    let lib = fwt_control::find_rosco_library()
        .map_err(|e| eprintln!("library part skipped: {e}"))
        .ok()?;
    DisconLibrary::load(DisconConfig {
        library: lib,
        procedure: "DISCON".into(),
        input_file: discon.into(),
        output_root: out.into(),
        dt,
        pitch_limits: (0.0, 1.57),
    })
    .ok()
}

/// One panel: several named series of (t, y).
fn panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    title: &str,
    y_label: &str,
    series: &[Series],
) -> Res<()> {
    let (mut lo, mut hi, mut t1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for (_, _, s) in series {
        for &(t, y) in s {
            lo = lo.min(y);
            hi = hi.max(y);
            t1 = t1.max(t);
        }
    }
    let pad = ((hi - lo) * 0.08).max(1e-12);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .draw()?;
    // the first series wide underneath, the next ones narrow on top, so coinciding curves show
    for (k, (name, color, s)) in series.iter().enumerate() {
        let c = *color;
        let w = if k == 0 && series.len() > 1 { 5 } else { 2 };
        chart
            .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(w)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(w)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

fn scatter(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    title: &str,
    series: &[Series],
) -> Res<()> {
    let t1 = series
        .iter()
        .flat_map(|s| s.2.iter().map(|p| p.0))
        .fold(0.0, f64::max);
    let m = series
        .iter()
        .flat_map(|s| s.2.iter().map(|p| p.1.abs()))
        .fold(0.0, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, -m..m)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("difference")
        .label_style(("sans-serif", 13))
        .draw()?;
    for (name, color, s) in series {
        let c = *color;
        chart
            .draw_series(s.iter().map(|&p| Circle::new(p, 1, c.filled())))?
            .label(*name)
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

fn main() -> Res<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    if !register_font(&root) {
        eprintln!("no font found: labels will be missing");
    }
    let cases = root.join("cases/nrel5mw");
    let deck = fwt_core::testdata::reference_dir()
        .ok_or("the figures need the reference deck in ../shared")?
        .join("openfast/deck");
    let discon = deck.join("DISCON_FlOn.IN");
    let tmp = std::env::temp_dir().join("fwt_control_figures");
    std::fs::create_dir_all(&tmp)?;

    // --- equivalence over the sweep
    let seq = read_sequence(&cases.join("control_replay_sequence.csv"))?;
    let dt = seq[1].time - seq[0].time;
    let mut native = Rosco::from_file(&discon, f64::from(dt as f32))?;
    let (_, a) = replay(
        &mut native,
        &seq.iter()
            .map(ControllerInputs::rounded_to_f32)
            .collect::<Vec<_>>(),
    )?;
    let b = match library(&discon, &tmp.join("sweep"), dt) {
        Some(mut l) => Some(replay(&mut l as &mut dyn Controller, &seq)?.1),
        None => None,
    };
    let pts = |s: &[fwt_control::replay::ReplaySample],
               f: &dyn Fn(&fwt_control::ControllerCommands) -> f64| {
        s.iter()
            .map(|x| (x.time, f(&x.commands)))
            .collect::<Vec<_>>()
    };
    let png = root.join("docs/control_equivalence.png");
    let area = BitMapBackend::new(&png, (1100, 1100)).into_drawing_area();
    area.fill(&WHITE)?;
    let rows = area.split_evenly((4, 1));
    panel(
        &rows[0],
        "Replay input: hub wind speed and generator speed / 10",
        "m/s, rad/s",
        &[
            (
                "hub wind",
                BLUE,
                seq.iter().map(|u| (u.time, u.hub_wind_speed)).collect(),
            ),
            (
                "generator speed / 10",
                BLACK,
                seq.iter()
                    .map(|u| (u.time, u.generator_speed / 10.0))
                    .collect(),
            ),
        ],
    )?;
    let tq = |c: &fwt_control::ControllerCommands| c.generator_torque / 1e3;
    let bp = |c: &fwt_control::ControllerCommands| c.blade_pitch[0].to_degrees();
    let mut s1 = vec![("native ROSCO", RED, pts(&a, &tq))];
    let mut s2 = vec![("native ROSCO", RED, pts(&a, &bp))];
    if let Some(b) = &b {
        s1.push(("ROSCO library", BLUE, pts(b, &tq)));
        s2.push(("ROSCO library", BLUE, pts(b, &bp)));
    }
    panel(&rows[1], "Generator torque command", "GenTq [kN m]", &s1)?;
    panel(&rows[2], "Blade pitch command", "BldPitch1 [deg]", &s2)?;
    if let Some(b) = &b {
        let d_tq: Vec<(f64, f64)> = a
            .iter()
            .zip(b)
            .map(|(x, y)| {
                (
                    x.time,
                    x.commands.generator_torque - y.commands.generator_torque,
                )
            })
            .collect();
        let d_bp: Vec<(f64, f64)> = a
            .iter()
            .zip(b)
            .map(|(x, y)| {
                (
                    x.time,
                    (x.commands.blade_pitch[0] - y.commands.blade_pitch[0]) * 1e5,
                )
            })
            .collect();
        scatter(
            &rows[3],
            "Native minus library (the library returns single precision)",
            &[
                ("GenTq [N m]", RED, d_tq),
                ("BldPitch1 [1e-5 rad]", BLUE, d_bp),
            ],
        )?;
    }
    area.present()?;
    println!("wrote {}", png.display());

    // --- closed loop from 6 rpm at 14 m/s
    let discon_off = deck.join("DISCON.IN");
    let (p, _) = RoscoParameters::read(&discon_off)?;
    let perf = RotorPerformance::read(
        &p.performance_file(&discon_off),
        p.PerfTableSize[0],
        p.PerfTableSize[1],
    )?;
    let plant = Drivetrain::from_rosco(&p, perf);
    let omega0 = 6.0 * std::f64::consts::PI / 30.0;
    let run = |c: &mut dyn Controller| -> Res<Vec<ClosedLoopSample>> {
        Ok(plant.run(c, omega0, 0.0, 120.0, 2, &|_| 14.0, &|_, _| {})?)
    };
    let ln = run(&mut Rosco::from_file(&discon_off, 0.0125)?)?;
    let ll = match library(&discon_off, &tmp.join("closed"), 0.0125) {
        Some(mut l) => Some(run(&mut l)?),
        None => None,
    };
    let png = root.join("docs/control_closed_loop.png");
    let area = BitMapBackend::new(&png, (1100, 800)).into_drawing_area();
    area.fill(&WHITE)?;
    let rows = area.split_evenly((3, 1));
    let rpm = |s: &ClosedLoopSample| s.inputs.rotor_speed * 30.0 / std::f64::consts::PI;
    let mw = |s: &ClosedLoopSample| s.inputs.electrical_power / 1e6;
    let deg = |s: &ClosedLoopSample| s.commands.blade_pitch[0].to_degrees();
    for (row, (title, label, f)) in rows.iter().zip([
        (
            "Rotor speed, 1-DoF drivetrain + Cp table, 14 m/s",
            "RotSpeed [rpm]",
            &rpm as &dyn Fn(&ClosedLoopSample) -> f64,
        ),
        ("Electrical power", "GenPwr [MW]", &mw),
        ("Blade pitch", "BldPitch1 [deg]", &deg),
    ]) {
        let mut s = vec![(
            "native ROSCO",
            RED,
            ln.iter().map(|x| (x.inputs.time, f(x))).collect::<Vec<_>>(),
        )];
        if let Some(ll) = &ll {
            s.push((
                "ROSCO library",
                BLUE,
                ll.iter().map(|x| (x.inputs.time, f(x))).collect(),
            ));
        }
        panel(row, title, label, &s)?;
    }
    area.present()?;
    println!("wrote {}", png.display());
    std::fs::remove_dir_all(&tmp).ok();
    Ok(())
}
