//! `fwt-sim campbell CASE --speeds 4,6,...,24 --out DIR`: the Campbell diagram of a turning
//! turbine. For each steady wind speed the case is integrated to `--time`, linearised at
//! `--mbc` azimuths over one revolution and averaged in multi-blade coordinates
//! (`fwt_sim::mbc`); the structural modes (those dominated by coordinates) below `--max-freq`
//! are written to `DIR/<stem>_campbell.csv` and plotted with the 1P/3P/6P lines in
//! `DIR/<stem>_campbell.png`. The controller is discrete, so it is frozen in the linear model:
//! the modes are the open-loop ones at the operating point.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use fwt_sim::case::Case;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML) with a turning rotor and a `[wind]` section whose `speed` is swept.
    pub case: PathBuf,
    /// Wind speeds (m/s), comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "4,6,8,10,12,14,16,18,20,22,24"
    )]
    pub speeds: Vec<f64>,
    /// Integrate each case to this time (s) before linearising.
    #[arg(long, default_value_t = 100.0)]
    pub time: f64,
    /// Azimuth samples over one revolution (MBC3 average).
    #[arg(long, default_value_t = 8)]
    pub mbc: usize,
    /// Modes above this natural frequency (Hz) are left out.
    #[arg(long, default_value_t = 4.0)]
    pub max_freq: f64,
    /// Initial rotor speed from a tip-speed ratio: `TSR,RADIUS_M,MIN_RPM,MAX_RPM` (e.g.
    /// `7.55,63,6.9,12.1` for the NREL 5-MW) sets `rotor.initial_speed` to
    /// `clamp(TSR V / R)`, which shortens the start-up transient; default the case's.
    #[arg(long, value_delimiter = ',')]
    pub initial_speed_from_tsr: Vec<f64>,
    /// Override a case value for every speed (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Only plot: read these `<stem>_campbell.csv` files (e.g. of sweeps over different speed
    /// ranges) and write `DIR/<stem>_campbell.png` from all their points.
    #[arg(long, value_delimiter = ',')]
    pub plot_only: Vec<PathBuf>,
}

/// One point of the diagram.
struct Point {
    speed: f64,
    rotor_rpm: f64,
    label: String,
    freq_hz: f64,
    damping: f64,
}

/// The mode family by its dominant coordinate, for the legend.
fn family(label: &str) -> &'static str {
    if label.starts_with("Ptfm") {
        "platform"
    } else if label.starts_with("tower") || label.starts_with("TTDsp") {
        "tower"
    } else if label.contains("bladeCol") {
        "blade collective"
    } else if label.contains("bladeCos") || label.contains("bladeSin") {
        "blade cyclic"
    } else if label.contains("Azimuth") {
        "drivetrain"
    } else {
        "other"
    }
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    if !args.plot_only.is_empty() {
        let mut points = Vec::new();
        for f in &args.plot_only {
            points.extend(read_csv(f)?);
        }
        // The case only names the plot (as `Case::stem`: its file stem); it is not built.
        let stem = args
            .case
            .file_stem()
            .map_or_else(|| "case".into(), |s| s.to_string_lossy().into_owned());
        std::fs::create_dir_all(&args.out)
            .with_context(|| format!("creating {}", args.out.display()))?;
        let png = args.out.join(format!("{stem}_campbell.png"));
        plot(&png, &points, args.max_freq, &caption(args))?;
        println!("wrote {}", png.display());
        return Ok(());
    }
    if args.speeds.is_empty() || args.speeds.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        anyhow::bail!(
            "--speeds: positive wind speeds needed, got {:?}",
            args.speeds
        );
    }
    if !(args.initial_speed_from_tsr.is_empty() || args.initial_speed_from_tsr.len() == 4) {
        anyhow::bail!("--initial-speed-from-tsr: expected TSR,RADIUS_M,MIN_RPM,MAX_RPM");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut points = Vec::new();
    let mut stem = String::from("case");
    let mut err = std::io::stderr().lock();
    let mut csv_path: Option<PathBuf> = None;
    for &v in &args.speeds {
        let mut overrides = args.overrides.clone();
        overrides.push(format!("wind.speed={v}"));
        if let [tsr, radius, lo, hi] = args.initial_speed_from_tsr[..] {
            let rpm = (tsr * v / radius * 60.0 / std::f64::consts::TAU).clamp(lo, hi);
            overrides.push(format!("rotor.initial_speed={rpm:.4} rpm"));
        }
        let case = Case::load(&args.case, &overrides)?;
        stem = case.stem.clone();
        let started = std::time::Instant::now();
        let mbc = fwt_sim::mbc::linearize_case_mbc(&case, args.time, args.mbc)
            .with_context(|| format!("linearising {} at {v} m/s", args.case.display()))?;
        let modes = mbc.model.modes()?;
        let rpm = mbc.rotor_speed.abs() * 60.0 / std::f64::consts::TAU;
        let _ = writeln!(
            err,
            "{v:5.1} m/s: rotor {rpm:.3} rpm, azimuth spread {:.2e}, {} modes ({:.1} s)",
            mbc.spread,
            modes.len(),
            started.elapsed().as_secs_f64()
        );
        for m in modes.iter().filter(|m| {
            m.kind == fwt_sim::linearize::ModeKind::Oscillatory
                && m.state_share <= 0.5
                && m.natural_freq_hz <= args.max_freq
        }) {
            points.push(Point {
                speed: v,
                rotor_rpm: rpm,
                label: m.label.clone(),
                freq_hz: m.natural_freq_hz,
                damping: m.damping_ratio,
            });
        }
        // Rewritten after every speed, so an interrupted sweep keeps what it has.
        let csv = args.out.join(format!("{stem}_campbell.csv"));
        write_csv(&csv, &points)?;
        csv_path = Some(csv);
    }
    let csv = csv_path.expect("at least one speed");
    let png = args.out.join(format!("{stem}_campbell.png"));
    plot(&png, &points, args.max_freq, &caption(args))?;
    println!("wrote {}\nwrote {}", csv.display(), png.display());
    Ok(())
}

fn write_csv(csv: &std::path::Path, points: &[Point]) -> anyhow::Result<()> {
    let mut text = String::from(
        "wind_speed_mps,rotor_speed_rpm,mode_label,family,natural_freq_Hz,damping_ratio\n",
    );
    for p in points {
        text.push_str(&format!(
            "{},{:.6},{},{},{:.6},{:.6}\n",
            p.speed,
            p.rotor_rpm,
            p.label,
            family(&p.label),
            p.freq_hz,
            p.damping
        ));
    }
    std::fs::write(csv, text).with_context(|| format!("writing {}", csv.display()))
}

/// Reads the points of a `<stem>_campbell.csv` (for `--plot-only`).
fn read_csv(csv: &std::path::Path) -> anyhow::Result<Vec<Point>> {
    let text =
        std::fs::read_to_string(csv).with_context(|| format!("reading {}", csv.display()))?;
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || {
            anyhow::anyhow!(
                "{}:{}: expected 6 comma-separated fields",
                csv.display(),
                i + 1
            )
        };
        if f.len() != 6 {
            return Err(bad());
        }
        let num = |s: &str| s.parse::<f64>().map_err(|_| bad());
        points.push(Point {
            speed: num(f[0])?,
            rotor_rpm: num(f[1])?,
            label: f[2].to_string(),
            freq_hz: num(f[4])?,
            damping: num(f[5])?,
        });
    }
    Ok(points)
}

/// The diagram's title: whether the controller is in the loop (`continuous_pi`, docs/linearisation.md
/// "The closed loop") or frozen (a sampled controller); a case that does not load (a `--plot-only`
/// of CSVs alone) says neither.
fn caption(args: &Args) -> String {
    let control = fwt_sim::case::Case::load(&args.case, &args.overrides)
        .ok()
        .map(|case| case.file.control.map(|c| c.controller));
    let what = match control {
        Some(Some(fwt_control::ControllerKind::ContinuousPi)) => ", closed loop",
        Some(Some(_)) => ", controller frozen",
        Some(None) => ", no controller",
        None => "",
    };
    format!("Campbell diagram (MBC3{what})")
}

fn plot(
    path: &std::path::Path,
    points: &[Point],
    max_freq: f64,
    caption: &str,
) -> anyhow::Result<()> {
    use plotters::prelude::*;
    crate::cmd::modes::register_font();
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let vmax = points.iter().fold(0.0f64, |m, p| m.max(p.speed)) + 1.0;
    let vmin = points.iter().fold(f64::INFINITY, |m, p| m.min(p.speed)) - 1.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(vmin..vmax, 0.0..max_freq)?;
    chart
        .configure_mesh()
        .x_desc("wind speed (m/s)")
        .y_desc("natural frequency (Hz)")
        .label_style(("sans-serif", 15))
        .draw()?;
    // nP lines from the rotor speed at each wind speed.
    let mut speeds: Vec<(f64, f64)> = points.iter().map(|p| (p.speed, p.rotor_rpm)).collect();
    speeds.sort_by(|a, b| a.0.total_cmp(&b.0));
    speeds.dedup_by(|a, b| a.0 == b.0);
    for (n, colour) in [
        (1.0, BLACK),
        (3.0, RGBColor(90, 90, 90)),
        (6.0, RGBColor(160, 160, 160)),
    ] {
        chart
            .draw_series(LineSeries::new(
                speeds.iter().map(|&(v, rpm)| (v, n * rpm / 60.0)),
                colour.stroke_width(1),
            ))?
            .label(format!("{n}P"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], colour));
    }
    let families = [
        ("platform", RGBColor(40, 90, 180)),
        ("tower", RGBColor(30, 150, 60)),
        ("blade collective", RGBColor(200, 60, 50)),
        ("blade cyclic", RGBColor(230, 140, 30)),
        ("drivetrain", RGBColor(140, 60, 170)),
        ("other", RGBColor(120, 120, 120)),
    ];
    for (name, colour) in families {
        let pts: Vec<(f64, f64)> = points
            .iter()
            // A `--plot-only` with a lower `--max-freq` than the sweep's: the points above it
            // are left out, not drawn on the frame's edge.
            .filter(|p| family(&p.label) == name && p.freq_hz <= max_freq)
            .map(|p| (p.speed, p.freq_hz))
            .collect();
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(
                pts.iter()
                    .map(|&(x, y)| Circle::new((x, y), 4, colour.filled())),
            )?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 9, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    root.present()?;
    Ok(())
}
