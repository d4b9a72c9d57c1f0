//! A small mutation-fuzzing harness for the parsers' tests (`tests/fuzz_parsers.rs` of each crate).
//!
//! Deterministic: a fixed seed drives a SplitMix64 generator, so a run explores the same inputs in
//! the same order; the budget is a time (default 2 s per parser, `FWT_FUZZ_SECONDS` overrides) and
//! a maximum number of executions, whichever ends first. Inputs are mutations of real files
//! (truncation, byte flips, numbers replaced by NaN/inf/huge values, lines deleted, duplicated or
//! swapped, random bytes inserted), stacked 1-4 at a time, plus purely random inputs.
//!
//! [`fuzz`] runs a parser on each input and asserts, for every input:
//! - no panic (caught with `catch_unwind`; the first panicking input is written to a file and the
//!   test fails naming it and the mutation);
//! - no hang: an execution longer than [`Budget::max_case_seconds`] aborts the process with the
//!   input's file name (a watchdog thread; a hang cannot be unwound);
//! - bounded allocation: with [`CappedAllocator`] as the test binary's global allocator, a single
//!   allocation above [`ALLOCATION_CAP`] fails the run ("memory allocation failed"), and the largest
//!   request of the run is reported.

use std::alloc::{GlobalAlloc, Layout, System};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Largest single allocation [`CappedAllocator`] grants (256 MiB): no parser needs more for the
/// inputs of the harness (a few MB at most), so more means a size taken from the input unchecked.
pub const ALLOCATION_CAP: usize = 256 << 20;

static LARGEST: AtomicUsize = AtomicUsize::new(0);
/// The input being executed (scratch file and mutations), named when an allocation is refused.
static CURRENT: Mutex<String> = Mutex::new(String::new());

fn refuse(size: usize) -> *mut u8 {
    // small allocations for the message are under the cap; `try_lock` cannot deadlock
    if let Ok(c) = CURRENT.try_lock() {
        eprintln!("fuzz: allocation of {size} bytes refused (cap {ALLOCATION_CAP}); input: {c}");
    }
    std::ptr::null_mut()
}

/// The system allocator, refusing any single allocation above [`ALLOCATION_CAP`] and recording
/// the largest request. Declare it in a fuzz test binary:
/// `#[global_allocator] static A: fwt_core::fuzz::CappedAllocator = fwt_core::fuzz::CappedAllocator;`
pub struct CappedAllocator;

// SAFETY: forwards to `System`, only refusing (null) requests above the cap.
unsafe impl GlobalAlloc for CappedAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        if layout.size() > ALLOCATION_CAP {
            return refuse(layout.size());
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        if layout.size() > ALLOCATION_CAP {
            return refuse(layout.size());
        }
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        if new_size > ALLOCATION_CAP {
            return refuse(new_size);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// The largest single allocation requested so far in this process (bytes), with [`CappedAllocator`].
pub fn largest_allocation() -> usize {
    LARGEST.load(Ordering::Relaxed)
}

/// SplitMix64: small, fast, deterministic.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Replacement tokens for numbers: non-finite, huge, negative, zero, integer limits.
pub const SPECIAL_TOKENS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0",
    "-1",
    "2147483647",
    "-2147483648",
    "4294967295",
    "9223372036854775807",
    "18446744073709551615",
    "99999999999999999999",
    "1D999",
    "",
    "\"",
    "=",
    "[",
    "#",
    ",",
];

/// One mutation of `input`; returns its description.
pub fn mutate(rng: &mut Rng, input: &mut Vec<u8>) -> String {
    let len = input.len();
    match rng.below(10) {
        0 if len > 0 => {
            let at = rng.below(len);
            input.truncate(at);
            format!("truncate at {at}")
        }
        1 if len > 0 => {
            let at = rng.below(len);
            let bit = rng.below(8);
            input[at] ^= 1 << bit;
            format!("flip bit {bit} of byte {at}")
        }
        2 if len > 0 => {
            let at = rng.below(len);
            input[at] = rng.next_u64() as u8;
            format!("random byte at {at}")
        }
        3 | 4 => {
            // replace a number-like token by a special one
            let starts: Vec<usize> = (0..len)
                .filter(|&i| {
                    (input[i].is_ascii_digit() || input[i] == b'-')
                        && (i == 0 || !input[i - 1].is_ascii_alphanumeric() && input[i - 1] != b'.')
                })
                .collect();
            if starts.is_empty() {
                return mutate(rng, input);
            }
            let s = *rng.pick(&starts);
            let mut e = s + 1;
            while e < len && (input[e].is_ascii_alphanumeric() || b".+-".contains(&input[e])) {
                e += 1;
            }
            let tok = *rng.pick(SPECIAL_TOKENS);
            input.splice(s..e, tok.bytes());
            format!("number at {s} -> `{tok}`")
        }
        5 | 6 => {
            let lines = line_spans(input);
            if lines.is_empty() {
                return mutate(rng, input);
            }
            let (a, b) = *rng.pick(&lines);
            match rng.below(3) {
                0 => {
                    input.drain(a..b);
                    format!("delete line at byte {a}")
                }
                1 => {
                    let copy = input[a..b].to_vec();
                    input.splice(a..a, copy);
                    format!("duplicate line at byte {a}")
                }
                _ => {
                    let (c, d) = *rng.pick(&lines);
                    if c == a {
                        return format!("swap line at byte {a} with itself");
                    }
                    let (x, y) = if a < c {
                        ((a, b), (c, d))
                    } else {
                        ((c, d), (a, b))
                    };
                    let first = input[x.0..x.1].to_vec();
                    let second = input[y.0..y.1].to_vec();
                    input.splice(y.0..y.1, first);
                    input.splice(x.0..x.1, second);
                    format!("swap lines at bytes {} and {}", x.0, y.0)
                }
            }
        }
        7 => {
            let at = rng.below(len + 1);
            let n = 1 + rng.below(16);
            let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
            input.splice(at..at, bytes);
            format!("insert {n} random bytes at {at}")
        }
        8 => {
            let at = rng.below(len + 1);
            let tok = *rng.pick(SPECIAL_TOKENS);
            input.splice(at..at, format!(" {tok} ").into_bytes());
            format!("insert `{tok}` at {at}")
        }
        _ => {
            // repeat a random chunk many times (long lines, many rows)
            if len == 0 {
                return mutate(rng, input);
            }
            let a = rng.below(len);
            let b = (a + 1 + rng.below(64)).min(len);
            let chunk = input[a..b].to_vec();
            let times = 1 + rng.below(200);
            for _ in 0..times {
                input.splice(b..b, chunk.iter().copied());
            }
            format!("repeat bytes {a}..{b} x{times}")
        }
    }
}

fn line_spans(input: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = 0;
    for (i, &c) in input.iter().enumerate() {
        if c == b'\n' {
            spans.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < input.len() {
        spans.push((start, input.len()));
    }
    spans
}

/// Budget of one parser's fuzz run.
#[derive(Clone, Debug)]
pub struct Budget {
    /// Wall time (s); `FWT_FUZZ_SECONDS` overrides the default 2 s.
    pub seconds: f64,
    /// At most this many executions.
    pub max_cases: usize,
    /// An execution longer than this aborts the run as a hang (s).
    pub max_case_seconds: f64,
    pub seed: u64,
}

impl Default for Budget {
    fn default() -> Self {
        let seconds = std::env::var("FWT_FUZZ_SECONDS")
            .ok()
            .and_then(|s| s.parse().ok())
            .filter(|s: &f64| s.is_finite() && *s >= 0.0)
            .unwrap_or(2.0);
        Self {
            seconds,
            max_cases: 1_000_000,
            max_case_seconds: 20.0,
            seed: 0x1919_F022,
        }
    }
}

/// What a fuzz run did.
#[derive(Clone, Debug)]
pub struct Report {
    pub name: String,
    pub executions: usize,
    /// Executions on which the parser returned `Ok`.
    pub accepted: usize,
    pub seconds: f64,
    /// The first panicking input: (file written, mutations, panic message).
    pub crash: Option<(PathBuf, String, String)>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "fuzz {}: {} executions in {:.2} s ({} accepted), largest allocation {} bytes, {}",
            self.name,
            self.executions,
            self.seconds,
            self.accepted,
            largest_allocation(),
            match &self.crash {
                None => "no crash".to_string(),
                Some((p, m, e)) => format!("CRASH on {} ({m}): {e}", p.display()),
            }
        )
    }
}

/// Fuzzes `parse` (which returns whether the input was accepted) with mutations of `seeds` for the
/// budget; panics (fails the test) on the first crash, naming the saved input. `name` labels the
/// report and the saved files (`<tmp>/fwt_fuzz/<name>_<n>`). Every execution gets the same input
/// bytes and a scratch file path with extension `ext` holding them (for path-based readers).
pub fn fuzz(
    name: &str,
    ext: &str,
    seeds: &[Vec<u8>],
    budget: &Budget,
    parse: impl Fn(&[u8], &Path) -> bool,
) -> Report {
    assert!(!seeds.is_empty(), "fuzz {name}: no seed inputs");
    let dir = scratch_root().join(format!("fwt_fuzz_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder of the fuzz run");
    let scratch = dir.join(format!("{name}.{ext}"));
    let mut rng = Rng::new(budget.seed ^ fnv(name));
    let start = Instant::now();
    // Watchdog: the current case and when it started; aborts on a hang.
    let started_ms = Arc::new(AtomicU64::new(0));
    let running = Arc::new(AtomicBool::new(false));
    let done = Arc::new(AtomicBool::new(false));
    let current = Arc::new(Mutex::new(String::new()));
    let watchdog = {
        let (started_ms, running, done, current) = (
            started_ms.clone(),
            running.clone(),
            done.clone(),
            current.clone(),
        );
        let limit = Duration::from_secs_f64(budget.max_case_seconds);
        let scratch = scratch.clone();
        let name = name.to_string();
        std::thread::spawn(move || {
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(50));
                if running.load(Ordering::Relaxed) {
                    let t = Duration::from_millis(start.elapsed().as_millis() as u64)
                        .saturating_sub(Duration::from_millis(started_ms.load(Ordering::Relaxed)));
                    if t > limit {
                        let hang = scratch.with_extension("hang");
                        let _ = std::fs::copy(&scratch, &hang);
                        eprintln!(
                            "fuzz {name}: HANG, one execution ran {:.1} s; input {} ({})",
                            t.as_secs_f64(),
                            hang.display(),
                            current.lock().map(|c| c.clone()).unwrap_or_default()
                        );
                        std::process::abort();
                    }
                }
            }
        })
    };
    let mut report = Report {
        name: name.to_string(),
        executions: 0,
        accepted: 0,
        seconds: 0.0,
        crash: None,
    };
    let mut input = Vec::new();
    while report.executions < budget.max_cases
        && (report.executions < seeds.len() || start.elapsed().as_secs_f64() < budget.seconds)
    {
        let k = report.executions;
        let how;
        if k < seeds.len() {
            // every seed once unchanged: they must parse without panicking too
            input.clone_from(&seeds[k]);
            how = format!("seed {k} unchanged");
        } else if rng.below(20) == 0 {
            let n = rng.below(512);
            input = (0..n)
                .map(|_| {
                    if rng.below(2) == 0 {
                        *rng.pick(b"0123456789.-+eE \n\t,#=[]\"abcNnI")
                    } else {
                        rng.next_u64() as u8
                    }
                })
                .collect();
            how = format!("{n} random bytes");
        } else {
            let s = rng.below(seeds.len());
            input.clone_from(&seeds[s]);
            let n = 1 + rng.below(4);
            let steps: Vec<String> = (0..n).map(|_| mutate(&mut rng, &mut input)).collect();
            how = format!("seed {s}: {}", steps.join("; "));
        }
        if write_fresh(&scratch, &input).is_err() {
            break;
        }
        if let Ok(mut c) = current.lock() {
            c.clone_from(&how);
        }
        if let Ok(mut c) = CURRENT.lock() {
            *c = format!("fuzz {name}, {} ({how})", scratch.display());
        }
        started_ms.store(start.elapsed().as_millis() as u64, Ordering::Relaxed);
        running.store(true, Ordering::Relaxed);
        let r = catch_unwind(AssertUnwindSafe(|| parse(&input, &scratch)));
        running.store(false, Ordering::Relaxed);
        report.executions += 1;
        match r {
            Ok(true) => report.accepted += 1,
            Ok(false) => {}
            Err(e) => {
                let msg = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                let saved = dir.join(format!("{name}_crash_{k}.{ext}"));
                let _ = std::fs::write(&saved, &input);
                report.crash = Some((saved, how, msg));
                break;
            }
        }
    }
    done.store(true, Ordering::Relaxed);
    let _ = watchdog.join();
    report.seconds = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&scratch);
    println!("{report}");
    assert!(report.crash.is_none(), "{report}");
    report
}

/// Where scratch inputs go: `/dev/shm` when it exists (memory), else the temporary folder.
pub fn scratch_root() -> PathBuf {
    let shm = Path::new("/dev/shm");
    if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    }
}

/// Writes `bytes` to a new file at `path` (the old one removed first: overwriting, i.e.
/// truncating, an existing file costs milliseconds on some file systems, creating one does not).
pub fn write_fresh(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let _ = std::fs::remove_file(path);
    std::fs::write(path, bytes)
}

fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The first `n` lines of `bytes` (a small seed from a large file, for more executions).
pub fn head_lines(bytes: &[u8], n: usize) -> Vec<u8> {
    let mut count = 0;
    for (i, &c) in bytes.iter().enumerate() {
        if c == b'\n' {
            count += 1;
            if count == n {
                return bytes[..=i].to_vec();
            }
        }
    }
    bytes.to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutations_are_deterministic_and_change_the_input() {
        let seed = b"1.0 2 3 4.5e1\nx = 7\n[a]\n".to_vec();
        let run = || {
            let mut rng = Rng::new(42);
            (0..200)
                .map(|_| {
                    let mut v = seed.clone();
                    let how = mutate(&mut rng, &mut v);
                    (v, how)
                })
                .collect::<Vec<_>>()
        };
        let (a, b) = (run(), run());
        assert_eq!(a, b);
        assert!(a.iter().filter(|(v, _)| *v != seed).count() > 150);
    }

    #[test]
    fn a_panicking_parser_is_reported_with_its_input() {
        let budget = Budget {
            seconds: 0.2,
            ..Budget::default()
        };
        let r = catch_unwind(|| {
            fuzz(
                "selftest",
                "txt",
                &[b"1 2 3\n".to_vec()],
                &budget,
                |b, _| {
                    assert!(!b.windows(3).any(|w| w == b"NaN"), "found NaN");
                    true
                },
            )
        });
        let msg = r.expect_err("the harness must fail on a panic");
        let msg = msg.downcast_ref::<String>().cloned().unwrap_or_default();
        assert!(msg.contains("CRASH") && msg.contains("found NaN"), "{msg}");
    }
}
