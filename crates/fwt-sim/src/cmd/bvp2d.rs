//! `fwt-sim bvp2d CASE.toml --out DIR`: 2D linear wave-body coefficients of a section over a
//! list or grid of poses and a frequency list, by boundary elements and/or the analytical
//! step method (thesis chapter 3, crate `fwt-bvp2d`).
//!
//! Writes `DIR/<stem>.csv` (one row per method, pose and frequency; SI units per unit
//! length), `DIR/<stem>_hydrostatics.csv` (one row per pose), and per method and pose the
//! WAMIT files `DIR/<stem>_<method>_p<index>.1/.3/.hst` (DoFs 1, 3, 5, ULEN = 1).

use anyhow::{Context, bail};
use fwt_bvp2d::analytical::StepSettings;
use fwt_bvp2d::bem::BemSettings;
use fwt_bvp2d::geometry::{Pose, Section};
use fwt_bvp2d::sweep::{Method, PoseResult, solve_poses};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override a case value, e.g. `--set omega.count=120` (repeatable; as for `fwt-sim run`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

/// A list of values or an inclusive range.
#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum Values {
    /// Explicit values.
    List(Vec<f64>),
    /// start, start + step, ... up to stop (inclusive, within step/1000).
    Range(Range),
}

/// Inclusive range.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// First value.
    pub start: f64,
    /// Last value (inclusive).
    pub stop: f64,
    /// Increment (> 0).
    pub step: f64,
}

impl Values {
    fn expand(&self, key: &str) -> anyhow::Result<Vec<f64>> {
        match self {
            Values::List(v) => Ok(v.clone()),
            Values::Range(r) => {
                if !(r.step > 0.0) || r.stop < r.start {
                    bail!(
                        "`{key}`: expected step > 0 and stop >= start, got start {} stop {} step {}",
                        r.start,
                        r.stop,
                        r.step
                    );
                }
                let n = ((r.stop - r.start) / r.step + 1e-3).floor() as usize;
                Ok((0..=n).map(|i| r.start + i as f64 * r.step).collect())
            }
        }
    }
}

/// Body section in body coordinates (m), measured from the reference point.
#[derive(Debug, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum SectionSpec {
    /// Rectangle centred on x' = 0.
    Rectangle {
        /// Width (m).
        width: f64,
        /// Height (m).
        height: f64,
        /// Body z' of the bottom (m).
        bottom: f64,
        /// Earth position (x0, z0) of the reference point at zero pose (m).
        reference_point: [f64; 2],
    },
    /// Rectangle with rounded corners.
    RoundedRectangle {
        /// Width (m).
        width: f64,
        /// Height (m).
        height: f64,
        /// Corner radius (m).
        radius: f64,
        /// Body z' of the bottom (m).
        bottom: f64,
        /// Chords per quarter arc.
        arc_segments: usize,
        /// Earth position (x0, z0) of the reference point at zero pose (m).
        reference_point: [f64; 2],
    },
    /// Isosceles triangle, apex down.
    Triangle {
        /// Width of the horizontal top (m).
        width: f64,
        /// Height (m).
        height: f64,
        /// Body z' of the apex (m).
        apex: f64,
        /// Earth position (x0, z0) of the reference point at zero pose (m).
        reference_point: [f64; 2],
    },
    /// Polygon from a text file of `x z` lines (m), path relative to the case file.
    Polygon {
        /// File path.
        file: PathBuf,
        /// Earth position (x0, z0) of the reference point at zero pose (m).
        reference_point: [f64; 2],
    },
}

/// Poses: an explicit list or a grid.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PosesSpec {
    /// Explicit poses [xi1 (m), xi3 (m), xi5 (deg)].
    #[serde(default)]
    pub list: Vec<[f64; 3]>,
    /// Grid surge values (m); grid = all combinations of xi1, xi3, xi5_deg.
    pub xi1: Option<Values>,
    /// Grid heave values (m).
    pub xi3: Option<Values>,
    /// Grid pitch values (deg).
    pub xi5_deg: Option<Values>,
}

/// The case file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Water depth h (m).
    pub depth: f64,
    /// Water density rho (kg/m^3).
    pub rho: f64,
    /// Gravitational acceleration g (m/s^2).
    pub g: f64,
    /// Methods to run: "bem" and/or "analytical".
    pub methods: Vec<String>,
    /// Wave frequencies omega (rad/s).
    pub omega: Values,
    /// The section.
    pub section: SectionSpec,
    /// The poses.
    pub poses: PosesSpec,
    /// BEM settings (required when "bem" is in `methods`); rho and g are taken from the case.
    pub bem: Option<BemCase>,
    /// Analytical settings (required when "analytical" is in `methods`).
    pub analytical: Option<AnalyticalCase>,
}

/// BEM mesh settings (see `fwt_bvp2d::bem::BemSettings`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BemCase {
    /// Largest element on the body (m).
    pub body_element: f64,
    /// Element at body corners and the waterline (m).
    pub corner_element: f64,
    /// Largest element on the free surface (m).
    pub free_surface_element: f64,
    /// Largest element on the truncation boundaries (m).
    pub far_field_element: f64,
    /// Growth ratio of consecutive elements (-).
    pub growth: f64,
    /// Distance from the body to the truncation boundaries (m).
    pub truncation_distance: f64,
    /// Open-water eigenfunctions on the truncation boundaries (-).
    pub modes: usize,
}

/// Step-method settings (see `fwt_bvp2d::analytical::StepSettings`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalyticalCase {
    /// Steps per wetted edge from the right waterline point (AB, BC, CD, ...) (-).
    pub steps: Vec<usize>,
    /// Steps of further edges (-).
    #[serde(default = "default_steps")]
    pub default_steps: usize,
    /// Eigenfunctions per subdomain N (-).
    pub modes: usize,
}

fn default_steps() -> usize {
    10
}

fn build_section(spec: &SectionSpec, base: &Path) -> anyhow::Result<Section> {
    Ok(match spec {
        SectionSpec::Rectangle {
            width,
            height,
            bottom,
            reference_point,
        } => Section::rectangle(*width, *height, *bottom, *reference_point)?,
        SectionSpec::RoundedRectangle {
            width,
            height,
            radius,
            bottom,
            arc_segments,
            reference_point,
        } => Section::rounded_rectangle(
            *width,
            *height,
            *radius,
            *bottom,
            *arc_segments,
            *reference_point,
        )?,
        SectionSpec::Triangle {
            width,
            height,
            apex,
            reference_point,
        } => Section::triangle(*width, *height, *apex, *reference_point)?,
        SectionSpec::Polygon {
            file,
            reference_point,
        } => Section::from_file(&base.join(file), *reference_point)?,
    })
}

fn poses(spec: &PosesSpec) -> anyhow::Result<Vec<Pose>> {
    let mut out: Vec<Pose> = spec
        .list
        .iter()
        .map(|p| Pose::from_degrees(p[0], p[1], p[2]))
        .collect();
    if spec.xi1.is_some() || spec.xi3.is_some() || spec.xi5_deg.is_some() {
        let get = |v: &Option<Values>, key| v.as_ref().map_or(Ok(vec![0.0]), |v| v.expand(key));
        let (a, b, c) = (
            get(&spec.xi1, "poses.xi1")?,
            get(&spec.xi3, "poses.xi3")?,
            get(&spec.xi5_deg, "poses.xi5_deg")?,
        );
        for &x1 in &a {
            for &x3 in &b {
                for &x5 in &c {
                    out.push(Pose::from_degrees(x1, x3, x5));
                }
            }
        }
    }
    if out.is_empty() {
        bail!("`poses`: expected `list` or at least one of `xi1`, `xi3`, `xi5_deg`");
    }
    Ok(out)
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let file = args.case.display().to_string();
    let text = super::case_text(&args.case, &args.overrides)?;
    let case: Case =
        toml::from_str(&text).with_context(|| format!("{file}: invalid bvp2d case"))?;
    let base = args.case.parent().unwrap_or(Path::new("."));
    let section =
        build_section(&case.section, base).with_context(|| format!("{file}: key `section`"))?;
    let omegas = case
        .omega
        .expand("omega")
        .with_context(|| format!("{file}: key `omega`"))?;
    if omegas.iter().any(|w| !(*w > 0.0)) {
        bail!("{file}: key `omega`: frequencies must be > 0 rad/s");
    }
    let poses = poses(&case.poses).with_context(|| format!("{file}: key `poses`"))?;
    let mut methods = Vec::new();
    for m in &case.methods {
        methods.push(match m.as_str() {
            "bem" => {
                let b = case
                    .bem
                    .as_ref()
                    .with_context(|| format!("{file}: method `bem` needs a [bem] table"))?;
                Method::Bem(BemSettings {
                    body_element: b.body_element,
                    corner_element: b.corner_element,
                    free_surface_element: b.free_surface_element,
                    far_field_element: b.far_field_element,
                    growth: b.growth,
                    truncation_distance: b.truncation_distance,
                    modes: b.modes,
                    rho: case.rho,
                    g: case.g,
                })
            }
            "analytical" => {
                let a = case.analytical.as_ref().with_context(|| {
                    format!("{file}: method `analytical` needs an [analytical] table")
                })?;
                Method::Analytical(StepSettings {
                    steps: a.steps.clone(),
                    default_steps: a.default_steps,
                    modes: a.modes,
                    rho: case.rho,
                    g: case.g,
                })
            }
            other => bail!(
                "{file}: key `methods`: unknown method `{other}`, expected `bem` or `analytical`"
            ),
        });
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let stem = args
        .case
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("bvp2d")
        .to_string();
    let mut csv = csv::Writer::from_path(args.out.join(format!("{stem}.csv")))?;
    let mut header = vec!["method", "xi1", "xi3", "xi5", "omega"]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
    for p in ["A", "B"] {
        for ij in ["11", "13", "15", "31", "33", "35", "51", "53", "55"] {
            header.push(format!("{p}{ij}"));
        }
    }
    for i in [1, 3, 5] {
        header.push(format!("ReX{i}"));
        header.push(format!("ImX{i}"));
    }
    csv.write_record(&header)?;
    let mut hst = csv::Writer::from_path(args.out.join(format!("{stem}_hydrostatics.csv")))?;
    hst.write_record([
        "xi1", "xi3", "xi5", "area", "x_buoy", "z_buoy", "Fb3", "Fb5", "C33", "C35", "C53", "C55",
    ])?;
    let mut hst_done = false;
    for method in &methods {
        let t0 = std::time::Instant::now();
        let results: Vec<anyhow::Result<PoseResult>> =
            solve_poses(&section, &poses, case.depth, method, &omegas, &[])
                .into_iter()
                .zip(&poses)
                .map(|(r, p)| {
                    r.with_context(|| {
                        format!(
                            "{file}: method {} at pose xi1 = {} m, xi3 = {} m, xi5 = {} deg",
                            method.name(),
                            p.xi1,
                            p.xi3,
                            p.xi5.to_degrees()
                        )
                    })
                })
                .collect();
        eprintln!(
            "bvp2d: {} poses x {} frequencies by {} in {:.2} s",
            poses.len(),
            omegas.len(),
            method.name(),
            t0.elapsed().as_secs_f64()
        );
        for (idx, r) in results.into_iter().enumerate() {
            let r = r?;
            let pose = [r.pose.xi1, r.pose.xi3, r.pose.xi5];
            for c in &r.coefficients {
                let mut rec = vec![method.name().to_string()];
                rec.extend(
                    pose.iter()
                        .chain(std::iter::once(&c.omega))
                        .map(|v| format!("{v:.9e}")),
                );
                for m in [&c.added_mass, &c.damping] {
                    for row in m.iter() {
                        rec.extend(row.iter().map(|v| format!("{v:.9e}")));
                    }
                }
                for x in &c.excitation {
                    rec.push(format!("{:.9e}", x.re));
                    rec.push(format!("{:.9e}", x.im));
                }
                csv.write_record(&rec)?;
            }
            let base = args.out.join(format!("{stem}_{}_p{idx}", method.name()));
            std::fs::write(
                base.with_extension("1"),
                fwt_bvp2d::wamit::format_1(&r.coefficients, case.rho),
            )?;
            std::fs::write(
                base.with_extension("3"),
                fwt_bvp2d::wamit::format_3(&r.coefficients, case.rho, case.g),
            )?;
            std::fs::write(
                base.with_extension("hst"),
                fwt_bvp2d::wamit::format_hst(&r.hydrostatics, case.rho, case.g),
            )?;
            if !hst_done {
                let h = &r.hydrostatics;
                let k = &h.stiffness;
                let vals = [
                    pose[0],
                    pose[1],
                    pose[2],
                    h.area,
                    h.centre_of_buoyancy[0],
                    h.centre_of_buoyancy[1],
                    h.buoyancy[1],
                    h.buoyancy[2],
                    k[1][1],
                    k[1][2],
                    k[2][1],
                    k[2][2],
                ];
                hst.write_record(vals.iter().map(|v| format!("{v:.9e}")))?;
            }
        }
        hst_done = true;
    }
    csv.flush()?;
    hst.flush()?;
    eprintln!(
        "bvp2d: wrote {}",
        args.out.join(format!("{stem}.csv")).display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_bvp2d_cases_parse_and_expand() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/bvp2d");
        for name in ["barge_upright", "barge_tilted", "triangle45"] {
            let file = dir.join(format!("{name}.toml"));
            let case: Case = toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
            let section = build_section(&case.section, &dir).unwrap();
            let poses = poses(&case.poses).unwrap();
            let omegas = case.omega.expand("omega").unwrap();
            assert_eq!(omegas.len(), 20, "{name}");
            assert!((omegas[19] - 2.0).abs() < 1e-12);
            assert_eq!(poses.len(), 1);
            assert!(section.wetted(&poses[0], case.depth).is_ok(), "{name}");
            assert_eq!(case.methods, ["bem", "analytical"]);
        }
    }

    #[test]
    fn unknown_case_keys_are_rejected_with_their_name() {
        let text = "depth = 150.0\nrho = 1025.0\ng = 9.81\nmethods = []\nomega = [1.0]\ndepht = 3\n\
                    [section]\nshape = \"rectangle\"\nwidth = 1.0\nheight = 1.0\nbottom = -0.5\nreference_point = [0.0, 0.0]\n\
                    [poses]\nlist = [[0.0, 0.0, 0.0]]\n";
        let err = toml::from_str::<Case>(text).unwrap_err().to_string();
        assert!(err.contains("depht"), "{err}");
    }
}
