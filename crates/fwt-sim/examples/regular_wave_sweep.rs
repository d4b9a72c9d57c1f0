//! Pseudo frequency response of the floating ITI barge in regular waves (thesis Fig. 4.47):
//! `cases/nrel5mw_itibarge/hs5_linear.toml` (free platform, catenary mooring, drag member) with
//! its sea replaced by one regular wave of height H = 4 m and period T, and `[hydro] nonlinear`
//! set per variant ("linear" = none; a "+v" suffix adds the velocity-squared added-mass terms).
//! Each run lasts `duration` s; the settled amplitude is (max − min)/2 of PtfmPitch and
//! PtfmHeave over the last `window` s. Prints one Markdown row per period and draws
//! `docs/hydro_nl/sweep_{pitch,heave}.png` (amplitude over period, colours in docs/hydro.md).
//!
//! `--thesis`: the thesis' 34 frequencies `omega_k = 0.03 + k 0.97/33` rad/s (k = 0..33, T =
//! 209.44..6.28 s), each run `max(400, 200 + 8 T)` s (`--wind`: `max(500, 300 + 8 T)` s, the
//! extra 100 s for the rotor start-up from 6 rpm) from the case's initial conditions; amplitude
//! (max − min)/2 of PtfmPitch, PtfmHeave, PtfmSurge over the last `w` (a whole number of periods,
//! at least 3 and at least 30 s), also their first harmonic, and the settling check: the
//! relative change against the amplitude over the `w` before. A run whose
//! gated channels (`--gate`, default pitch,heave,surge; with `--wind` pitch,heave) change by
//! more than 2 % is continued in steps of `max(200 s, 5 T)` up to `--max-factor` (2) times its
//! duration. A run whose Newton iteration fails is repeated once at half the step. Every run is
//! appended to `docs/hydro_nl/sweep34_runs.csv` (`--wind`: `windwave34_runs.csv`); the tables
//! `sweep34_table.md` / `windwave34_table.md` and the figures `sweep34_{pitch,heave,surge}.png` /
//! `windwave34_{pitch,heave}.png` (over frequency in Hz; wind-wave solid, wave-only dashed) are
//! rebuilt from all runs of that file (the latest per variant and period). `--wind`: base case
//! `controller_14mps_floff.toml` (rigid turbine, aero, native ROSCO with floating feedback off)
//! with `wind.speed = 11.4` and the linear mooring damping of `hs5_linear.toml` added (the
//! thesis' Cmoor, which the controller case lacks); `--case-mooring` leaves the case's mooring
//! as it is (files `windwave34_nocmoor_*`). `--extra` periods are rows `x` of the table.
//!
//! Usage: regular_wave_sweep [duration] [window] [variant ...]
//!        regular_wave_sweep --from-table docs/hydro_nl/sweep_table.md   (redraw only; also
//!            sweep34_table.md, windwave34_table.md, which reads sweep34_table.md beside it)
//!        regular_wave_sweep --thesis [--wind] [--variants a,b,..] [--periods 0-33|3,5,8-12|none]
//!            [--extra T1,T2,.. (s)] [--gate pitch,heave,surge] [--max-factor 2] [--force]
//!            [--no-write] (print only: probes) [--set key=value]... (more case overrides)
//!            [--case-mooring] [--ds-fallback] (--wind: after failures at dt and dt/2, once more
//!            without dynamic stall)
use fwt_sim::case::Case;
use fwt_sim::runner::{MemorySink, run_with_sink};
use plotters::prelude::RGBColor;

mod common;
use std::path::{Path, PathBuf};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--thesis") {
        thesis::run(&args[2..]);
        return;
    }
    if args.get(1).map(String::as_str) == Some("--from-table") {
        let text = std::fs::read_to_string(&args[2]).unwrap();
        if text
            .lines()
            .next()
            .is_some_and(|h| !h.contains("T (s)") || h.contains("pitch / heave / surge"))
        {
            thesis::redraw(Path::new(&args[2]));
            return;
        }
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        let variants: Vec<String> = header
            .split('|')
            .map(str::trim)
            .filter(|c| !c.is_empty() && *c != "T (s)")
            .map(|c| c.trim_end_matches(" pitch / heave").to_string())
            .collect();
        let mut table: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); variants.len()];
        for l in lines {
            let cells: Vec<&str> = l
                .split('|')
                .map(str::trim)
                .filter(|c| !c.is_empty())
                .collect();
            let Some(Ok(t)) = cells.first().map(|c| c.parse::<f64>()) else {
                continue;
            };
            for (k, c) in cells[1..].iter().enumerate() {
                let mut it = c.split(['/', '(']).map(str::trim);
                let p: f64 = it.next().unwrap().parse().unwrap();
                let h: f64 = it.next().unwrap().parse().unwrap();
                table[k].push((t, p, h));
            }
        }
        draw(&variants, &table);
        return;
    }
    let duration: f64 = args.get(1).map_or(300.0, |a| a.parse().unwrap());
    let window: f64 = args.get(2).map_or(100.0, |a| a.parse().unwrap());
    let variants: Vec<String> = if args.len() > 3 {
        args[3..].to_vec()
    } else {
        [
            "linear",
            "nonlinear_conv",
            "lpv_tracked",
            "lpv_balanced",
            "partly_nonlinear",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let periods = [
        8.0, 9.0, 10.0, 10.5, 11.0, 11.5, 12.0, 12.5, 13.0, 14.0, 16.0, 20.0,
    ];
    let case_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw_itibarge/hs5_linear.toml");
    let tmp = std::env::temp_dir().join(format!("fwt-regular-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut table: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); variants.len()];
    println!(
        "| T (s) | {} |",
        variants
            .iter()
            .map(|v| format!("{v} pitch / heave"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    println!("|---|{}", "---|".repeat(variants.len()));
    for &t in &periods {
        let csv = regular_wave_file(&tmp, t);
        let mut row = format!("| {t} |");
        for (k, v) in variants.iter().enumerate() {
            let mut o = vec![
                format!("waves.components={:?}", csv.display().to_string()),
                format!("simulation.duration={duration}"),
            ];
            let (name, vel) = match v.strip_suffix("+v") {
                Some(n) => (n, true),
                None => (v.as_str(), false),
            };
            if name != "linear" {
                o.push(format!("hydro.nonlinear={name}"));
            }
            if vel {
                o.push("hydro.nonlinear_velocity_terms=true".into());
            }
            let case = Case::load(&case_path, &o).unwrap();
            let mut sink = MemorySink::default();
            let wall = std::time::Instant::now();
            run_with_sink(&case, &mut sink, false).unwrap();
            let wall = wall.elapsed().as_secs_f64();
            let amp = |ch: &str| {
                let x = sink.channel(ch).unwrap();
                let v: Vec<f64> = sink
                    .time
                    .iter()
                    .zip(&x)
                    .filter(|(tt, _)| **tt >= duration - window)
                    .map(|(_, v)| *v)
                    .collect();
                0.5 * (v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().copied().fold(f64::INFINITY, f64::min))
            };
            let (p, h) = (amp("PtfmPitch"), amp("PtfmHeave"));
            table[k].push((t, p, h));
            row += &format!(" {p:.3} / {h:.3} ({wall:.1} s) |");
        }
        println!("{row}");
    }
    draw(&variants, &table);
}

/// A wave-components file of one regular wave of height H = 4 m and period `t` (s) in `dir`:
/// one component of amplitude H/2 = 2 m, A = (2/N) ReDFT with N = 2.
fn regular_wave_file(dir: &Path, t: f64) -> PathBuf {
    let omega = 2.0 * std::f64::consts::PI / t;
    let csv = dir.join(format!("regular_{t}.csv"));
    std::fs::write(
        &csv,
        format!("# regular wave H = 4 m, T = {t} s; N = 2\nindex,omega_rad_s,direction_deg,ReDFT_m,ImDFT_m\n1,{omega},0.0,2.0,0.0\n"),
    )
    .unwrap();
    csv
}

/// Colour of a variant in the figures (docs/hydro.md).
fn colour(variant: &str) -> RGBColor {
    match variant.trim_end_matches("+v") {
        "linear" => RGBColor(0, 0, 0),
        "nonlinear_conv" => RGBColor(0, 150, 0),
        "lpv_balanced" => RGBColor(230, 120, 0),
        "lpv_tracked" => RGBColor(0, 90, 220),
        "partly_nonlinear" => RGBColor(150, 0, 150),
        _ => RGBColor(220, 0, 0),
    }
}

fn draw(variants: &[String], table: &[Vec<(f64, f64, f64)>]) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/hydro_nl");
    std::fs::create_dir_all(&root).unwrap();
    for (name, idx, ymax, unit) in [("pitch", 1usize, 20.0, "deg"), ("heave", 2, 2.5, "m")] {
        let path = root.join(format!("sweep_{name}.png"));
        let lines: Vec<common::Line> = table
            .iter()
            .enumerate()
            .map(|(k, rows)| common::Line {
                label: &variants[k],
                points: rows
                    .iter()
                    .map(|r| (r.0, if idx == 1 { r.1 } else { r.2 }))
                    .collect(),
                colour: colour(&variants[k]),
                markers: true,
                dashed: false,
            })
            .collect();
        common::chart(
            &path,
            (1000, 550),
            &format!("Regular waves H = 4 m: settled {name} amplitude"),
            "Wave period (s)",
            &format!("{name} amplitude ({unit})"),
            (6.0, 22.0),
            (0.0, ymax),
            &lines,
        );
        println!("wrote {}", path.display());
    }
}

/// `--thesis`: the 34-frequency sweep of thesis Fig. 4.47 (wave only) and Fig. 4.49 (`--wind`).
mod thesis {
    use super::{Case, colour};
    use plotters::prelude::RGBColor;
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};

    const VARIANTS: [&str; 5] = [
        "linear",
        "nonlinear_conv",
        "lpv_tracked",
        "lpv_balanced",
        "partly_nonlinear",
    ];
    /// Channels kept per output row.
    const CHANNELS: [&str; 6] = [
        "PtfmPitch",
        "PtfmHeave",
        "PtfmSurge",
        "NlOutOfGrid",
        "RotSpeed",
        "BldPitch1",
    ];
    const CSV_HEADER: &str = "variant,k,period_s,freq_hz,duration_s,dt_s,pitch_deg,heave_m,surge_m,pitch_prev,heave_prev,surge_prev,pitch_mean,heave_mean,surge_mean,out_of_grid,rot_mean_rpm,rot_amp_rpm,bldpitch_amp_deg,wall_s,extensions,pitch_h1,heave_h1,surge_h1,note";

    /// The thesis' frequencies: `linspace(0.03, 1.0, 34)` rad/s.
    pub fn omega(k: usize) -> f64 {
        0.03 + k as f64 * 0.97 / 33.0
    }

    /// One run of the sweep.
    #[derive(Clone, Debug)]
    pub struct Rec {
        pub variant: String,
        /// Index of the thesis frequency, or -1 for an extra period.
        pub k: i64,
        pub period: f64,
        pub duration: f64,
        pub dt: f64,
        /// (max − min)/2 of pitch (deg), heave (m), surge (m) over the last window.
        pub amp: [f64; 3],
        /// The same over the window before.
        pub prev: [f64; 3],
        pub mean: [f64; 3],
        /// Fraction of the last window beyond the radiation grid (NaN: linear).
        pub oog: f64,
        pub rot_mean: f64,
        pub rot_amp: f64,
        pub bld_amp: f64,
        pub wall: f64,
        pub extensions: u32,
        /// First-harmonic amplitude at the wave frequency over the last window.
        pub h1: [f64; 3],
        pub note: String,
    }

    impl Rec {
        pub fn change(&self, i: usize) -> f64 {
            rel_change(self.amp[i], self.prev[i])
        }
        fn csv(&self) -> String {
            let f = |x: f64| format!("{x}");
            format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.2},{},{},{},{},{}",
                self.variant,
                self.k,
                f(self.period),
                f(1.0 / self.period),
                f(self.duration),
                f(self.dt),
                f(self.amp[0]),
                f(self.amp[1]),
                f(self.amp[2]),
                f(self.prev[0]),
                f(self.prev[1]),
                f(self.prev[2]),
                f(self.mean[0]),
                f(self.mean[1]),
                f(self.mean[2]),
                f(self.oog),
                f(self.rot_mean),
                f(self.rot_amp),
                f(self.bld_amp),
                self.wall,
                self.extensions,
                f(self.h1[0]),
                f(self.h1[1]),
                f(self.h1[2]),
                self.note.replace(',', ";"),
            )
        }
        fn parse(line: &str) -> Option<Rec> {
            let c: Vec<&str> = line.split(',').collect();
            if c.len() < 25 || c[0] == "variant" {
                return None;
            }
            let n = |i: usize| c[i].trim().parse::<f64>().unwrap_or(f64::NAN);
            Some(Rec {
                variant: c[0].to_string(),
                k: c[1].parse().ok()?,
                period: n(2),
                duration: n(4),
                dt: n(5),
                amp: [n(6), n(7), n(8)],
                prev: [n(9), n(10), n(11)],
                mean: [n(12), n(13), n(14)],
                oog: n(15),
                rot_mean: n(16),
                rot_amp: n(17),
                bld_amp: n(18),
                wall: n(19),
                extensions: c[20].parse().unwrap_or(0),
                h1: [n(21), n(22), n(23)],
                note: c[24..].join(";"),
            })
        }
    }

    fn rel_change(a: f64, p: f64) -> f64 {
        if a.abs() < 1e-12 {
            0.0
        } else {
            (a - p).abs() / a.abs()
        }
    }

    fn docs_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/hydro_nl")
    }

    fn stem(wind: bool, case_mooring: bool) -> &'static str {
        match (wind, case_mooring) {
            (false, _) => "sweep34",
            (true, false) => "windwave34",
            (true, true) => "windwave34_nocmoor",
        }
    }

    /// `mooring.damping` of `hs5_linear.toml` (the thesis' Cmoor) as a `--set` override.
    fn hs5_mooring_damping() -> String {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/nrel5mw_itibarge/hs5_linear.toml");
        let v: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let rows = v["mooring"]["damping"].as_array().unwrap();
        let rows: Vec<String> = rows
            .iter()
            .map(|r| {
                let r: Vec<String> = r
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| format!("{:?}", x.as_float().unwrap()))
                    .collect();
                format!("[{}]", r.join(","))
            })
            .collect();
        format!("mooring.damping=[{}]", rows.join(","))
    }

    /// Base duration of a run of period `t`.
    pub fn base_duration(t: f64, wind: bool) -> f64 {
        if wind {
            (300.0 + 8.0 * t).max(500.0)
        } else {
            (200.0 + 8.0 * t).max(400.0)
        }
    }

    fn parse_list(s: &str) -> Vec<usize> {
        if s == "none" {
            return Vec::new();
        }
        let mut v = Vec::new();
        for part in s.split(',') {
            match part.split_once('-') {
                Some((a, b)) => v.extend(a.parse::<usize>().unwrap()..=b.parse::<usize>().unwrap()),
                None => v.push(part.parse().unwrap()),
            }
        }
        v
    }

    pub fn run(args: &[String]) {
        let mut wind = false;
        let mut variants: Vec<String> = VARIANTS.iter().map(|s| s.to_string()).collect();
        let mut ks: Vec<usize> = (0..34).collect();
        let mut extra: Vec<f64> = Vec::new();
        let mut gate: Option<Vec<usize>> = None;
        let mut max_factor = 2.0;
        let mut force = false;
        let mut write = true;
        let mut ds_fallback = false;
        let mut sets: Vec<String> = Vec::new();
        let mut case_mooring = false;
        let mut it = args.iter();
        while let Some(a) = it.next() {
            match a.as_str() {
                "--wind" => wind = true,
                "--force" => force = true,
                "--no-write" => write = false,
                "--ds-fallback" => ds_fallback = true,
                "--set" => sets.push(it.next().unwrap().clone()),
                "--case-mooring" => case_mooring = true,
                "--variants" => {
                    variants = it.next().unwrap().split(',').map(str::to_string).collect()
                }
                "--periods" => ks = parse_list(it.next().unwrap()),
                "--extra" => {
                    extra = it
                        .next()
                        .unwrap()
                        .split(',')
                        .map(|x| x.parse().unwrap())
                        .collect()
                }
                "--gate" => {
                    gate = Some(
                        it.next()
                            .unwrap()
                            .split(',')
                            .map(|g| match g {
                                "pitch" => 0,
                                "heave" => 1,
                                "surge" => 2,
                                _ => panic!("--gate: pitch, heave, surge"),
                            })
                            .collect(),
                    )
                }
                "--max-factor" => max_factor = it.next().unwrap().parse().unwrap(),
                other => panic!("unknown option {other}"),
            }
        }
        let gate = gate.unwrap_or(if wind { vec![0, 1] } else { vec![0, 1, 2] });
        let case_path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(if wind {
            "../../cases/nrel5mw_itibarge/controller_14mps_floff.toml"
        } else {
            "../../cases/nrel5mw_itibarge/hs5_linear.toml"
        });
        let runs_path = docs_dir().join(format!("{}_runs.csv", stem(wind, case_mooring)));
        if wind && !case_mooring {
            sets.insert(0, hs5_mooring_damping());
        }
        let mut recs = if write {
            read_runs(&runs_path)
        } else {
            Vec::new()
        };
        let tmp = std::env::temp_dir().join(format!("fwt-regular-sweep-{}", std::process::id()));
        std::fs::create_dir_all(&tmp).unwrap();
        let mut jobs: Vec<(i64, f64)> = ks
            .iter()
            .map(|&k| (k as i64, 2.0 * std::f64::consts::PI / omega(k)))
            .collect();
        jobs.extend(extra.iter().map(|&t| (-1, t)));
        let total = std::time::Instant::now();
        for (k, t) in jobs {
            for v in &variants {
                if !force
                    && recs.iter().any(|r| {
                        r.variant == *v && same_period(r.period, t) && r.amp[0].is_finite()
                    })
                {
                    continue;
                }
                let r = simulate(
                    &case_path,
                    &tmp,
                    v,
                    k,
                    t,
                    wind,
                    &gate,
                    max_factor,
                    ds_fallback,
                    &sets,
                );
                println!(
                    "{:>16} k {:>2} T {:7.2} s: pitch {:7.3} deg heave {:6.3} m surge {:7.3} m | change {:5.2} / {:5.2} / {:5.2} % | {:6.0} s{} dt {} | rot {:5.2} ± {:5.2} rpm | grid {:5.1} % | wall {:6.1} s {}",
                    r.variant,
                    r.k,
                    r.period,
                    r.amp[0],
                    r.amp[1],
                    r.amp[2],
                    100.0 * r.change(0),
                    100.0 * r.change(1),
                    100.0 * r.change(2),
                    r.duration,
                    if r.extensions > 0 { "*" } else { " " },
                    r.dt,
                    r.rot_mean,
                    r.rot_amp,
                    100.0 * r.oog,
                    r.wall,
                    r.note
                );
                if write {
                    append_run(&runs_path, &r);
                    recs.push(r);
                }
            }
        }
        println!("total wall time {:.1} s", total.elapsed().as_secs_f64());
        if write {
            let md = docs_dir().join(format!("{}_table.md", stem(wind, case_mooring)));
            std::fs::write(&md, table_markdown(&recs, wind, case_mooring)).unwrap();
            println!("wrote {}", md.display());
            redraw(&md);
        }
    }

    fn same_period(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-6 * b
    }

    fn read_runs(path: &Path) -> Vec<Rec> {
        std::fs::read_to_string(path)
            .map(|s| s.lines().filter_map(Rec::parse).collect())
            .unwrap_or_default()
    }

    fn append_run(path: &Path, r: &Rec) {
        use std::io::Write;
        let new = !path.exists();
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .unwrap();
        if new {
            writeln!(f, "{CSV_HEADER}").unwrap();
        }
        writeln!(f, "{}", r.csv()).unwrap();
    }

    /// One run, repeated at half the step if its Newton iteration fails.
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        case_path: &Path,
        tmp: &Path,
        variant: &str,
        k: i64,
        t: f64,
        wind: bool,
        gate: &[usize],
        max_factor: f64,
        ds_fallback: bool,
        sets: &[String],
    ) -> Rec {
        let csv = super::regular_wave_file(tmp, t);
        let d0 = base_duration(t, wind);
        let cap = max_factor.max(1.0) * d0;
        let mut o = vec![
            format!("waves.components={:?}", csv.display().to_string()),
            format!("simulation.duration={cap}"),
        ];
        if wind {
            o.push("wind.speed=11.4".into());
        }
        let (name, vel) = match variant.strip_suffix("+v") {
            Some(n) => (n, true),
            None => (variant, false),
        };
        if name != "linear" {
            o.push(format!("hydro.nonlinear={name}"));
        }
        if vel {
            o.push("hydro.nonlinear_velocity_terms=true".into());
        }
        o.extend(sets.iter().cloned());
        let wall = std::time::Instant::now();
        let mut notes = Vec::new();
        let mut dt_override: Option<f64> = None;
        let mut ds_off = false;
        loop {
            let mut oo = o.clone();
            if let Some(dt) = dt_override {
                oo.push(format!("simulation.dt={dt}"));
            }
            match integrate(case_path, &oo, t, d0, cap, gate) {
                Ok(mut r) => {
                    r.variant = variant.to_string();
                    r.k = k;
                    r.wall = wall.elapsed().as_secs_f64();
                    if !r.note.is_empty() {
                        notes.push(r.note.clone());
                    }
                    r.note = notes.join("; ");
                    return r;
                }
                Err((dt, msg)) => {
                    let first_line = msg.lines().next().unwrap_or("").chars().take(160);
                    notes.push(format!(
                        "failed at dt = {dt} s: {}",
                        first_line.collect::<String>()
                    ));
                    eprintln!("{variant} T = {t}: {msg}");
                    if wind && ds_fallback && !ds_off && dt_override.is_some() {
                        // last resort: the Oye dynamic stall off, at the case's step
                        ds_off = true;
                        dt_override = None;
                        o.push("aero.model.dynamic_stall=false".into());
                        notes.push("repeated with aero.model.dynamic_stall = false".into());
                        continue;
                    }
                    if dt_override.is_some() || ds_off || dt < 0.01 {
                        return Rec {
                            variant: variant.to_string(),
                            k,
                            period: t,
                            duration: f64::NAN,
                            dt,
                            amp: [f64::NAN; 3],
                            prev: [f64::NAN; 3],
                            mean: [f64::NAN; 3],
                            oog: f64::NAN,
                            rot_mean: f64::NAN,
                            rot_amp: f64::NAN,
                            bld_amp: f64::NAN,
                            wall: wall.elapsed().as_secs_f64(),
                            extensions: 0,
                            h1: [f64::NAN; 3],
                            note: notes.join("; "),
                        };
                    }
                    dt_override = Some(dt / 2.0);
                }
            }
        }
    }

    /// Integrates to `d0`, then on in steps while the gated amplitudes change by more than 2 %
    /// between the last two windows, up to `cap`. Err: (dt, message).
    fn integrate(
        case_path: &Path,
        overrides: &[String],
        t: f64,
        d0: f64,
        cap: f64,
        gate: &[usize],
    ) -> Result<Rec, (f64, String)> {
        let case = Case::load(case_path, overrides).map_err(|e| (f64::NAN, e.to_string()))?;
        let dt = case.dt;
        let mut co = fwt_sim::runner::build(&case).map_err(|e| (dt, format!("{e:#}")))?;
        let idx: Vec<Option<usize>> = CHANNELS
            .iter()
            .map(|n| co.channels().iter().position(|c| c.name == *n))
            .collect();
        let mut values = vec![0.0; co.channels().len()];
        let mut time: Vec<f64> = Vec::new();
        let mut rows: Vec<[f64; 6]> = Vec::new();
        let mut record = |co: &mut fwt_coordinator::Coordinator,
                          time: &mut Vec<f64>,
                          rows: &mut Vec<[f64; 6]>| {
            co.write_channels(&mut values);
            time.push(co.time());
            rows.push(std::array::from_fn(|i| {
                idx[i].map_or(f64::NAN, |j| values[j])
            }));
        };
        co.initialize()
            .map_err(|e| (dt, format!("initialize: {e}")))?;
        record(&mut co, &mut time, &mut rows);
        let every = case.output_every.max(1);
        // an integer number of periods, at least 3 and at least 30 s
        let w = (30.0 / t).ceil().max(3.0) * t;
        let ext = (5.0 * t).max(200.0);
        let mut n: u64 = 0;
        let mut target = d0;
        let mut extensions = 0;
        let mut last: Option<Rec> = None;
        loop {
            let steps = (target / dt).round() as u64;
            while n < steps {
                if let Err(e) = co.step() {
                    let msg = format!("t = {:.4} s: {e}", co.time());
                    return match last {
                        // failed while lengthening: the result of the last check stands
                        Some(mut r) => {
                            eprintln!("{msg}");
                            r.note = format!(
                                "Newton failure at t = {:.1} s while lengthening: result at the last check",
                                co.time()
                            );
                            Ok(r)
                        }
                        None => Err((dt, msg)),
                    };
                }
                n += 1;
                if n.is_multiple_of(every) {
                    record(&mut co, &mut time, &mut rows);
                }
            }
            let end = co.time();
            let stat = |i: usize, a: f64, b: f64| {
                let v: Vec<f64> = time
                    .iter()
                    .zip(&rows)
                    .filter(|(tt, _)| **tt >= a - 1e-9 && **tt <= b + 1e-9)
                    .map(|(_, r)| r[i])
                    .collect();
                if v.is_empty() || v.iter().any(|x| x.is_nan()) {
                    return (f64::NAN, f64::NAN);
                }
                let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let min = v.iter().copied().fold(f64::INFINITY, f64::min);
                (0.5 * (max - min), v.iter().sum::<f64>() / v.len() as f64)
            };
            let amp: [f64; 3] = std::array::from_fn(|i| stat(i, end - w, end).0);
            let prev: [f64; 3] = std::array::from_fn(|i| stat(i, end - 2.0 * w, end - w).0);
            let worst = gate
                .iter()
                .map(|&g| rel_change(amp[g], prev[g]))
                .fold(0.0, f64::max);
            let (rot_amp, rot_mean) = stat(4, end - w, end);
            // first harmonic (2 / w) |∫ x exp(-i ω t) dt| over the last window
            let harmonic = |i: usize| {
                let om = 2.0 * std::f64::consts::PI / t;
                let (mut re, mut im, mut m) = (0.0, 0.0, 0usize);
                for (tt, r) in time.iter().zip(&rows) {
                    if *tt > end - w + 1e-9 && *tt <= end + 1e-9 {
                        re += r[i] * (om * tt).cos();
                        im -= r[i] * (om * tt).sin();
                        m += 1;
                    }
                }
                2.0 * (re * re + im * im).sqrt() / m.max(1) as f64
            };
            let rec = Rec {
                variant: String::new(),
                k: 0,
                period: t,
                duration: end,
                dt,
                amp,
                prev,
                mean: std::array::from_fn(|i| stat(i, end - w, end).1),
                oog: stat(3, end - w, end).1,
                rot_mean,
                rot_amp,
                bld_amp: stat(5, end - w, end).0,
                wall: 0.0,
                extensions,
                h1: std::array::from_fn(harmonic),
                note: String::new(),
            };
            if worst <= 0.02 || target >= cap - 1e-9 {
                return Ok(rec);
            }
            last = Some(rec);
            target = (target + ext).min(cap);
            extensions += 1;
        }
    }

    /// Variants, rows (frequency key -> (period, k)) and the latest run per cell.
    type Latest = (
        Vec<String>,
        BTreeMap<i64, (f64, i64)>,
        Vec<Vec<Option<Rec>>>,
    );

    /// The latest run per (variant, period), keyed by period.
    fn latest(recs: &[Rec]) -> Latest {
        let mut variants: Vec<String> = Vec::new();
        for v in VARIANTS {
            if recs.iter().any(|r| r.variant == v) {
                variants.push(v.to_string());
            }
        }
        for r in recs {
            if !variants.contains(&r.variant) {
                variants.push(r.variant.clone());
            }
        }
        // rows sorted by frequency (ascending), key: frequency in µHz
        let mut periods: BTreeMap<i64, (f64, i64)> = BTreeMap::new();
        for r in recs {
            periods
                .entry((1e6 / r.period).round() as i64)
                .or_insert((r.period, r.k));
        }
        let keys: Vec<i64> = periods.keys().copied().collect();
        let table = keys
            .iter()
            .map(|key| {
                variants
                    .iter()
                    .map(|v| {
                        recs.iter()
                            .rev()
                            .find(|r| r.variant == *v && (1e6 / r.period).round() as i64 == *key)
                            .cloned()
                    })
                    .collect()
            })
            .collect();
        (variants, periods, table)
    }

    fn table_markdown(recs: &[Rec], wind: bool, case_mooring: bool) -> String {
        let (variants, periods, table) = latest(recs);
        let mut s = String::new();
        if wind {
            let st = stem(true, case_mooring);
            s += "# Wind-wave sweep, 34 regular waves (thesis Fig. 4.49)\n\n";
            s += &format!(
                "Generated by `cargo run --release -p fwt-sim --example regular_wave_sweep -- --thesis --wind{}` \
                  (runs in `{st}_runs.csv`; redraw: `--from-table docs/hydro_nl/{st}_table.md`). ",
                if case_mooring { " --case-mooring" } else { "" }
            );
            s += if case_mooring {
                "Base case `cases/nrel5mw_itibarge/controller_14mps_floff.toml` as it is (rigid turbine, aero, \
                 native ROSCO, floating feedback off, catenary lines **without** the linear mooring damping of \
                 `hs5_linear.toml`)"
            } else {
                "Base case `cases/nrel5mw_itibarge/controller_14mps_floff.toml` (rigid turbine, aero, native \
                 ROSCO, floating feedback off, catenary lines) **plus the linear mooring damping of \
                 `hs5_linear.toml`** (the thesis' Cmoor, as in the wave-only sweep)"
            };
            s += " with `wind.speed = 11.4`, \
                  the sea replaced by one regular wave H = 4 m; run from the case's initial conditions \
                  (rotor 6 rpm) for max(500 s, 300 s + 8 T), amplitude (max − min)/2 over the last \
                  w = the last whole number of periods, at least 3 and at least 30 s. Differences to the wave-only set-up: docs/hydro.md.\n\n";
        } else {
            s += "# Regular-wave sweep, 34 periods (thesis Fig. 4.47)\n\n";
            s += "Generated by `cargo run --release -p fwt-sim --example regular_wave_sweep -- --thesis` \
                  (runs in `sweep34_runs.csv`; redraw: `--from-table docs/hydro_nl/sweep34_table.md`). \
                  `cases/nrel5mw_itibarge/hs5_linear.toml` with its sea replaced by one regular wave \
                  H = 4 m, from rest, for max(400 s, 200 s + 8 T); amplitude (max − min)/2 over the last \
                  w = the last whole number of periods, at least 3 and at least 30 s.\n\n";
        }
        s += "Amplitudes: PtfmPitch (deg) / PtfmHeave (m) / PtfmSurge (m) (wall time of the run).\n\n";
        s += &table_header(
            &["k", "T (s)", "f (Hz)"],
            variants
                .iter()
                .map(|v| format!("{v} pitch / heave / surge")),
        );
        let kname = |k: i64| {
            if k < 0 {
                "x".to_string()
            } else {
                k.to_string()
            }
        };
        for ((_, (t, k)), row) in periods.iter().zip(&table) {
            s += &format!("| {} | {:.2} | {:.5} |", kname(*k), t, 1.0 / t);
            for c in row {
                s += &match c {
                    Some(r) if r.amp[0].is_finite() => format!(
                        " {:.3} / {:.3} / {:.3} ({:.1} s) |",
                        r.amp[0], r.amp[1], r.amp[2], r.wall
                    ),
                    _ => " - |".to_string(),
                };
            }
            s += "\n";
        }
        s += "\nSettling: run length (s; `*` lengthened by the check), relative change of the pitch / heave / \
              surge amplitude against the window before (%), first-harmonic surge amplitude `s1` (m; differs from \
              (max − min)/2 where a slow surge oscillation is left), share of the last window beyond the radiation \
              grid (`NlOutOfGrid`)";
        if wind {
            s += ", rotor speed mean ± (max − min)/2 (rpm)";
        }
        s += "; `dt/2`: repeated at half the step after a Newton failure; `DS off`: repeated without the \
              dynamic stall after failures at both steps; `stopped`: a Newton failure while lengthening, \
              the result of the check before it.\n\n";
        s += &table_header(&["k", "T (s)"], variants.iter().map(|v| v.to_string()));
        for ((_, (t, k)), row) in periods.iter().zip(&table) {
            s += &format!("| {} | {:.2} |", kname(*k), t);
            for c in row {
                s += &match c {
                    Some(r) if r.amp[0].is_finite() => {
                        let mut c = format!(
                            " {:.0}{}: {:.1} / {:.1} / {:.1}",
                            r.duration,
                            if r.extensions > 0 { "*" } else { "" },
                            100.0 * r.change(0),
                            100.0 * r.change(1),
                            100.0 * r.change(2)
                        );
                        c += &format!(", s1 {:.3}", r.h1[2]);
                        if r.oog.is_finite() {
                            c += &format!(", grid {:.0} %", 100.0 * r.oog);
                        }
                        if wind && r.rot_mean.is_finite() {
                            c += &format!(", {:.1} ± {:.1}", r.rot_mean, r.rot_amp);
                        }
                        if r.dt < 0.0125 - 1e-9 {
                            c += ", dt/2";
                        }
                        if r.note.contains("dynamic_stall") {
                            c += ", DS off";
                        }
                        if r.note.contains("while lengthening") {
                            c += ", stopped";
                        }
                        c + " |"
                    }
                    Some(_) => " failed |".to_string(),
                    None => " - |".to_string(),
                };
            }
            s += "\n";
        }
        s += "\n";
        s += &summary(&variants, &periods, &table);
        let total: f64 = recs.iter().map(|r| r.wall).sum();
        s += &format!(
            "\nWall time of all runs in the run file (including repeated ones): {total:.0} s.\n"
        );
        s
    }

    /// Peak frequencies and amplitudes from the table, and reductions against linear.
    fn summary(
        variants: &[String],
        periods: &BTreeMap<i64, (f64, i64)>,
        table: &[Vec<Option<Rec>>],
    ) -> String {
        let freqs: Vec<f64> = periods.values().map(|(t, _)| 1.0 / t).collect();
        let get = |row: usize, v: usize, i: usize| -> f64 {
            table[row][v].as_ref().map_or(f64::NAN, |r| r.amp[i])
        };
        // peak of channel i within [f0, f1] Hz
        let peak = |v: usize, i: usize, f0: f64, f1: f64| -> Option<(usize, f64)> {
            (0..freqs.len())
                .filter(|&r| freqs[r] >= f0 && freqs[r] <= f1 && get(r, v, i).is_finite())
                .map(|r| (r, get(r, v, i)))
                .max_by(|a, b| a.1.total_cmp(&b.1))
        };
        let parabola = |v: usize, i: usize, r: usize| -> f64 {
            if r == 0 || r + 1 >= freqs.len() {
                return freqs[r];
            }
            let (x0, x1, x2) = (freqs[r - 1], freqs[r], freqs[r + 1]);
            let (y0, y1, y2) = (get(r - 1, v, i), get(r, v, i), get(r + 1, v, i));
            if !(y0.is_finite() && y2.is_finite()) {
                return x1;
            }
            // vertex of the parabola through the three points
            let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
            let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
            let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
            if a < 0.0 { -b / (2.0 * a) } else { x1 }
        };
        let lin = variants.iter().position(|v| v == "linear");
        let lin_peak = lin.and_then(|l| peak(l, 0, 0.05, 0.12));
        let mut s = String::from(
            "Summary (from the table; pitch peak searched in 0.05-0.12 Hz, surge peak below 0.03 Hz; \
             f* = vertex of the parabola through the peak and its two neighbours):\n\n\
             | variant | pitch peak f (Hz), f* | pitch peak (deg) | vs linear | heave at the linear pitch peak (m) | vs linear | surge peak f (Hz) | surge peak (m) |\n\
             |---|---|---|---|---|---|---|---|\n",
        );
        for (v, name) in variants.iter().enumerate() {
            let p = peak(v, 0, 0.05, 0.12);
            let sp = peak(v, 2, 0.0, 0.03);
            let lp = lin.and_then(|l| peak(l, 0, 0.05, 0.12));
            let (pf, pa) = p.map_or(("-".into(), f64::NAN), |(r, a)| {
                (format!("{:.4}, {:.4}", freqs[r], parabola(v, 0, r)), a)
            });
            let lin_amp = lp.map_or(f64::NAN, |x| x.1);
            let heave = lin_peak.map_or(f64::NAN, |(r, _)| get(r, v, 1));
            let lin_heave = match (lin, lin_peak) {
                (Some(l), Some((r, _))) => get(r, l, 1),
                _ => f64::NAN,
            };
            let pct = |a: f64, b: f64| {
                if a.is_finite() && b.is_finite() {
                    format!("{:+.1} %", 100.0 * (a / b - 1.0))
                } else {
                    "-".into()
                }
            };
            let (sf, sa) = sp.map_or(("-".into(), f64::NAN), |(r, a)| {
                (format!("{:.4}", freqs[r]), a)
            });
            s += &format!(
                "| {name} | {pf} | {pa:.2} | {} | {heave:.3} | {} | {sf} | {sa:.2} |\n",
                pct(pa, lin_amp),
                pct(heave, lin_heave)
            );
        }
        s
    }

    /// Amplitudes per variant from a table file: (variant, [(f, pitch, heave, surge)]).
    type Curves = Vec<(String, Vec<(f64, f64, f64, f64)>)>;

    fn parse_table(path: &Path) -> Curves {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text
            .lines()
            .skip_while(|l| !l.contains("pitch / heave / surge |"));
        let header = lines.next().expect("no amplitude table");
        let variants: Vec<String> = header
            .split('|')
            .map(str::trim)
            .filter(|c| c.ends_with(" pitch / heave / surge"))
            .map(|c| c.trim_end_matches(" pitch / heave / surge").to_string())
            .collect();
        let mut curves: Curves = variants.iter().map(|v| (v.clone(), Vec::new())).collect();
        for l in lines.skip(1) {
            if !l.starts_with('|') {
                break;
            }
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            // cells[0] is empty (leading '|')
            let Ok(t) = cells[2].parse::<f64>() else {
                continue;
            };
            for (v, c) in cells[4..].iter().take(variants.len()).enumerate() {
                let mut it = c.split(['/', '(']).map(str::trim);
                let vals: Vec<f64> = (0..3)
                    .map(|_| it.next().and_then(|x| x.parse().ok()).unwrap_or(f64::NAN))
                    .collect();
                if vals[0].is_finite() {
                    curves[v].1.push((1.0 / t, vals[0], vals[1], vals[2]));
                }
            }
        }
        curves
    }

    /// Draws the figures of a `sweep34_table.md` or `windwave34_table.md` (the latter with the
    /// wave-only `sweep34_table.md` beside it, dashed).
    pub fn redraw(md: &Path) {
        let name = md.file_name().unwrap().to_string_lossy().to_string();
        let wind = name.contains("windwave");
        let dir = md.parent().unwrap_or(Path::new("."));
        let curves = parse_table(md);
        let wave_only = if wind {
            let p = dir.join("sweep34_table.md");
            p.exists().then(|| parse_table(&p))
        } else {
            None
        };
        let channels: &[(&str, usize, &str)] = if wind {
            &[("pitch", 1, "deg"), ("heave", 2, "m")]
        } else {
            &[("pitch", 1, "deg"), ("heave", 2, "m"), ("surge", 3, "m")]
        };
        for &(ch, i, unit) in channels {
            let pick = |p: &(f64, f64, f64, f64)| -> (f64, f64) { (p.0, [p.1, p.2, p.3][i - 1]) };
            let mut series: Vec<Series> = Vec::new();
            if let Some(w) = &wave_only {
                for (v, pts) in w {
                    series.push(Series {
                        label: format!("{v}, wave only"),
                        points: pts.iter().map(pick).collect(),
                        colour: colour(v),
                        dashed: true,
                    });
                }
            }
            for (v, pts) in &curves {
                series.push(Series {
                    label: if wind {
                        format!("{v}, wind + wave")
                    } else {
                        v.clone()
                    },
                    points: pts.iter().map(pick).collect(),
                    colour: colour(v),
                    dashed: false,
                });
            }
            let ymax = series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .filter(|y| y.is_finite())
                .fold(0.0, f64::max);
            let ymax = nice_ceil(1.08 * ymax);
            let path = dir.join(name.replace("_table.md", &format!("_{ch}.png")));
            let title = if wind {
                format!(
                    "Wind 11.4 m/s + regular waves H = 4 m: {ch} amplitude (solid: wind + wave, dashed: wave only)"
                )
            } else {
                format!("Regular waves H = 4 m: settled {ch} amplitude")
            };
            chart(
                &path,
                &title,
                "Wave frequency (Hz)",
                &format!("{ch} amplitude ({unit})"),
                (0.0, 0.16),
                (0.0, ymax),
                &series,
            );
            println!("wrote {}", path.display());
        }
    }

    fn nice_ceil(x: f64) -> f64 {
        if x <= 0.0 {
            return 1.0;
        }
        let m = 10f64.powf(x.log10().floor());
        for s in [1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0] {
            if s * m >= x {
                return s * m;
            }
        }
        10.0 * m
    }

    struct Series {
        label: String,
        points: Vec<(f64, f64)>,
        colour: RGBColor,
        dashed: bool,
    }

    /// The header and rule lines of a Markdown table: the `leading` columns, then one per cell.
    fn table_header(leading: &[&str], cells: impl Iterator<Item = String>) -> String {
        let names: Vec<String> = leading.iter().map(|c| c.to_string()).chain(cells).collect();
        format!(
            "| {} |\n|{}\n",
            names.join(" | "),
            "---|".repeat(names.len())
        )
    }

    /// The shared chart of the examples (`common::chart`), dashed series without markers.
    fn chart(
        path: &Path,
        title: &str,
        x_desc: &str,
        y_desc: &str,
        xr: (f64, f64),
        yr: (f64, f64),
        series: &[Series],
    ) {
        let lines: Vec<crate::common::Line> = series
            .iter()
            .map(|s| crate::common::Line {
                label: &s.label,
                points: s.points.clone(),
                colour: s.colour,
                markers: !s.dashed,
                dashed: s.dashed,
            })
            .collect();
        crate::common::chart(path, (1100, 600), title, x_desc, y_desc, xr, yr, &lines);
    }
}
