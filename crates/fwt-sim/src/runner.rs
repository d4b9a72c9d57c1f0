//! `fwt-sim run`: builds the coupled system of a case and integrates it, writing results as it goes.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fwt_hydro::wamit::{Dimensions, read_hst, read_wamit1};
use nalgebra::{Matrix6, Vector6};

use crate::case::Case;
use crate::coordinator::{AssemblyBuilder, Coordinator, IntegratorSettings, SolverStats};
use crate::output::{ChannelInfo, OutHeader, OutputSink, open_sinks};

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub simulated_time: f64,
    pub wall_time: f64,
    pub stats: SolverStats,
    pub files: Vec<PathBuf>,
}

impl RunSummary {
    /// The one-line summary printed at the end of a run.
    pub fn line(&self) -> String {
        format!(
            "simulated {:.2} s in {:.3} s wall (real-time factor {:.0}); {} steps, {} Newton iterations, {} residual evaluations, {} Jacobians ({:.3} s){}",
            self.simulated_time,
            self.wall_time,
            self.simulated_time / self.wall_time.max(1e-12),
            self.stats.steps,
            self.stats.newton_iterations,
            self.stats.residual_evaluations,
            self.stats.jacobians,
            self.stats.jacobian_nanos as f64 * 1e-9,
            if self.stats.retried_steps > 0 {
                format!(
                    "; {} steps retried in shorter substeps (channel NumSubSteps)",
                    self.stats.retried_steps
                )
            } else {
                String::new()
            }
        )
    }
}

fn matrix6(rows: &[[f64; 6]; 6]) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| rows[i][j])
}

/// Builds the coordinator of a checked case (a controller library writes its files to the
/// system's temporary folder; see [`build_with_output`]).
pub fn build(case: &Case) -> Result<Coordinator> {
    build_with_output(case, &std::env::temp_dir().join(&case.stem))
}

/// Builds the coordinator of a checked case; `output_root` is where a controller library may
/// write (ROSCO: `<output_root>.RO.dbg`).
///
/// Each case section maps to one builder: `[hydro]` and `[mooring]` add their subsystem and name
/// the load they put on the platform; the structure (`[structure]` alone: the rigid platform
/// body; with `[rotor]`: the rigid turbine with `[base_motion]`, `[wind]`, `[aero]`, `[control]`,
/// see [`crate::turbine`]) is added last with one load input per platform load.
pub fn build_with_output(case: &Case, output_root: &Path) -> Result<Coordinator> {
    let f = &case.file;
    let env = &f.environment;
    let ig = &f.integrator;
    let settings = IntegratorSettings {
        dt: case.dt,
        rho_inf: ig.rho_inf,
        first_order: ig.first_order,
        tolerance: ig.tolerance,
        max_iterations: ig.max_iterations,
        max_step_halvings: ig.max_step_halvings,
        verify_every: ig.verify_every,
        rotate_stale_matrix: ig.rotate_stale_matrix,
        single_precision_factors: ig.single_precision_factors,
    };
    if let Some(table) = &f.body2d {
        let env2d = fwt_lpv::case::Environment {
            gravity: env.gravity,
            water_density: env.water_density,
            water_depth: env.water_depth,
        };
        let case_dir = case.path.parent().unwrap_or(Path::new("."));
        let parts = fwt_lpv::case::assemble(table, case_dir, case.initial_q, &env2d, case.dt)
            .with_context(|| format!("{}: body2d", case.path.display()))?;
        let mut b = AssemblyBuilder::new();
        for s in parts.subsystems {
            b.add(s);
        }
        for (from, to) in &parts.connections {
            b.connect(from, to);
        }
        return Ok(b.build(settings, 0.0)?);
    }
    let structure_name = if f.rotor.is_some() || f.base_motion.is_some() {
        crate::turbine::TURBINE
    } else {
        "platform"
    };
    let motion = format!("{structure_name}.platform_motion");
    let mut b = AssemblyBuilder::new();
    // (load input of the structure, the output driving it)
    let mut platform_loads: Vec<(String, String)> = Vec::new();
    if let Some(h) = &f.hydro {
        let dims = Dimensions {
            rho: env.water_density,
            g: env.gravity,
            ulen: h.wamit_ulen,
        };
        let root = case.resolve(&h.potential_file);
        let with = |ext: &str| {
            let mut s = root.clone().into_os_string();
            s.push(ext);
            PathBuf::from(s)
        };
        let rad = read_wamit1(with(".1"), &dims)?;
        let hst = read_hst(with(".hst"), &dims)?;
        let a_inf = rad.added_mass_inf.with_context(|| {
            format!(
                "{}: no infinite-frequency (PER = 0) added mass rows",
                with(".1").display()
            )
        })?;
        let kernel_settings = fwt_hydro::kernel::KernelSettings {
            t_max: h
                .kernel_t_max
                .as_ref()
                .map(|q| q.to_si(crate::quantity::Dimension::Time, "s"))
                .transpose()
                .map_err(anyhow::Error::msg)?
                .unwrap_or(60.0),
            dt: h
                .kernel_dt
                .as_ref()
                .map(|q| q.to_si(crate::quantity::Dimension::Time, "s"))
                .transpose()
                .map_err(anyhow::Error::msg)?
                .unwrap_or(case.dt),
        };
        let radiation = match h.radiation.as_str() {
            "none" => fwt_hydro::platform::RadiationModel::None,
            "convolution" => fwt_hydro::platform::RadiationModel::Convolution(
                fwt_hydro::kernel::RadiationKernel::from_damping(&rad, &kernel_settings)?,
            ),
            "state-space" => {
                let ss = match &h.state_space_file {
                    Some(p) => {
                        let m = fwt_ident::hydrodyn::read_ss(case.resolve(p))?;
                        fwt_hydro::statespace::RadiationStateSpace {
                            a: m.a,
                            b: m.b,
                            c: m.c,
                        }
                    }
                    None => {
                        let kernel = fwt_hydro::kernel::RadiationKernel::from_damping(
                            &rad,
                            &kernel_settings,
                        )?;
                        let settings = fwt_hydro::statespace::EraSettings {
                            order: h
                                .state_space_order
                                .unwrap_or(fwt_hydro::statespace::EraSettings::default().order),
                            ..Default::default()
                        };
                        fwt_hydro::statespace::RadiationStateSpace::from_kernel_era(
                            &kernel, &settings,
                        )?
                        .0
                    }
                };
                fwt_hydro::platform::RadiationModel::StateSpace(ss)
            }
            other => bail!("hydro.radiation: unknown model `{other}`"),
        };
        let params = fwt_hydro::platform::PlatformHydroParams {
            rho: env.water_density,
            g: env.gravity,
            displaced_volume: h.displaced_volume,
            centre_of_buoyancy_xy: h.centre_of_buoyancy_xy,
            hydrostatic_stiffness: hst,
            added_mass_inf: a_inf,
            radiation,
            additional: None,
        };
        let mut hydro = fwt_hydro::platform::PlatformHydro::new("hydro", params)?;
        // [waves]: excitation and Wave1Elev on the platform, the same sea on the drag members.
        let sea = crate::sea::sea_state(case)?;
        if let Some(sea) = &sea {
            hydro = crate::sea::with_waves(case, hydro, &root, &dims, sea)?;
        }
        b.add(Box::new(hydro));
        b.connect(&motion, "hydro.platform_motion");
        platform_loads.push(("hydro_loads".into(), "hydro.hydro_loads".into()));
        if let Some(load) = crate::nonlinear_hydro::add(case, h, &mut b, &motion)? {
            platform_loads.push(load);
        }
        if let Some(drag) = crate::sea::drag_subsystem(case, sea.as_ref())? {
            b.add(Box::new(drag));
            b.connect(&motion, "drag.platform_motion");
            platform_loads.push(("drag_loads".into(), "drag.drag_loads".into()));
        }
    }
    if let Some(m) = &f.mooring {
        let zero = [[0.0; 6]; 6];
        let stiffness = m.stiffness.as_ref().unwrap_or(&zero);
        let linear_name = if let Some(map) = &m.map_file {
            let env_m = fwt_hydro::catenary_mooring::MooringEnvironment {
                gravity: env.gravity,
                water_density: env.water_density,
                water_depth: Some(env.water_depth),
            };
            let path = case.resolve(map);
            let lines = fwt_hydro::catenary_mooring::CatenaryMooring::from_map_file(
                "mooring", &path, &env_m,
            )
            .with_context(|| format!("mooring.map_file {}", path.display()))?;
            b.add(Box::new(lines));
            b.connect(&motion, "mooring.platform_motion");
            platform_loads.push(("mooring_loads".into(), "mooring.mooring_loads".into()));
            "mooring_linear"
        } else {
            "mooring"
        };
        let linear_needed = m.map_file.is_none()
            || m.preload
                .iter()
                .chain(stiffness.iter().flatten())
                .chain(m.damping.iter().flatten())
                .any(|v| *v != 0.0);
        if linear_needed {
            let params = fwt_hydro::mooring::LinearMooringParams {
                preload: Vector6::from_column_slice(&m.preload),
                stiffness: matrix6(stiffness),
                damping: matrix6(&m.damping),
            };
            b.add(Box::new(fwt_hydro::mooring::LinearMooring::new(
                linear_name,
                params,
            )?));
            b.connect(&motion, &format!("{linear_name}.platform_motion"));
            platform_loads.push((
                format!("{linear_name}_loads"),
                format!("{linear_name}.mooring_loads"),
            ));
        }
    }
    if f.rotor.is_some() || f.base_motion.is_some() {
        crate::turbine::add_turbine(case, &mut b, &platform_loads, output_root)?;
    } else {
        let structure = case
            .structure
            .as_ref()
            .context("the case has no [structure]")?;
        let mass = structure.assemble().context("assembling the structure")?;
        let names: Vec<&str> = platform_loads.iter().map(|(n, _)| n.as_str()).collect();
        let platform = fwt_struct::RigidBody6::new(
            "platform",
            mass.total,
            env.gravity,
            &names,
            case.initial_q,
            [0.0; 6],
        );
        b.add(Box::new(platform));
        for (name, from) in &platform_loads {
            b.connect(from, &format!("platform.{name}"));
        }
    }
    Ok(b.build(settings, 0.0)?)
}

/// What `fwt-sim check` (and the Python `fwt.check`) reports for a case that passed.
#[derive(Clone, Debug)]
pub struct CheckSummary {
    /// The case file as given.
    pub path: PathBuf,
    /// Simulated duration (s) and time step (s).
    pub duration: f64,
    pub dt: f64,
    /// The output channels the built model writes (without `Time`), in file order.
    pub channels: Vec<ChannelInfo>,
}

impl CheckSummary {
    /// The line `fwt-sim check` prints: `<case>: ok (<duration> s at dt = <dt> s)`.
    pub fn line(&self) -> String {
        format!(
            "{}: ok ({} s at dt = {} s)",
            self.path.display(),
            self.duration,
            self.dt
        )
    }
}

/// Validates a loaded case without running it, as `fwt-sim check` does: builds its model
/// ([`build`]) and reads all three files of `hydro.potential_file` (`.1`, `.3`, `.hst`), also
/// those the case does not use (the `.3` without `[waves]`): a bad number in any of them is
/// reported with the file and line, so a database that passes `check` is whole.
pub fn check(case: &Case) -> Result<CheckSummary> {
    let co = build(case)?;
    if let Some(h) = &case.file.hydro {
        let env = &case.file.environment;
        let dims = Dimensions {
            rho: env.water_density,
            g: env.gravity,
            ulen: h.wamit_ulen,
        };
        fwt_hydro::wamit::read_wamit_body(case.resolve(&h.potential_file), &dims)?;
    }
    Ok(CheckSummary {
        path: case.path.clone(),
        duration: case.duration,
        dt: case.dt,
        channels: co
            .channels()
            .iter()
            .map(|c| ChannelInfo::new(&c.name, &c.unit, &c.group))
            .collect(),
    })
}

/// Channels kept in memory (for tests and library users).
#[derive(Clone, Debug, Default)]
pub struct MemorySink {
    pub channels: Vec<ChannelInfo>,
    pub time: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
}

impl MemorySink {
    /// The time series of a channel, if present.
    pub fn channel(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.channels.iter().position(|c| c.name == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

impl OutputSink for MemorySink {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), crate::output::OutputError> {
        self.channels = channels.to_vec();
        Ok(())
    }
    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), crate::output::OutputError> {
        self.time.push(time);
        self.rows.push(values.to_vec());
        Ok(())
    }
    fn finish(&mut self) -> Result<(), crate::output::OutputError> {
        Ok(())
    }
}

/// The `.out` header of a case: its description (or `fwt-sim case <stem>`).
pub fn case_header(case: &Case) -> OutHeader {
    OutHeader::new(if case.file.description.is_empty() {
        format!("fwt-sim case {}", case.stem)
    } else {
        case.file.description.clone()
    })
}

/// Runs a checked case, writing `out_dir/<stem>.<format>`. Results up to a failure are kept.
pub fn run(case: &Case, out_dir: &Path, progress: bool) -> Result<RunSummary> {
    run_with_header(case, out_dir, progress, &case_header(case))
}

/// As [`run`] (same files, same header), also sending every row to `extra`: one run gives the
/// files and, e.g. with a [`MemorySink`], the results in memory (the Python `fwt.run(case,
/// out=DIR)` does this).
pub fn run_with_extra_sink(
    case: &Case,
    out_dir: &Path,
    progress: bool,
    extra: &mut dyn OutputSink,
) -> Result<RunSummary> {
    run_to_files(
        case,
        out_dir,
        progress,
        &case_header(case),
        Some(extra),
        &Restart::default(),
    )
}

/// Sends each call to the file writers, then to a borrowed sink.
struct Tee<'a> {
    files: &'a mut dyn OutputSink,
    extra: &'a mut dyn OutputSink,
}

impl OutputSink for Tee<'_> {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), crate::output::OutputError> {
        self.files.begin(channels)?;
        self.extra.begin(channels)
    }
    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), crate::output::OutputError> {
        self.files.row(time, values)?;
        self.extra.row(time, values)
    }
    fn finish(&mut self) -> Result<(), crate::output::OutputError> {
        // Both are finished, so the files are complete even if the extra sink fails.
        let files = self.files.finish();
        let extra = self.extra.finish();
        files.and(extra)
    }
}

/// As [`run`], with the `.out` header given (a fixed generator line makes the files
/// byte-reproducible; `fwt-sim sweep` does this).
pub fn run_with_header(
    case: &Case,
    out_dir: &Path,
    progress: bool,
    header: &OutHeader,
) -> Result<RunSummary> {
    run_to_files(case, out_dir, progress, header, None, &Restart::default())
}

/// As [`run`], with checkpoints and/or a resume ([`Restart`]); `fwt-sim run --checkpoint-every
/// T --resume FILE`.
pub fn run_with_restart(
    case: &Case,
    out_dir: &Path,
    progress: bool,
    restart: &Restart,
) -> Result<RunSummary> {
    run_to_files(case, out_dir, progress, &case_header(case), None, restart)
}

fn run_to_files(
    case: &Case,
    out_dir: &Path,
    progress: bool,
    header: &OutHeader,
    extra: Option<&mut dyn OutputSink>,
    restart: &Restart,
) -> Result<RunSummary> {
    run_to_files_audited(case, out_dir, progress, header, extra, restart, None)
}

/// As [`run_with_restart`], with the energy audit of the run ([`crate::energy`]; `fwt-sim run
/// --energy`) filled in.
pub fn run_with_energy_audit(
    case: &Case,
    out_dir: &Path,
    progress: bool,
    restart: &Restart,
    audit: &mut crate::energy::EnergyAudit,
) -> Result<RunSummary> {
    run_to_files_audited(
        case,
        out_dir,
        progress,
        &case_header(case),
        None,
        restart,
        Some(audit),
    )
}

fn run_to_files_audited(
    case: &Case,
    out_dir: &Path,
    progress: bool,
    header: &OutHeader,
    extra: Option<&mut dyn OutputSink>,
    restart: &Restart,
    audit: Option<&mut crate::energy::EnergyAudit>,
) -> Result<RunSummary> {
    let formats: Vec<&str> = case.outputs.iter().map(String::as_str).collect();
    let mut sinks = open_sinks(out_dir, &case.stem, &formats, header)?;
    let output_root = out_dir.join(&case.stem);
    let outcome = match extra {
        Some(extra) => {
            let mut tee = Tee {
                files: &mut sinks,
                extra,
            };
            run_with_sink_at(case, &mut tee, progress, &output_root, restart, audit)
        }
        None => run_with_sink_at(case, &mut sinks, progress, &output_root, restart, audit),
    };
    let mut summary = outcome
        .with_context(|| format!("results up to the failure are in {}", out_dir.display()))?;
    summary.files = formats
        .iter()
        .map(|f| out_dir.join(format!("{}.{f}", case.stem)))
        .collect();
    Ok(summary)
}

/// Runs a checked case into any sink; the sink is finished (flushed) also when the run fails.
pub fn run_with_sink(case: &Case, sink: &mut dyn OutputSink, progress: bool) -> Result<RunSummary> {
    run_with_sink_at(
        case,
        sink,
        progress,
        &std::env::temp_dir().join(&case.stem),
        &Restart::default(),
        None,
    )
}

fn run_with_sink_at(
    case: &Case,
    sink: &mut dyn OutputSink,
    progress: bool,
    output_root: &Path,
    restart: &Restart,
    audit: Option<&mut crate::energy::EnergyAudit>,
) -> Result<RunSummary> {
    let start = Instant::now();
    let mut co = build_with_output(case, output_root)?;
    let steps = (case.duration / case.dt).round() as u64;
    drive_audited(
        &mut co,
        sink,
        steps,
        case.output_every,
        progress,
        &case.stem,
        restart,
        audit,
    )?;
    Ok(RunSummary {
        simulated_time: co.time(),
        wall_time: start.elapsed().as_secs_f64(),
        stats: co.stats(),
        files: Vec::new(),
    })
}

/// Writes the coordinator's checkpoint to `path` (through a temporary file renamed into place,
/// so a checkpoint file is always complete).
pub fn write_checkpoint(co: &mut Coordinator, path: &Path) -> Result<()> {
    let bytes = co.checkpoint()?;
    let tmp = path.with_extension("chk.partial");
    std::fs::write(&tmp, &bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .with_context(|| format!("cannot write the checkpoint {}", path.display()))
}

/// Checkpoints of a run and the resume from one (`fwt-sim run --checkpoint-every T`,
/// `--resume FILE`; docs/checkpoints.md).
#[derive(Clone, Debug, Default)]
pub struct Restart {
    /// Write the complete state every this many simulated seconds (a multiple of the step) to
    /// `<dir>/<stem>_<t>.chk`.
    pub checkpoint_every: Option<(f64, PathBuf)>,
    /// Continue from this checkpoint instead of the initial conditions; the output holds the
    /// rows after the checkpoint's time.
    pub resume: Option<PathBuf>,
}

/// The name of the checkpoint of case `stem` at time `t` (s): `<stem>_<t>.chk`, `t` in seconds
/// with up to 6 decimals and no trailing zeros (`full_14mps_turb_100.chk`, `x_12.5.chk`).
pub fn checkpoint_name(stem: &str, t: f64) -> String {
    let mut s = format!("{t:.6}");
    while s.ends_with('0') {
        s.pop();
    }
    if s.ends_with('.') {
        s.pop();
    }
    format!("{stem}_{s}.chk")
}

/// Integrates `steps` steps, writing every `output_every`-th state (and the initial one) to
/// `sink`. The sink is finished, so everything written stays readable, also when a step fails;
/// the error then says the time reached.
pub fn drive(
    co: &mut Coordinator,
    sink: &mut dyn OutputSink,
    steps: u64,
    output_every: u64,
    progress: bool,
) -> Result<()> {
    drive_with_restart(
        co,
        sink,
        steps,
        output_every,
        progress,
        "run",
        &Restart::default(),
    )
}

/// [`drive`] with checkpoints written every `restart.checkpoint_every` (named after `stem`)
/// and/or started from the checkpoint `restart.resume`. `steps` counts from the start of the
/// run, so a resumed run stops where the uninterrupted one would.
pub fn drive_with_restart(
    co: &mut Coordinator,
    sink: &mut dyn OutputSink,
    steps: u64,
    output_every: u64,
    progress: bool,
    stem: &str,
    restart: &Restart,
) -> Result<()> {
    drive_audited(co, sink, steps, output_every, progress, stem, restart, None)
}

/// [`drive_with_restart`], feeding `audit` (when given) with the energy reports of the
/// converged state after every step ([`crate::energy::EnergyAudit`]), a row kept at every
/// output row. The audit starts at the initial (or resumed) state.
#[allow(clippy::too_many_arguments)]
pub fn drive_audited(
    co: &mut Coordinator,
    sink: &mut dyn OutputSink,
    steps: u64,
    output_every: u64,
    progress: bool,
    stem: &str,
    restart: &Restart,
    mut audit: Option<&mut crate::energy::EnergyAudit>,
) -> Result<()> {
    let dt = co.settings().dt;
    let checkpoint_steps = match &restart.checkpoint_every {
        None => None,
        Some((every, dir)) => {
            let k = every / dt;
            if !(every.is_finite() && k.round() >= 1.0 && (k - k.round()).abs() < 1e-6 * k) {
                anyhow::bail!(
                    "--checkpoint-every {every} s: must be a positive multiple of the step dt = {dt} s"
                );
            }
            std::fs::create_dir_all(dir).with_context(|| {
                format!("cannot create the checkpoint folder {}", dir.display())
            })?;
            Some((k.round() as u64, dir.clone()))
        }
    };
    let resume = match &restart.resume {
        None => None,
        Some(path) => Some((
            std::fs::read(path)
                .with_context(|| format!("cannot read the checkpoint {}", path.display()))?,
            path,
        )),
    };
    let channels: Vec<ChannelInfo> = co
        .channels()
        .iter()
        .map(|c| ChannelInfo::new(&c.name, &c.unit, &c.group))
        .collect();
    sink.begin(&channels)?;
    let mut values = vec![0.0; channels.len()];
    let bar = (progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(steps);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% t = {msg} s, eta {eta}",
            )
            .expect("static template"),
        );
        b
    });
    let outcome = (|| -> Result<()> {
        let first = match &resume {
            Some((bytes, path)) => {
                co.restore(bytes)
                    .with_context(|| format!("resuming from {}", path.display()))?;
                co.steps_taken() + 1
            }
            None => {
                co.initialize()?;
                co.write_channels(&mut values);
                sink.row(co.time(), &values)?;
                1
            }
        };
        if let Some(a) = audit.as_deref_mut() {
            a.record(co.time(), &co.energy()?)?;
            a.keep_row();
        }
        if checkpoint_steps.is_some() {
            // Refuse at the start, not at the first checkpoint, when a subsystem cannot say
            // what its state is (the DISCON library).
            co.checkpoint()
                .context("--checkpoint-every: this assembly cannot be checkpointed")?;
        }
        for n in first..=steps {
            co.step()?;
            if n % output_every.max(1) == 0 {
                co.write_channels(&mut values);
                sink.row(co.time(), &values)?;
            }
            if let Some(a) = audit.as_deref_mut() {
                a.record(co.time(), &co.energy()?)?;
                if n % output_every.max(1) == 0 || n == steps {
                    a.keep_row();
                }
            }
            if let Some((k, dir)) = &checkpoint_steps
                && n % k == 0
            {
                // After the row: writing channels may advance caches (wave phasors), and the
                // resumed run must continue from the state the uninterrupted one had here.
                let path = dir.join(checkpoint_name(stem, co.time()));
                write_checkpoint(co, &path)?;
            }
            if let Some(b) = &bar
                && n % 64 == 0
            {
                b.set_position(n);
                b.set_message(format!("{:.1}", co.time()));
            }
        }
        Ok(())
    })();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let finished = sink.finish();
    outcome.with_context(|| format!("run stopped after t = {:.4} s", co.time()))?;
    finished?;
    Ok(())
}
