//! The Bladed-style external controller interface (`DISCON`), as OpenFAST's ServoDyn and Bladed
//! call it.
//!
//! The library exports `void DISCON(float *avrSWAP, int *aviFAIL, const char *accINFILE,
//! const char *avcOUTNAME, char *avcMSG)`. `avrSWAP` is a single-precision array of records
//! (1-based in the Bladed documentation): the calling program writes the measurements, the
//! controller writes its demands back into the same array. `aviFAIL` returns 0 on success, > 0
//! for a warning in `avcMSG`, < 0 for a failure that stops the simulation.
//!
//! Bladed libraries (ROSCO among them) keep their state in static memory, so one loaded file is
//! one controller. To let several controllers (or successive tests) live in one process, each
//! [`DisconLibrary`] loads a private copy of the file, made beside the original so that a
//! relative `RPATH` (`$ORIGIN/...`, as in the ROSCO wheel) still resolves, and removed again as
//! soon as it is mapped. When the folder is not writable the original is loaded, and a second
//! simultaneous instance is refused with [`ControlError::LibraryInUse`]. The calls themselves
//! are serialised process-wide (the copies share one Fortran runtime, which aborts the process
//! if two of them open the same file concurrently).

use crate::ControlError;
use crate::controller::{Controller, ControllerCommands, ControllerInputs, Diagnostic};
use std::collections::HashSet;
use std::ffi::CString;
use std::os::raw::{c_char, c_float, c_int};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

type DisconFn =
    unsafe extern "C" fn(*mut c_float, *mut c_int, *const c_char, *const c_char, *mut c_char);

/// Size of the swap array passed; large enough for OpenFAST's extended interface (records
/// 1001-1018 carry the platform motion).
pub const SWAP_LEN: usize = 2000;
const MESSAGE_LEN: usize = 1024;

/// Bladed `avrSWAP` record numbers (1-based) used here.
pub mod record {
    pub const STATUS: usize = 1;
    pub const TIME: usize = 2;
    pub const DT: usize = 3;
    pub const PITCH_1: usize = 4;
    pub const MIN_PITCH: usize = 6;
    pub const MAX_PITCH: usize = 7;
    pub const PITCH_CONTROL_TYPE: usize = 10;
    pub const SHAFT_POWER: usize = 14;
    pub const ELECTRICAL_POWER: usize = 15;
    pub const GENERATOR_SPEED: usize = 20;
    pub const ROTOR_SPEED: usize = 21;
    pub const GENERATOR_TORQUE: usize = 23;
    pub const NACELLE_VANE: usize = 24;
    pub const HUB_WIND_SPEED: usize = 27;
    pub const PITCH_MODE: usize = 28;
    pub const PITCH_2: usize = 33;
    pub const PITCH_3: usize = 34;
    pub const NACELLE_HEADING: usize = 37;
    pub const DEMANDED_PITCH_1: usize = 42;
    pub const DEMANDED_PITCH_2: usize = 43;
    pub const DEMANDED_PITCH_3: usize = 44;
    pub const DEMANDED_COLLECTIVE_PITCH: usize = 45;
    pub const DEMANDED_TORQUE: usize = 47;
    pub const MESSAGE_LEN: usize = 49;
    pub const INFILE_LEN: usize = 50;
    pub const OUTNAME_LEN: usize = 51;
    pub const TOWER_TOP_FA_ACC: usize = 53;
    pub const TOWER_TOP_SS_ACC: usize = 54;
    pub const AZIMUTH: usize = 60;
    pub const NUMBER_OF_BLADES: usize = 61;
    pub const NACELLE_FA_ANGULAR_ACC: usize = 83;
    pub const SWAP_SIZE: usize = 129;
    pub const PLATFORM_PITCH_RATE: usize = 1011;
}

fn in_use() -> &'static Mutex<HashSet<PathBuf>> {
    static IN_USE: std::sync::OnceLock<Mutex<HashSet<PathBuf>>> = std::sync::OnceLock::new();
    IN_USE.get_or_init(|| Mutex::new(HashSet::new()))
}

static COPY_COUNTER: AtomicUsize = AtomicUsize::new(0);

/// Calls into controller libraries are serialised process-wide: private copies of a library
/// still share one Fortran runtime, which aborts the process when two of them open the same
/// file (the common `DISCON.IN`) at the same time.
static CALL_LOCK: Mutex<()> = Mutex::new(());

/// Settings of an external controller.
#[derive(Clone, Debug, PartialEq)]
pub struct DisconConfig {
    /// The shared library (`libdiscon.so`).
    pub library: PathBuf,
    /// Exported procedure, normally `"DISCON"`.
    pub procedure: String,
    /// The controller's input file passed as `accINFILE` (ROSCO: `DISCON.IN`).
    pub input_file: PathBuf,
    /// Root name passed as `avcOUTNAME`; ROSCO writes `<root>.RO.dbg` there.
    pub output_root: PathBuf,
    /// Controller sample period, s.
    pub dt: f64,
    /// Blade pitch limits written to records 6/7 (rad), for controllers that read them.
    pub pitch_limits: (f64, f64),
}

/// An external Bladed-style controller library.
pub struct DisconLibrary {
    config: DisconConfig,
    // Field order: the function pointer must not outlive the library.
    discon: DisconFn,
    _library: libloading::Library,
    registered: Option<PathBuf>,
    swap: Vec<f32>,
    infile: CString,
    outname: CString,
    message: Vec<u8>,
    calls: u64,
    finished: bool,
    last_warning: Option<String>,
}

// The library is only ever called through `&mut self`.
unsafe impl Send for DisconLibrary {}

impl std::fmt::Debug for DisconLibrary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DisconLibrary")
            .field("config", &self.config)
            .field("calls", &self.calls)
            .finish()
    }
}

impl DisconLibrary {
    /// Loads the library and resolves the procedure. Nothing is called yet: the first
    /// [`Controller::step`] is the initialisation call.
    pub fn load(config: DisconConfig) -> Result<Self, ControlError> {
        let path = &config.library;
        if !path.is_file() {
            return Err(ControlError::LibraryLoad {
                path: path.clone(),
                reason: "file not found".into(),
            });
        }
        if config.dt.is_nan() || config.dt <= 0.0 {
            return Err(ControlError::InvalidInput {
                signal: "sample period".into(),
                reason: format!("must be > 0, found {}", config.dt),
            });
        }
        // A Fortran controller aborts the whole process when it cannot open a file, so check
        // what can be checked here: the input file exists, the output folder exists.
        if !config.input_file.is_file() {
            return Err(ControlError::Io {
                path: config.input_file.clone(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "controller input file not found",
                ),
            });
        }
        if let Some(dir) = config
            .output_root
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
        {
            std::fs::create_dir_all(dir).map_err(|source| ControlError::Io {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        let canonical = path.canonicalize().unwrap_or_else(|_| path.clone());
        let (library, registered) = match private_copy(&canonical) {
            Some(copy) => {
                // SAFETY: loading a controller library runs its initialisers; that is the
                // contract of the Bladed interface the user asked for.
                let lib = unsafe { libloading::Library::new(&copy) };
                let _ = std::fs::remove_file(&copy);
                (
                    lib.map_err(|e| ControlError::LibraryLoad {
                        path: path.clone(),
                        reason: e.to_string(),
                    })?,
                    None,
                )
            }
            None => {
                let mut set = in_use().lock().unwrap_or_else(|e| e.into_inner());
                if !set.insert(canonical.clone()) {
                    return Err(ControlError::LibraryInUse { path: path.clone() });
                }
                drop(set);
                // SAFETY: as above.
                match unsafe { libloading::Library::new(&canonical) } {
                    Ok(lib) => (lib, Some(canonical.clone())),
                    Err(e) => {
                        in_use()
                            .lock()
                            .unwrap_or_else(|e| e.into_inner())
                            .remove(&canonical);
                        return Err(ControlError::LibraryLoad {
                            path: path.clone(),
                            reason: e.to_string(),
                        });
                    }
                }
            }
        };
        // SAFETY: the Bladed signature; a library exporting the name with another signature is
        // outside what can be checked.
        let discon: DisconFn = unsafe {
            match library.get::<DisconFn>(config.procedure.as_bytes()) {
                Ok(sym) => *sym,
                Err(e) => {
                    if let Some(r) = &registered {
                        in_use().lock().unwrap_or_else(|e| e.into_inner()).remove(r);
                    }
                    return Err(ControlError::MissingSymbol {
                        path: path.clone(),
                        symbol: config.procedure.clone(),
                        reason: e.to_string(),
                    });
                }
            }
        };
        let c_string = |p: &Path, what: &str| {
            CString::new(p.to_string_lossy().as_bytes()).map_err(|_| ControlError::InvalidInput {
                signal: what.into(),
                reason: "contains a NUL byte".into(),
            })
        };
        let infile = c_string(&config.input_file, "controller input file")?;
        let outname = c_string(&config.output_root, "controller output root")?;
        Ok(DisconLibrary {
            discon,
            _library: library,
            registered,
            swap: vec![0.0; SWAP_LEN],
            infile,
            outname,
            message: vec![0; MESSAGE_LEN + 1],
            calls: 0,
            finished: false,
            last_warning: None,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DisconConfig {
        &self.config
    }

    /// The last warning message (`aviFAIL > 0`), if any.
    pub fn last_warning(&self) -> Option<&str> {
        self.last_warning.as_deref()
    }

    /// Read access to the swap array after the last call (index = record - 1).
    pub fn swap(&self) -> &[f32] {
        &self.swap
    }

    fn set(&mut self, rec: usize, v: f64) {
        self.swap[rec - 1] = v as f32;
    }

    fn get(&self, rec: usize) -> f64 {
        f64::from(self.swap[rec - 1])
    }

    fn fill(&mut self, status: i32, u: &ControllerInputs) {
        use record::*;
        self.set(STATUS, f64::from(status));
        self.set(TIME, u.time);
        self.set(DT, self.config.dt);
        self.set(PITCH_1, u.blade_pitch[0]);
        self.set(PITCH_2, u.blade_pitch[1]);
        self.set(PITCH_3, u.blade_pitch[2]);
        self.set(MIN_PITCH, self.config.pitch_limits.0);
        self.set(MAX_PITCH, self.config.pitch_limits.1);
        self.set(PITCH_CONTROL_TYPE, 0.0);
        self.set(SHAFT_POWER, u.generator_torque * u.generator_speed);
        self.set(ELECTRICAL_POWER, u.electrical_power);
        self.set(GENERATOR_SPEED, u.generator_speed);
        self.set(ROTOR_SPEED, u.rotor_speed);
        self.set(GENERATOR_TORQUE, u.generator_torque);
        self.set(NACELLE_VANE, u.nacelle_vane);
        self.set(HUB_WIND_SPEED, u.hub_wind_speed);
        self.set(PITCH_MODE, 0.0);
        self.set(NACELLE_HEADING, u.nacelle_heading);
        self.set(MESSAGE_LEN, MESSAGE_LEN as f64);
        self.set(INFILE_LEN, self.infile.as_bytes().len() as f64);
        self.set(OUTNAME_LEN, self.outname.as_bytes().len() as f64);
        self.set(TOWER_TOP_FA_ACC, u.tower_top_fa_acceleration);
        self.set(TOWER_TOP_SS_ACC, u.tower_top_ss_acceleration);
        self.set(AZIMUTH, u.azimuth);
        self.set(NUMBER_OF_BLADES, 3.0);
        self.set(NACELLE_FA_ANGULAR_ACC, u.nacelle_fa_angular_acceleration);
        self.set(SWAP_SIZE, SWAP_LEN as f64);
        self.set(PLATFORM_PITCH_RATE, u.platform_pitch_rate);
    }

    fn call(&mut self, time: f64) -> Result<(), ControlError> {
        let mut fail: c_int = 0;
        self.message.fill(0);
        let _serial = CALL_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: the buffers have the sizes announced in records 49-51 and 129, and live for
        // the duration of the call.
        unsafe {
            (self.discon)(
                self.swap.as_mut_ptr(),
                &mut fail,
                self.infile.as_ptr(),
                self.outname.as_ptr(),
                self.message.as_mut_ptr().cast(),
            );
        }
        self.calls += 1;
        let end = self
            .message
            .iter()
            .position(|&c| c == 0)
            .unwrap_or(MESSAGE_LEN);
        let msg = String::from_utf8_lossy(&self.message[..end])
            .trim()
            .to_string();
        if fail < 0 {
            // A failed Bladed controller is in an undefined state: never call it again.
            self.finished = true;
            return Err(ControlError::ControllerFailed {
                path: self.config.library.clone(),
                time,
                status: fail,
                message: msg,
            });
        }
        self.last_warning = (fail > 0).then_some(msg);
        Ok(())
    }
}

/// Copies `lib` beside itself under a unique hidden name; `None` if that is not possible.
fn private_copy(lib: &Path) -> Option<PathBuf> {
    let dir = lib.parent()?;
    let name = lib.file_name()?.to_string_lossy();
    let n = COPY_COUNTER.fetch_add(1, Ordering::Relaxed);
    let copy = dir.join(format!(".{name}.fwt-{}-{n}", std::process::id()));
    std::fs::copy(lib, &copy).ok()?;
    Some(copy)
}

impl Controller for DisconLibrary {
    fn sample_period(&self) -> f64 {
        self.config.dt
    }

    fn step(&mut self, inputs: &ControllerInputs) -> Result<ControllerCommands, ControlError> {
        if self.finished {
            return Err(ControlError::InvalidInput {
                signal: "status".into(),
                reason: "the controller has already been finished".into(),
            });
        }
        let status = if self.calls == 0 { 0 } else { 1 };
        self.fill(status, inputs);
        self.call(inputs.time)?;
        use record::*;
        Ok(ControllerCommands {
            generator_torque: self.get(DEMANDED_TORQUE),
            blade_pitch: [
                self.get(DEMANDED_PITCH_1),
                self.get(DEMANDED_PITCH_2),
                self.get(DEMANDED_PITCH_3),
            ],
        })
    }

    fn finish(&mut self) -> Result<(), ControlError> {
        if self.finished || self.calls == 0 {
            self.finished = true;
            return Ok(());
        }
        self.finished = true;
        self.set(record::STATUS, -1.0);
        let t = self.get(record::TIME);
        self.call(t)
    }

    fn diagnostics(&self) -> Vec<Diagnostic> {
        Vec::new()
    }

    /// The library's memory is its own (Fortran module variables behind the DLL): it cannot be
    /// read or written from here.
    fn save_state(&self) -> Result<Vec<u8>, fwt_core::SubsystemError> {
        Err(fwt_core::checkpoint::unsupported(
            &self.describe(),
            "a DISCON library keeps its memory inside the library; checkpoints need the native ROSCO (`control.controller = \"native\"`)",
        ))
    }
    fn describe(&self) -> String {
        format!(
            "external library {} ({})",
            self.config.library.display(),
            self.config.input_file.display()
        )
    }
}

impl Drop for DisconLibrary {
    fn drop(&mut self) {
        let _ = self.finish();
        if let Some(r) = self.registered.take() {
            in_use()
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .remove(&r);
        }
    }
}

/// Finds the ROSCO library: `$FWT_DISCON_LIB` if set, otherwise `rosco/lib/libdiscon.so` of the
/// `rosco` Python package (installed with `pip install rosco`), located by asking `python3`
/// without importing the package. Returns the reason when it is not found.
pub fn find_rosco_library() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("FWT_DISCON_LIB") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("FWT_DISCON_LIB={} is not a file", p.display()))
        };
    }
    let script = "import importlib.util as u; s = u.find_spec('rosco'); print(s.submodule_search_locations[0] if s else '')";
    let out = std::process::Command::new("python3")
        .args(["-c", script])
        .output()
        .map_err(|e| format!("cannot run python3 to locate the rosco package: {e}"))?;
    let dir = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if dir.is_empty() {
        return Err("the rosco Python package is not installed (pip install --no-deps rosco), and FWT_DISCON_LIB is not set".into());
    }
    let lib = Path::new(&dir).join("lib").join("libdiscon.so");
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(format!("{} not found in the rosco package", lib.display()))
    }
}
