//! OpenFAST binary output (`.outb`): the writer [`OpenFastOutbWriter`], its crash recovery
//! [`recover_outb`] and the reader [`read_openfast_outb`].
//!
//! The layout is that of OpenFAST's `WrBinFAST` / `ReadFASTbin` (`NWTC_IO.f90`): Fortran stream
//! access, little-endian, no record markers:
//!
//! | field | type | present for FileFmtID |
//! |---|---|---|
//! | `FileFmtID` | i16 | all |
//! | `ChanLen` (bytes per name and per unit) | i16 | 4 only (1-3 use 10) |
//! | `NumOutChans` (channels without `Time`) | i32 | all |
//! | `NT` (time steps) | i32 | all |
//! | `TimeScl`, `TimeOff` | 2 × f64 | 1 |
//! | `TimeOut1`, `TimeIncr` (first time, step) | 2 × f64 | 2, 3, 4 |
//! | `ColScl[NumOutChans]`, `ColOff[NumOutChans]` | 2 × f32 each | 1, 2, 4 (packed) |
//! | `LenDesc`, description | i32, LenDesc bytes | all |
//! | names, units `(deg)` (with `Time`, `(s)` first) | 2 × (NumOutChans+1) × ChanLen bytes, space-padded | all |
//! | time codes | NT × i32 | 1 |
//! | data, row after row | NT × NumOutChans × i16 (packed) or f64 (3) | all |
//!
//! Packed values are `code = NINT(clamp(REAL(ColScl·x + ColOff, 4), -32768, 32767))` with
//! `ColScl = 65535 / (max - min)` and `ColOff = -32768 - ColScl·min` per channel, and are read
//! back as `(code - ColOff) / ColScl`. Because `NT`, `ColScl` and `ColOff` depend on every row,
//! OpenFAST keeps all outputs in memory and writes the file at the end of the run; a killed
//! OpenFAST run has no `.outb` at all. This writer instead appends every row losslessly to a
//! side file `<name>.outb.part` (flushed per row, like the text writers) and builds the `.outb`
//! from it in `finish()`; after a crash, [`recover_outb`] builds it from the `.part` file.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::openfast_out::header_lines;
use super::{ChannelInfo, OutFile, OutHeader, OutputError, OutputSink, SinkState};

/// OpenFAST's binary file format identifiers (`FileFmtID_*` in `NWTC_IO.f90`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutbFileFmt {
    /// 1: the time of every row stored as a scaled i32 (resolution `(tmax - tmin) / 131071`),
    /// values packed to i16; names and units 10 bytes. For uneven output times.
    WithTime,
    /// 2: time as first time and step, values packed to i16; names and units 10 bytes
    /// (OpenFAST before v2.4).
    WithoutTime,
    /// 3: time as first time and step, values as f64 (lossless); names and units 10 bytes.
    /// What OpenFAST writes for `OutFileFmt` 4 and 5.
    NoCompressWithoutTime,
    /// 4: time as first time and step, values packed to i16; names and units as long as the
    /// longest of them. What OpenFAST v2.4 and later, including v5, write for `OutFileFmt` 2
    /// and 3; the default of [`OpenFastOutbWriter`].
    ChanLenIn,
}

impl OutbFileFmt {
    /// The `FileFmtID` written in the file's first two bytes.
    pub fn id(self) -> i16 {
        match self {
            OutbFileFmt::WithTime => 1,
            OutbFileFmt::WithoutTime => 2,
            OutbFileFmt::NoCompressWithoutTime => 3,
            OutbFileFmt::ChanLenIn => 4,
        }
    }

    pub fn from_id(id: i16) -> Option<Self> {
        match id {
            1 => Some(OutbFileFmt::WithTime),
            2 => Some(OutbFileFmt::WithoutTime),
            3 => Some(OutbFileFmt::NoCompressWithoutTime),
            4 => Some(OutbFileFmt::ChanLenIn),
            _ => None,
        }
    }

    /// Whether values are packed to i16 with a per-channel scale and offset.
    pub fn is_packed(self) -> bool {
        self != OutbFileFmt::NoCompressWithoutTime
    }

    /// The fixed width of names and units, or `None` if the file gives it (`ChanLen`).
    fn fixed_name_len(self) -> Option<usize> {
        (self != OutbFileFmt::ChanLenIn).then_some(LEGACY_NAME_LEN)
    }
}

/// The longest channel name, or unit with its parentheses, that the writer accepts: OpenFAST
/// holds names in `CHARACTER(ChanLen)` with `ChanLen = 20`, and its own reader cannot take more.
pub const OUTB_MAX_NAME_LEN: usize = 20;
/// Width of names and units in FileFmtID 1-3.
const LEGACY_NAME_LEN: usize = 10;
/// OpenFAST's reader reads at most 1024 description bytes (`MaxLenDesc`) and would then read the
/// channel names from the wrong place, so longer descriptions are cut.
const MAX_DESC_LEN: usize = 1024;
/// Output times may deviate from `first + k·step` by this fraction of the step.
const TIME_GRID_TOLERANCE: f64 = 1e-3;
/// A file without any channel but `Time` holds no data bytes to check `NT` against; beyond this
/// many rows it is refused as garbage rather than allocated.
const MAX_ROWS_WITHOUT_DATA: usize = 1_000_000;

const INT_MIN: f32 = -32768.0;
const INT_MAX: f32 = 32767.0;
const INT_RNG: f32 = INT_MAX - INT_MIN;
const INT32_MIN: f64 = -65536.0;
const INT32_MAX: f64 = 65535.0;

/// OpenFAST's per-channel slope and offset, computed as `WrBinFAST` does in its default
/// double-precision build: `max - min` in f64, rounded to f32, every further step in f32. A
/// (near-)constant channel, `|max - min| < sqrt(f32::EPSILON)`, gets the slope of that range.
pub(crate) fn pack_scale(min: f64, max: f64) -> (f32, f32) {
    let sqrt_eps = f32::EPSILON.sqrt();
    let scl = if (max - min).abs() < f64::from(sqrt_eps) {
        INT_RNG / sqrt_eps
    } else {
        INT_RNG / ((max - min) as f32)
    };
    (scl, INT_MIN - scl * (min as f32))
}

/// One packed value as `WrBinFAST` computes it: `ColScl·x + ColOff` in f64, rounded to f32,
/// clamped to the i16 range and rounded half away from zero (Fortran `NINT`). Non-finite values
/// have no code: infinities are clamped to the ends of the range, NaN is written as code 0 (the
/// middle of the channel's range; OpenFAST's result is undefined there).
pub(crate) fn pack_value(x: f64, scl: f32, off: f32) -> i16 {
    if x.is_nan() {
        return 0;
    }
    let y = (f64::from(scl) * x + f64::from(off)) as f32;
    y.clamp(INT_MIN, INT_MAX).round() as i16
}

/// A packed value read back, in f64 (OpenFAST's `(code - ColOff) / ColScl`).
pub(crate) fn unpack_value(code: i16, scl: f32, off: f32) -> f64 {
    (f64::from(code) - f64::from(off)) / f64::from(scl)
}

/// Everything an `.outb` holds, before encoding.
struct OutbContent<'a> {
    fmt: OutbFileFmt,
    description: &'a str,
    /// Names and units including `Time` / `s`; units without parentheses.
    names: &'a [String],
    units: &'a [String],
    /// `rows[i * names.len() + j]`: channel `j` (0 = time) at row `i`.
    rows: &'a [f64],
}

impl OutbContent<'_> {
    fn n_rows(&self) -> usize {
        self.rows.len() / self.names.len().max(1)
    }

    fn value(&self, row: usize, channel: usize) -> f64 {
        self.rows[row * self.names.len() + channel]
    }

    /// The `.outb` bytes for `path`, or what prevents them (an uneven time grid, a name too
    /// long).
    fn encode(&self, path: &Path) -> Result<Vec<u8>, OutputError> {
        self.encode_bytes().map_err(|e| match e {
            EncodeError::Channels(message) => OutputError::Channels {
                path: path.to_owned(),
                message,
            },
            EncodeError::OffGrid(time) => OutputError::Time {
                path: path.to_owned(),
                time,
                reason: "it is not on the even grid first time + k × step that .outb FileFmtID \
                         2-4 store (FileFmtID 1 takes uneven times)",
            },
        })
    }

    fn encode_bytes(&self) -> Result<Vec<u8>, EncodeError> {
        let n_ch = self.names.len();
        if n_ch == 0 || self.units.len() != n_ch {
            return Err(EncodeError::Channels(
                "no Time channel, or names and units differ in number".into(),
            ));
        }
        let n_out = n_ch - 1;
        let nt = self.n_rows();
        let n_out_i32 = i32::try_from(n_out).map_err(|_| format!("{n_out} channels"))?;
        let nt_i32 = i32::try_from(nt).map_err(|_| format!("{nt} time steps do not fit an i32"))?;
        let units: Vec<String> = self.units.iter().map(|u| format!("({u})")).collect();
        let mut fields = Vec::with_capacity(2 * n_ch);
        for s in self.names.iter().chain(&units) {
            fields.push(latin1_bytes(s).ok_or_else(|| {
                format!("{s:?} has characters beyond ISO 8859-1, which .outb cannot hold")
            })?);
        }
        let longest = fields.iter().map(Vec::len).max().unwrap_or(1).max(1);
        let len_name = match self.fmt.fixed_name_len() {
            Some(n) => n,
            None => longest,
        };
        if let Some(bad) = self
            .names
            .iter()
            .chain(&units)
            .find(|s| s.chars().count() > len_name)
        {
            return Err(EncodeError::Channels(format!(
                "{bad:?} is longer than the {len_name} bytes FileFmtID {} gives names and units",
                self.fmt.id()
            )));
        }
        let len_name_i16 =
            i16::try_from(len_name).map_err(|_| format!("names of {len_name} bytes"))?;

        let mut b = Vec::with_capacity(64 + n_ch * (8 + 2 * len_name) + nt * n_out * 2);
        b.extend_from_slice(&self.fmt.id().to_le_bytes());
        if self.fmt == OutbFileFmt::ChanLenIn {
            b.extend_from_slice(&len_name_i16.to_le_bytes());
        }
        b.extend_from_slice(&n_out_i32.to_le_bytes());
        b.extend_from_slice(&nt_i32.to_le_bytes());

        let mut time_codes = Vec::new();
        if self.fmt == OutbFileFmt::WithTime {
            let (scl, off) = self.time_scale();
            b.extend_from_slice(&scl.to_le_bytes());
            b.extend_from_slice(&off.to_le_bytes());
            time_codes = (0..nt)
                .map(|i| {
                    (scl * self.value(i, 0) + off)
                        .clamp(INT32_MIN, INT32_MAX)
                        .round() as i32
                })
                .collect();
        } else {
            let (t0, dt) = self.time_grid()?;
            b.extend_from_slice(&t0.to_le_bytes());
            b.extend_from_slice(&dt.to_le_bytes());
        }

        let scales: Vec<(f32, f32)> = (1..n_ch).map(|j| self.channel_scale(j)).collect();
        if self.fmt.is_packed() {
            for &(scl, _) in &scales {
                b.extend_from_slice(&scl.to_le_bytes());
            }
            for &(_, off) in &scales {
                b.extend_from_slice(&off.to_le_bytes());
            }
        }

        let description = description_bytes(self.description);
        b.extend_from_slice(&(description.len() as i32).to_le_bytes());
        b.extend_from_slice(&description);
        for s in &fields {
            b.extend_from_slice(s);
            b.resize(b.len() + len_name - s.len(), b' ');
        }

        for code in time_codes {
            b.extend_from_slice(&code.to_le_bytes());
        }
        for i in 0..nt {
            for (j, &(scl, off)) in scales.iter().enumerate() {
                let x = self.value(i, j + 1);
                if self.fmt.is_packed() {
                    b.extend_from_slice(&pack_value(x, scl, off).to_le_bytes());
                } else {
                    b.extend_from_slice(&x.to_le_bytes());
                }
            }
        }
        Ok(b)
    }

    /// Minimum and maximum over the finite values of channel `j` (OpenFAST takes all values,
    /// so that one NaN spoils its whole channel), then [`pack_scale`].
    fn channel_scale(&self, j: usize) -> (f32, f32) {
        let mut range: Option<(f64, f64)> = None;
        for i in 0..self.n_rows() {
            let x = self.value(i, j);
            if x.is_finite() {
                range = Some(range.map_or((x, x), |(lo, hi)| (lo.min(x), hi.max(x))));
            }
        }
        match range {
            Some((lo, hi)) => pack_scale(lo, hi),
            // No rows (or no finite value): any scale will do; 1 and 0 read back plainly.
            None => (1.0, 0.0),
        }
    }

    /// FileFmtID 1: the i32 time scale of `WrBinFAST` (all in f64).
    fn time_scale(&self) -> (f64, f64) {
        let times = (0..self.n_rows()).map(|i| self.value(i, 0));
        let (lo, hi) = times.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
            (lo.min(t), hi.max(t))
        });
        if !(lo.is_finite() && hi.is_finite()) || hi == lo {
            let lo = if lo.is_finite() { lo } else { 0.0 };
            return (1.0, INT32_MIN - lo);
        }
        let scl = (INT32_MAX - INT32_MIN) / (hi - lo);
        (scl, INT32_MIN - scl * lo)
    }

    /// FileFmtID 2-4: first time and step, the step fitted over the whole run (so that the
    /// rounding of one step does not accumulate), after checking that every time lies on it.
    fn time_grid(&self) -> Result<(f64, f64), EncodeError> {
        let nt = self.n_rows();
        if nt == 0 {
            return Ok((0.0, 0.0));
        }
        let t0 = self.value(0, 0);
        if nt == 1 {
            return Ok((t0, 0.0));
        }
        let dt = (self.value(nt - 1, 0) - t0) / (nt - 1) as f64;
        for i in 0..nt {
            let t = self.value(i, 0);
            let on_grid = t0 + dt * i as f64;
            if !((t - on_grid).abs() <= TIME_GRID_TOLERANCE * dt) {
                return Err(EncodeError::OffGrid(t));
            }
        }
        Ok((t0, dt))
    }
}

enum EncodeError {
    Channels(String),
    /// The time of a row off the even grid of FileFmtID 2-4.
    OffGrid(f64),
}

impl From<String> for EncodeError {
    fn from(message: String) -> Self {
        EncodeError::Channels(message)
    }
}

/// The description as stored: one byte per character (ISO 8859-1, others become `?`), at most
/// 1024 bytes.
fn description_bytes(text: &str) -> Vec<u8> {
    text.chars()
        .map(|c| u8::try_from(u32::from(c)).unwrap_or(b'?'))
        .take(MAX_DESC_LEN)
        .collect()
}

/// A name or unit as stored: one byte per character, so `None` beyond ISO 8859-1. Fortran
/// writes the bytes it has, and the readers (OpenFAST's, openfast-io, pCrunch) take one byte as
/// one character, so OpenFAST files hold for example `kN·m` as the byte 0xB7.
fn latin1_bytes(text: &str) -> Option<Vec<u8>> {
    text.chars()
        .map(|c| u8::try_from(u32::from(c)).ok())
        .collect()
}

// ------------------------------------------------------------------------------------------
// The `.outb.part` row file.

/// First bytes of a `.outb.part` file (the last is its layout version).
const PART_MAGIC: &[u8; 8] = b"FWTOUTB\x01";

/// The row file of a writer whose `.outb` is `path`: `<path>.part`.
pub fn outb_part_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".part");
    PathBuf::from(name)
}

/// `.outb.part` layout (little-endian): the magic, i16 FileFmtID to write, u32 length and bytes
/// of the description, u32 number of channels including `Time`, for each channel u32 length
/// and bytes of the name and of the unit, then one row after another of f64 values, `Time`
/// first. Only complete rows count: a row cut by a crash is dropped.
fn part_header(fmt: OutbFileFmt, description: &str, names: &[String], units: &[String]) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(PART_MAGIC);
    b.extend_from_slice(&fmt.id().to_le_bytes());
    let push_str = |b: &mut Vec<u8>, s: &str| {
        b.extend_from_slice(&(s.len() as u32).to_le_bytes());
        b.extend_from_slice(s.as_bytes());
    };
    push_str(&mut b, description);
    b.extend_from_slice(&(names.len() as u32).to_le_bytes());
    for (n, u) in names.iter().zip(units) {
        push_str(&mut b, n);
        push_str(&mut b, u);
    }
    b
}

struct PartFile {
    fmt: OutbFileFmt,
    description: String,
    names: Vec<String>,
    units: Vec<String>,
    rows: Vec<f64>,
}

fn parse_part(bytes: &[u8], path: &Path) -> Result<PartFile, OutputError> {
    let mut r = ByteReader::new(bytes, path);
    if r.take(8, "the .outb.part magic")? != PART_MAGIC {
        return Err(r.error_at(0, "not a row file of fwt-sim's .outb writer (wrong magic)"));
    }
    let id = r.i16("FileFmtID")?;
    let fmt = OutbFileFmt::from_id(id)
        .ok_or_else(|| r.error_at(8, format!("FileFmtID {id} is not 1, 2, 3 or 4")))?;
    let description = r.string_u32("the description")?;
    let n = r.u32("the number of channels")? as usize;
    if n == 0 {
        return Err(r.error_here("no channels (not even Time)"));
    }
    let mut names = Vec::new();
    let mut units = Vec::new();
    for k in 0..n {
        names.push(r.string_u32(&format!("the name of channel {}", k + 1))?);
        units.push(r.string_u32(&format!("the unit of channel {}", k + 1))?);
    }
    // Each channel took at least 8 bytes above, so `n * 8` cannot overflow here.
    let row_bytes = n * 8;
    let complete = r.remaining() / row_bytes;
    let data = r.take(complete * row_bytes, "rows")?;
    let rows = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8-byte chunk")))
        .collect();
    Ok(PartFile {
        fmt,
        description,
        names,
        units,
        rows,
    })
}

/// Builds `out` from the row file `part` (written next to it and renamed over it, so a reader
/// never sees half a file), then removes `part`. Returns the number of rows.
fn finalize(part: &Path, out: &Path) -> Result<usize, OutputError> {
    let bytes = std::fs::read(part).map_err(OutputError::io(part))?;
    let content = parse_part(&bytes, part)?;
    let outb = OutbContent {
        fmt: content.fmt,
        description: &content.description,
        names: &content.names,
        units: &content.units,
        rows: &content.rows,
    };
    let n_rows = outb.n_rows();
    let encoded = outb.encode(out)?;
    let mut tmp_name = out.as_os_str().to_owned();
    tmp_name.push(".tmp");
    let tmp = PathBuf::from(tmp_name);
    std::fs::write(&tmp, encoded).map_err(OutputError::io(&tmp))?;
    std::fs::rename(&tmp, out).map_err(OutputError::io(out))?;
    std::fs::remove_file(part).map_err(OutputError::io(part))?;
    Ok(n_rows)
}

/// Builds the `.outb` of a run that was killed (its writer never finished) from the row file it
/// left, `<name>.outb.part`, and removes that file. Returns the `.outb` path and its number of
/// rows: every row the writer had flushed, i.e. every row before the crash by default.
pub fn recover_outb(part: impl AsRef<Path>) -> Result<(PathBuf, usize), OutputError> {
    let part = part.as_ref();
    let name = part.as_os_str().to_string_lossy();
    let Some(out) = name.strip_suffix(".part") else {
        return Err(OutputError::Binary {
            path: part.to_owned(),
            offset: 0,
            message: "a row file of the .outb writer is named <name>.outb.part".into(),
        });
    };
    let out = PathBuf::from(out);
    let n = finalize(part, &out)?;
    Ok((out, n))
}

// ------------------------------------------------------------------------------------------
// The writer.

/// Writes an OpenFAST binary output, by default as OpenFAST v5 does for `OutFileFmt = 2`
/// (FileFmtID 4, values packed to 16 bits).
///
/// Crash safety: every row goes, lossless, to `<path>.part`, flushed to the operating system
/// per row (or per [`Self::with_flush_interval`] rows); `finish()` (which
/// [`crate::runner::drive`] calls also when a run fails) writes `path` from it and removes it.
/// A killed process leaves the `.part` file, from which [`recover_outb`] makes the `.outb`.
/// Dropping an unfinished writer finishes it (ignoring errors, which `finish()` would report).
pub struct OpenFastOutbWriter {
    path: PathBuf,
    part_path: PathBuf,
    header: OutHeader,
    fmt: OutbFileFmt,
    part: Option<BufWriter<File>>,
    state: SinkState,
    flush_interval: usize,
    rows_since_flush: usize,
    n_rows: u64,
    first_time: f64,
    step: f64,
    last_time: f64,
    buf: Vec<u8>,
}

impl OpenFastOutbWriter {
    /// Creates (truncates) `<path>.part` and removes a `path` left by an earlier run, so that
    /// an `.outb` next to a `.part` file is never mistaken for this run's. The parent folder
    /// must exist.
    pub fn create(path: impl AsRef<Path>, header: OutHeader) -> Result<Self, OutputError> {
        let path = path.as_ref().to_owned();
        let part_path = outb_part_path(&path);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(OutputError::Io { path, source: e });
            }
            _ => {}
        }
        let part = File::create(&part_path).map_err(OutputError::io(&part_path))?;
        Ok(Self {
            path,
            part_path,
            header,
            fmt: OutbFileFmt::ChanLenIn,
            part: Some(BufWriter::new(part)),
            state: SinkState::Created,
            flush_interval: 1,
            rows_since_flush: 0,
            n_rows: 0,
            first_time: 0.0,
            step: 0.0,
            last_time: f64::NEG_INFINITY,
            buf: Vec::new(),
        })
    }

    /// Writes another FileFmtID (before `begin`): 3 for lossless f64 values, 1 for uneven
    /// times, 2 for readers older than OpenFAST v2.4. FileFmtID 1-3 hold names and units
    /// (with parentheses) of at most 10 bytes; `begin` refuses longer ones.
    pub fn with_format(mut self, fmt: OutbFileFmt) -> Self {
        self.fmt = fmt;
        self
    }

    /// Flushes the row file only every `rows` rows (at least 1); a crash then loses up to
    /// `rows - 1` rows.
    pub fn with_flush_interval(mut self, rows: usize) -> Self {
        self.flush_interval = rows.max(1);
        self
    }

    /// The `.outb` written by `finish()`.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The row file that holds the rows until `finish()`.
    pub fn part_path(&self) -> &Path {
        &self.part_path
    }

    fn channel_error(&self, message: String) -> OutputError {
        OutputError::Channels {
            path: self.path.clone(),
            message,
        }
    }

    fn time_error(&self, time: f64, reason: &'static str) -> OutputError {
        OutputError::Time {
            path: self.path.clone(),
            time,
            reason,
        }
    }

    fn part_file(&mut self) -> Result<&mut BufWriter<File>, OutputError> {
        self.part.as_mut().ok_or_else(|| OutputError::Sequence {
            path: self.part_path.clone(),
            what: "row file already closed",
        })
    }

    fn finish_inner(&mut self) -> Result<(), OutputError> {
        let started = matches!(self.state, SinkState::Started { .. });
        if self.state == SinkState::Finished {
            return Ok(());
        }
        self.state = SinkState::Finished;
        if let Some(mut part) = self.part.take() {
            part.flush().map_err(OutputError::io(&self.part_path))?;
        }
        if !started {
            // No channels were declared: there is nothing to write an `.outb` of.
            return std::fs::remove_file(&self.part_path).map_err(OutputError::io(&self.part_path));
        }
        finalize(&self.part_path, &self.path).map(|_| ())
    }
}

impl OutputSink for OpenFastOutbWriter {
    fn begin(&mut self, channels: &[ChannelInfo]) -> Result<(), OutputError> {
        self.state.check_begin(&self.path)?;
        let width = self.fmt.fixed_name_len().unwrap_or(OUTB_MAX_NAME_LEN);
        for c in channels {
            let latin1 = |s: &str| latin1_bytes(s).is_some();
            if c.name.is_empty() || c.name.contains(char::is_whitespace) || !latin1(&c.name) {
                return Err(self.channel_error(format!(
                    "channel name {:?} is empty, contains white space or characters beyond \
                     ISO 8859-1",
                    c.name
                )));
            }
            if c.name.chars().count() > width {
                return Err(self.channel_error(format!(
                    "channel name {:?} is longer than the {width} bytes of FileFmtID {}",
                    c.name,
                    self.fmt.id()
                )));
            }
            if !latin1(&c.unit) || c.unit.contains(['\t', '\n', '(', ')']) {
                return Err(self.channel_error(format!(
                    "unit {:?} of {} has characters beyond ISO 8859-1, a tab, newline or \
                     parenthesis",
                    c.unit, c.name
                )));
            }
            if c.unit.chars().count() + 2 > width {
                return Err(self.channel_error(format!(
                    "unit \"({})\" of {} is longer than the {width} bytes of FileFmtID {}",
                    c.unit,
                    c.name,
                    self.fmt.id()
                )));
            }
        }
        // OpenFAST's description: its three header lines joined by ' ' and '; '.
        let [generator, linked, description] = header_lines(&self.header, channels);
        let description = format!("{generator} {linked}; {description}");
        let mut names = vec!["Time".to_string()];
        let mut units = vec!["s".to_string()];
        names.extend(channels.iter().map(|c| c.name.clone()));
        units.extend(channels.iter().map(|c| c.unit.clone()));
        let bytes = part_header(self.fmt, &description, &names, &units);
        let part_path = self.part_path.clone();
        let part = self.part_file()?;
        part.write_all(&bytes)
            .and_then(|()| part.flush())
            .map_err(OutputError::io(&part_path))?;
        self.state = SinkState::Started {
            n_channels: channels.len(),
        };
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        self.state.check_row(&self.path, values)?;
        if !time.is_finite() {
            return Err(self.time_error(time, "it is not finite"));
        }
        if time <= self.last_time {
            return Err(self.time_error(time, "it is not after the previous output time"));
        }
        if self.fmt != OutbFileFmt::WithTime {
            match self.n_rows {
                0 => self.first_time = time,
                1 => self.step = time - self.first_time,
                n => {
                    let on_grid = self.first_time + self.step * n as f64;
                    if (time - on_grid).abs() > TIME_GRID_TOLERANCE * self.step {
                        return Err(self.time_error(
                            time,
                            "it is not on the even grid first time + k × step that .outb \
                             FileFmtID 2-4 stores (FileFmtID 1 takes uneven times)",
                        ));
                    }
                }
            }
        }
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        buf.extend_from_slice(&time.to_le_bytes());
        for v in values {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        let flush = self.rows_since_flush + 1 >= self.flush_interval;
        let part_path = self.part_path.clone();
        let part = self.part_file()?;
        let written = part
            .write_all(&buf)
            .and_then(|()| if flush { part.flush() } else { Ok(()) });
        self.buf = buf;
        written.map_err(OutputError::io(&part_path))?;
        self.rows_since_flush = if flush { 0 } else { self.rows_since_flush + 1 };
        self.n_rows += 1;
        self.last_time = time;
        Ok(())
    }

    fn finish(&mut self) -> Result<(), OutputError> {
        self.finish_inner()
    }
}

impl Drop for OpenFastOutbWriter {
    fn drop(&mut self) {
        // An error unwinding past an unfinished writer still leaves a readable `.outb`; if even
        // that fails, the `.part` file stays for `recover_outb`.
        let _ = self.finish_inner();
    }
}

// ------------------------------------------------------------------------------------------
// The reader.

/// Reads an OpenFAST binary output (FileFmtID 1, 2, 3 or 4; OpenFAST's or ours) into the same
/// [`OutFile`] as the text reader: `header` holds the one-line description, `names` and `units`
/// start with `Time` and `s`, units lose their parentheses (a unit stored without them, such as
/// OpenFAST's `INVALID`, is kept whole, where openfast-io and pCrunch drop its first and last
/// characters). Packed values are decoded in f64 as
/// `(code - ColOff) / ColScl`; times of FileFmtID 2-4 are `TimeOut1 + k·TimeIncr`.
///
/// A truncated, over-long or malformed file is an [`OutputError::Binary`] naming the byte
/// offset and what was expected there; sizes are checked against the file length before
/// anything is allocated.
pub fn read_openfast_outb(path: impl AsRef<Path>) -> Result<OutFile, OutputError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(OutputError::io(path))?;
    parse_outb(&bytes, path)
}

fn parse_outb(bytes: &[u8], path: &Path) -> Result<OutFile, OutputError> {
    let mut r = ByteReader::new(bytes, path);
    let id = r.i16("FileFmtID")?;
    let fmt = OutbFileFmt::from_id(id).ok_or_else(|| {
        r.error_at(
            0,
            format!("FileFmtID {id} is not an OpenFAST binary output format (1, 2, 3 or 4)"),
        )
    })?;
    let len_name = match fmt.fixed_name_len() {
        Some(n) => n,
        None => {
            let at = r.pos;
            let n = r.i16("ChanLen")?;
            if n < 1 {
                return Err(r.error_at(at, format!("ChanLen {n} is not a positive length")));
            }
            n as usize
        }
    };
    let at = r.pos;
    let n_out = r.i32("NumOutChans")?;
    let n_out = usize::try_from(n_out)
        .map_err(|_| r.error_at(at, format!("NumOutChans {n_out} is negative")))?;
    let at = r.pos;
    let nt = r.i32("NT")?;
    let nt = usize::try_from(nt).map_err(|_| r.error_at(at, format!("NT {nt} is negative")))?;
    let time_a = r.f64(if fmt == OutbFileFmt::WithTime {
        "TimeScl"
    } else {
        "TimeOut1"
    })?;
    let time_b = r.f64(if fmt == OutbFileFmt::WithTime {
        "TimeOff"
    } else {
        "TimeIncr"
    })?;
    let (scl, off) = if fmt.is_packed() {
        let scl = r.f32_array(n_out, "ColScl")?;
        let off = r.f32_array(n_out, "ColOff")?;
        (scl, off)
    } else {
        (Vec::new(), Vec::new())
    };
    let at = r.pos;
    let len_desc = r.i32("LenDesc")?;
    let len_desc = usize::try_from(len_desc)
        .map_err(|_| r.error_at(at, format!("LenDesc {len_desc} is negative")))?;
    let description = latin1(r.take(len_desc, "the description")?)
        .trim()
        .to_owned();
    let n_ch = n_out + 1;
    let names_len = n_ch
        .checked_mul(len_name)
        .ok_or_else(|| r.error_here("channel-name block size overflows"))?;
    let names: Vec<String> = r
        .take(names_len, "the channel names")?
        .chunks(len_name)
        .map(|c| latin1(c).trim_matches([' ', '\0']).to_owned())
        .collect();
    let units: Vec<String> = r
        .take(names_len, "the channel units")?
        .chunks(len_name)
        .map(|c| {
            let u = latin1(c);
            let u = u.trim_matches([' ', '\0']);
            u.strip_prefix('(')
                .and_then(|u| u.strip_suffix(')'))
                .unwrap_or(u)
                .trim()
                .to_owned()
        })
        .collect();

    let value_bytes = if fmt.is_packed() { 2 } else { 8 };
    let time_bytes = if fmt == OutbFileFmt::WithTime { 4 } else { 0 };
    let need = n_out
        .checked_mul(value_bytes)
        .and_then(|b| b.checked_add(time_bytes))
        .and_then(|b| b.checked_mul(nt));
    let data_at = r.pos;
    match need {
        Some(need) if need == r.remaining() => {}
        Some(need) if need < r.remaining() => {
            return Err(r.error_at(
                data_at + need,
                format!(
                    "{} bytes after the last of NT = {nt} time steps of {n_out} channels",
                    r.remaining() - need
                ),
            ));
        }
        _ => {
            return Err(r.error_at(
                data_at,
                format!(
                    "file truncated: NT = {nt} time steps of {n_out} channels (FileFmtID {id}) \
                     need {} data bytes from here, the file has {}",
                    need.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string()),
                    r.remaining()
                ),
            ));
        }
    }
    if n_out == 0 && time_bytes == 0 && nt > MAX_ROWS_WITHOUT_DATA {
        return Err(r.error_at(
            at,
            format!("NT = {nt} time steps but no channel besides Time (refused as garbage)"),
        ));
    }

    let mut columns: Vec<Vec<f64>> = (0..n_ch).map(|_| Vec::with_capacity(nt)).collect();
    if fmt == OutbFileFmt::WithTime {
        let codes = r.take(nt * 4, "the time codes")?;
        columns[0].extend(codes.chunks_exact(4).map(|c| {
            (f64::from(i32::from_le_bytes(c.try_into().expect("4 bytes"))) - time_b) / time_a
        }));
    } else {
        columns[0].extend((0..nt).map(|i| time_a + time_b * i as f64));
    }
    let data = r.take(nt * n_out * value_bytes, "the channel data")?;
    for row in data.chunks_exact((n_out * value_bytes).max(1)) {
        for (j, v) in row.chunks_exact(value_bytes).enumerate() {
            let x = if fmt.is_packed() {
                unpack_value(i16::from_le_bytes([v[0], v[1]]), scl[j], off[j])
            } else {
                f64::from_le_bytes(v.try_into().expect("8 bytes"))
            };
            columns[j + 1].push(x);
        }
    }
    Ok(OutFile {
        path: path.to_owned(),
        header: vec![description],
        names,
        units,
        columns,
    })
}

/// Bytes as characters one to one (ISO 8859-1), as Python's readers of `.outb` decode them.
fn latin1(bytes: &[u8]) -> String {
    bytes.iter().map(|&b| b as char).collect()
}

/// Little-endian reading with an error naming the offset and the field on every shortfall.
struct ByteReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl<'a> ByteReader<'a> {
    fn new(bytes: &'a [u8], path: &'a Path) -> Self {
        Self {
            bytes,
            pos: 0,
            path,
        }
    }

    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    fn error_at(&self, offset: usize, message: impl Into<String>) -> OutputError {
        OutputError::Binary {
            path: self.path.to_owned(),
            offset: offset as u64,
            message: message.into(),
        }
    }

    fn error_here(&self, message: impl Into<String>) -> OutputError {
        self.error_at(self.pos, message)
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], OutputError> {
        if n > self.remaining() {
            return Err(self.error_here(format!(
                "file ends after {} more bytes while reading {what} ({n} bytes)",
                self.remaining()
            )));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], OutputError> {
        Ok(self.take(N, what)?.try_into().expect("N bytes"))
    }

    fn i16(&mut self, what: &str) -> Result<i16, OutputError> {
        self.array(what).map(i16::from_le_bytes)
    }

    fn i32(&mut self, what: &str) -> Result<i32, OutputError> {
        self.array(what).map(i32::from_le_bytes)
    }

    fn u32(&mut self, what: &str) -> Result<u32, OutputError> {
        self.array(what).map(u32::from_le_bytes)
    }

    fn f64(&mut self, what: &str) -> Result<f64, OutputError> {
        self.array(what).map(f64::from_le_bytes)
    }

    fn f32_array(&mut self, n: usize, what: &str) -> Result<Vec<f32>, OutputError> {
        let len = n
            .checked_mul(4)
            .ok_or_else(|| self.error_here(format!("{what}: {n} values overflow")))?;
        Ok(self
            .take(len, what)?
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect())
    }

    fn string_u32(&mut self, what: &str) -> Result<String, OutputError> {
        let at = self.pos;
        let n = self.u32(what)? as usize;
        let bytes = self.take(n, what)?;
        String::from_utf8(bytes.to_vec())
            .map_err(|_| self.error_at(at, format!("{what} is not UTF-8")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_support::scratch_dir;

    fn header() -> OutHeader {
        OutHeader {
            description: "outb test".into(),
            generator_line: Some("Predictions by test".into()),
        }
    }

    /// A deterministic pseudo-random sequence in [0, 1) (xorshift), so the tests need no crate.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Writes `rows` (time first) through the writer and returns the file.
    fn write(path: &Path, fmt: OutbFileFmt, channels: &[ChannelInfo], rows: &[Vec<f64>]) {
        let mut w = OpenFastOutbWriter::create(path, header())
            .unwrap()
            .with_format(fmt);
        w.begin(channels).unwrap();
        for r in rows {
            w.row(r[0], &r[1..]).unwrap();
        }
        w.finish().unwrap();
    }

    /// The error bound documented in docs/output-formats.md for a channel of values `xs`.
    fn packed_error_bound(xs: &[f64]) -> f64 {
        let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let range = (hi - lo).max(f64::from(f32::EPSILON.sqrt()));
        let scale = lo.abs().max(hi.abs());
        0.51 * range / 65535.0 + 4.0 * scale * f64::from(f32::EPSILON)
    }

    #[test]
    fn layout_is_that_of_wrbinfast_byte_for_byte() {
        let dir = scratch_dir("outb-layout");
        let path = dir.join("a.outb");
        write(
            &path,
            OutbFileFmt::ChanLenIn,
            &[ChannelInfo::new("A", "m", "g")],
            &[vec![0.0, 1.0], vec![0.5, 3.0]],
        );
        let bytes = std::fs::read(&path).unwrap();
        let desc =
            b"Predictions by test  linked with  g; Description from the case file: outb test";
        let mut expected = Vec::new();
        expected.extend_from_slice(&4i16.to_le_bytes()); // FileFmtID_ChanLen_In
        expected.extend_from_slice(&4i16.to_le_bytes()); // ChanLen: "Time"
        expected.extend_from_slice(&1i32.to_le_bytes()); // NumOutChans
        expected.extend_from_slice(&2i32.to_le_bytes()); // NT
        expected.extend_from_slice(&0.0f64.to_le_bytes()); // TimeOut1
        expected.extend_from_slice(&0.5f64.to_le_bytes()); // TimeIncr
        expected.extend_from_slice(&32767.5f32.to_le_bytes()); // ColScl = 65535 / 2
        expected.extend_from_slice(&(-65535.5f32).to_le_bytes()); // ColOff = -32768 - ColScl
        expected.extend_from_slice(&(desc.len() as i32).to_le_bytes());
        expected.extend_from_slice(desc);
        expected.extend_from_slice(b"TimeA   (s) (m) ");
        expected.extend_from_slice(&(-32768i16).to_le_bytes());
        expected.extend_from_slice(&32767i16.to_le_bytes());
        assert_eq!(bytes, expected);
        assert!(!outb_part_path(&path).exists());
    }

    #[test]
    fn every_format_round_trips_within_its_precision() {
        let channels = [
            ChannelInfo::new("PtfmPitch", "deg", "platform"),
            ChannelInfo::new("RootMyc1", "kN-m", "blades"),
            ChannelInfo::new("Const", "-", "x"),
        ];
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let rows: Vec<Vec<f64>> = (0..500)
            .map(|k| {
                let t = 0.05 * k as f64;
                vec![
                    t,
                    4.0 * (0.55 * t).cos() + 0.01 * rng.next(),
                    6.2e4 + 1.0e3 * (1.3 * t).sin(),
                    2.5,
                ]
            })
            .collect();
        let dir = scratch_dir("outb-roundtrip");
        for fmt in [
            OutbFileFmt::WithTime,
            OutbFileFmt::WithoutTime,
            OutbFileFmt::NoCompressWithoutTime,
            OutbFileFmt::ChanLenIn,
        ] {
            let path = dir.join(format!("f{}.outb", fmt.id()));
            write(&path, fmt, &channels, &rows);
            let out = read_openfast_outb(&path).unwrap();
            assert_eq!(out.names, ["Time", "PtfmPitch", "RootMyc1", "Const"]);
            assert_eq!(out.units, ["s", "deg", "kN-m", "-"]);
            assert_eq!(
                out.header,
                [
                    "Predictions by test  linked with  platform; blades; x; Description from the case file: outb test"
                ]
            );
            assert_eq!(out.n_rows(), 500);
            for j in 0..4 {
                let xs: Vec<f64> = rows.iter().map(|r| r[j]).collect();
                let tol = match (fmt, j) {
                    (OutbFileFmt::NoCompressWithoutTime, _) => 0.0,
                    (OutbFileFmt::WithTime, 0) => 0.51 * 24.95 / 131071.0,
                    (_, 0) => 1e-12,
                    _ => packed_error_bound(&xs),
                };
                for (i, (&x, &y)) in xs.iter().zip(&out.columns[j]).enumerate() {
                    assert!(
                        (x - y).abs() <= tol,
                        "FileFmtID {} {} row {i}: wrote {x}, read {y}, tolerance {tol}",
                        fmt.id(),
                        out.names[j]
                    );
                }
            }
        }
    }

    #[test]
    fn packing_error_stays_within_the_documented_bound() {
        // Channels with large offsets against their range, tiny and constant ranges, signs.
        let mut rng = Rng(12345);
        let mut worst = (0.0, 0.0, 0.0, 0.0, 0.0);
        for case in 0..400 {
            let centre = [0.0, 1.0, -3.0e2, 6.2e7, 1.0e-9][case % 5] * (1.0 + rng.next());
            let span = [1.0, 1e-2, 1e-6, 0.0, 1e3][(case / 5) % 5] * rng.next();
            let xs: Vec<f64> = (0..200)
                .map(|_| centre + span * (rng.next() - 0.5))
                .collect();
            let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let (scl, off) = pack_scale(lo, hi);
            let bound = packed_error_bound(&xs);
            for &x in &xs {
                let e = (unpack_value(pack_value(x, scl, off), scl, off) - x).abs();
                assert!(e <= bound, "x {x} in [{lo}, {hi}]: error {e} > {bound}");
                if e / bound > worst.0 {
                    worst = (e / bound, x, lo, hi, e);
                }
            }
        }
        println!("largest error / bound: {worst:?}");
    }

    #[test]
    fn uncompressed_format_keeps_every_bit_and_nan() {
        let dir = scratch_dir("outb-f64");
        let path = dir.join("f64.outb");
        let rows = vec![
            vec![0.0, 0.1 + 0.2, f64::NAN],
            vec![0.1, -1.0e-300, f64::INFINITY],
        ];
        write(
            &path,
            OutbFileFmt::NoCompressWithoutTime,
            &[
                ChannelInfo::new("A", "m", "g"),
                ChannelInfo::new("B", "m", "g"),
            ],
            &rows,
        );
        let out = read_openfast_outb(&path).unwrap();
        assert_eq!(out.columns[1], [0.1 + 0.2, -1.0e-300]);
        assert!(out.columns[2][0].is_nan());
        assert_eq!(out.columns[2][1], f64::INFINITY);
    }

    #[test]
    fn packed_non_finite_values_do_not_spoil_the_channel() {
        let dir = scratch_dir("outb-nan");
        let path = dir.join("nan.outb");
        let rows = vec![vec![0.0, f64::NAN], vec![1.0, 1.0], vec![2.0, 3.0]];
        write(
            &path,
            OutbFileFmt::ChanLenIn,
            &[ChannelInfo::new("A", "m", "g")],
            &rows,
        );
        let out = read_openfast_outb(&path).unwrap();
        assert!(
            (out.columns[1][0] - 2.0).abs() < 1e-4,
            "NaN as the middle code"
        );
        assert!((out.columns[1][1] - 1.0).abs() < 1e-4);
        assert!((out.columns[1][2] - 3.0).abs() < 1e-4);
    }

    #[test]
    fn truncated_and_random_files_give_errors_not_panics() {
        let dir = scratch_dir("outb-garbage");
        let path = dir.join("good.outb");
        let rows: Vec<Vec<f64>> = (0..20).map(|k| vec![0.1 * k as f64, k as f64]).collect();
        write(
            &path,
            OutbFileFmt::ChanLenIn,
            &[ChannelInfo::new("A", "m", "g")],
            &rows,
        );
        let good = std::fs::read(&path).unwrap();
        assert!(parse_outb(&good, &path).is_ok());
        for n in 0..good.len() {
            let err = parse_outb(&good[..n], &path).unwrap_err();
            assert!(matches!(err, OutputError::Binary { .. }), "{err}");
            assert!(
                err.to_string()
                    .starts_with(&format!("{}: byte ", path.display()))
            );
        }
        let mut longer = good.clone();
        longer.push(0);
        let err = parse_outb(&longer, &path).unwrap_err().to_string();
        assert!(err.contains("1 bytes after the last of NT = 20"), "{err}");
        let cut = parse_outb(&good[..good.len() - 1], &path)
            .unwrap_err()
            .to_string();
        assert!(
            cut.contains("file truncated: NT = 20 time steps of 1 channels"),
            "{cut}"
        );

        let mut rng = Rng(777);
        for k in 0..2000 {
            let len = (rng.next() * 300.0) as usize;
            let mut bytes: Vec<u8> = (0..len).map(|_| (rng.next() * 256.0) as u8).collect();
            // Half of them with a valid FileFmtID, so that the later fields are exercised too.
            if k % 2 == 0 && len >= 2 {
                bytes[0] = 1 + (k / 2 % 4) as u8;
                bytes[1] = 0;
            }
            let _ = parse_outb(&bytes, &path);
            let _ = parse_part(&bytes, &path);
        }
        // One byte changed anywhere in the good file: an error or a file, never a panic.
        for i in 0..good.len() {
            let mut b = good.clone();
            b[i] ^= 0xA5;
            let _ = parse_outb(&b, &path);
        }
    }

    #[test]
    fn a_killed_run_leaves_a_row_file_that_recovers_every_row() {
        let dir = scratch_dir("outb-crash");
        let path = dir.join("crash.outb");
        let mut w = OpenFastOutbWriter::create(&path, header()).unwrap();
        w.begin(&[ChannelInfo::new("PtfmPitch", "deg", "platform")])
            .unwrap();
        for k in 0..37 {
            w.row(0.05 * k as f64, &[k as f64]).unwrap();
        }
        let part = w.part_path().to_owned();
        // A crash runs no destructor: forgetting the writer leaves exactly what was flushed.
        std::mem::forget(w);
        assert!(!path.exists());
        // Half a row more, as a crash in the middle of a write could leave.
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&part)
            .unwrap();
        f.write_all(&[1, 2, 3, 4, 5]).unwrap();
        drop(f);
        let (recovered, n) = recover_outb(&part).unwrap();
        assert_eq!((recovered.as_path(), n), (path.as_path(), 37));
        assert!(!part.exists());
        let out = read_openfast_outb(&path).unwrap();
        assert_eq!(out.n_rows(), 37);
        assert!((out.channel("PtfmPitch").unwrap()[36] - 36.0).abs() < 36.0 / 65535.0);
        assert!((out.time()[36] - 1.8).abs() < 1e-12);
    }

    #[test]
    fn a_dropped_unfinished_writer_still_writes_the_outb() {
        let dir = scratch_dir("outb-drop");
        let path = dir.join("drop.outb");
        {
            let mut w = OpenFastOutbWriter::create(&path, header()).unwrap();
            w.begin(&[ChannelInfo::new("A", "m", "g")]).unwrap();
            w.row(0.0, &[1.0]).unwrap();
            w.row(0.1, &[2.0]).unwrap();
        }
        assert_eq!(read_openfast_outb(&path).unwrap().n_rows(), 2);
        assert!(!outb_part_path(&path).exists());
    }

    #[test]
    fn a_stale_outb_of_an_earlier_run_is_removed_at_create() {
        let dir = scratch_dir("outb-stale");
        let path = dir.join("stale.outb");
        std::fs::write(&path, b"old run").unwrap();
        let w = OpenFastOutbWriter::create(&path, header()).unwrap();
        assert!(!path.exists());
        std::mem::forget(w);
    }

    #[test]
    fn uneven_times_are_refused_except_by_fileformat_1() {
        let dir = scratch_dir("outb-uneven");
        let path = dir.join("uneven.outb");
        let mut w = OpenFastOutbWriter::create(&path, header()).unwrap();
        w.begin(&[ChannelInfo::new("A", "m", "g")]).unwrap();
        w.row(0.0, &[1.0]).unwrap();
        w.row(0.1, &[1.0]).unwrap();
        let err = w.row(0.25, &[1.0]).unwrap_err().to_string();
        assert!(err.contains("not on the even grid"), "{err}");
        let err = w.row(0.1, &[1.0]).unwrap_err().to_string();
        assert!(err.contains("not after the previous"), "{err}");
        w.finish().unwrap();
        assert_eq!(read_openfast_outb(&path).unwrap().n_rows(), 2);

        let times = [0.0, 0.1, 0.25, 1.0];
        let rows: Vec<Vec<f64>> = times.iter().map(|&t| vec![t, t]).collect();
        // A row file of uneven times relabelled FileFmtID 4: recovery refuses it by time.
        let mut w = OpenFastOutbWriter::create(&path, header())
            .unwrap()
            .with_format(OutbFileFmt::WithTime);
        w.begin(&[ChannelInfo::new("A", "m", "g")]).unwrap();
        for r in &rows {
            w.row(r[0], &r[1..]).unwrap();
        }
        let part = w.part_path().to_owned();
        std::mem::forget(w);
        let mut bytes = std::fs::read(&part).unwrap();
        bytes[8..10].copy_from_slice(&4i16.to_le_bytes());
        std::fs::write(&part, bytes).unwrap();
        let err = recover_outb(&part).unwrap_err();
        assert!(
            matches!(err, OutputError::Time { time, .. } if time == 0.1),
            "{err}"
        );
        assert!(
            part.exists(),
            "the row file stays when the .outb cannot be made"
        );

        write(
            &path,
            OutbFileFmt::WithTime,
            &[ChannelInfo::new("A", "m", "g")],
            &rows,
        );
        let out = read_openfast_outb(&path).unwrap();
        for (t, r) in times.iter().zip(out.time()) {
            assert!((t - r).abs() <= 0.51 / 131071.0, "{t} {r}");
        }
    }

    #[test]
    fn names_that_openfast_cannot_hold_are_refused() {
        let dir = scratch_dir("outb-names");
        let path = dir.join("n.outb");
        let refused = |fmt: OutbFileFmt, c: ChannelInfo| {
            let mut w = OpenFastOutbWriter::create(&path, header())
                .unwrap()
                .with_format(fmt);
            let e = w.begin(&[c]).unwrap_err();
            assert!(matches!(e, OutputError::Channels { .. }), "{e}");
            e.to_string()
        };
        let e = refused(
            OutbFileFmt::ChanLenIn,
            ChannelInfo::new("A23456789012345678901", "m", "g"),
        );
        assert!(e.contains("longer than the 20 bytes of FileFmtID 4"), "{e}");
        let e = refused(
            OutbFileFmt::WithoutTime,
            ChannelInfo::new("B1N1Alpha12", "deg", "g"),
        );
        assert!(e.contains("longer than the 10 bytes of FileFmtID 2"), "{e}");
        let e = refused(
            OutbFileFmt::NoCompressWithoutTime,
            ChannelInfo::new("A", "kg-m^2/s^2", "g"),
        );
        assert!(e.contains("unit \"(kg-m^2/s^2)\""), "{e}");
        let e = refused(
            OutbFileFmt::ChanLenIn,
            ChannelInfo::new("Winkel", "°→", "g"),
        );
        assert!(e.contains("beyond ISO 8859-1"), "{e}");
    }

    #[test]
    fn latin1_units_as_in_old_fast_files_round_trip_as_one_byte() {
        let dir = scratch_dir("outb-latin1");
        let path = dir.join("l.outb");
        let rows = vec![vec![0.0, 1.0], vec![0.1, 2.0]];
        write(
            &path,
            OutbFileFmt::WithoutTime,
            &[ChannelInfo::new("GenTq", "kN·m", "g")],
            &rows,
        );
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.windows(6).any(|w| w == b"(kN\xb7m)"));
        assert_eq!(read_openfast_outb(&path).unwrap().units, ["s", "kN·m"]);
    }

    #[test]
    fn a_run_without_rows_gives_a_file_with_no_time_steps() {
        let dir = scratch_dir("outb-empty");
        let path = dir.join("empty.outb");
        write(
            &path,
            OutbFileFmt::ChanLenIn,
            &[ChannelInfo::new("A", "m", "g")],
            &[],
        );
        let out = read_openfast_outb(&path).unwrap();
        assert_eq!(out.n_rows(), 0);
        assert_eq!(out.names, ["Time", "A"]);
    }

    #[test]
    fn sequence_errors_and_missing_files_name_the_file() {
        let dir = scratch_dir("outb-seq");
        let path = dir.join("seq.outb");
        let mut w = OpenFastOutbWriter::create(&path, header()).unwrap();
        assert!(matches!(w.row(0.0, &[]), Err(OutputError::Sequence { .. })));
        w.begin(&[ChannelInfo::new("A", "-", "g")]).unwrap();
        let err = w.row(0.0, &[1.0, 2.0]).unwrap_err();
        assert!(err.to_string().contains("seq.outb"), "{err}");
        w.finish().unwrap();
        assert!(matches!(
            w.row(0.0, &[1.0]),
            Err(OutputError::Sequence { .. })
        ));
        let err = read_openfast_outb(dir.join("none.outb")).unwrap_err();
        assert!(err.to_string().contains("none.outb"), "{err}");
        let err = recover_outb(dir.join("x.outb")).unwrap_err();
        assert!(err.to_string().contains("<name>.outb.part"), "{err}");
    }
}
