//! The OpenFAST binary output `.outb` of a real run (the ITI-barge pitch decay, 60 s, written
//! through `simulation.outputs = ["out", "outb", "csv"]`) against the `.out` and the lossless
//! `.csv` of the same run, and against independent readers:
//!
//! * `outb_of_a_run_equals_its_out_and_csv_within_the_quantisation`: our reader, every channel
//!   within half a packing step (docs/output-formats.md) of the `.csv` values;
//! * `independent_readers_read_our_outb_as_our_out`: NREL's openfast-io
//!   (`FAST_output_reader.FASTOutputFile`) and pCrunch (`OpenFASTBinary`) give the names and
//!   units of our `.out` and its values within the quantisation; openfast-io's values equal our
//!   reader's bit for bit;
//! * `openfast_written_outb_files_read_as_openfast_io_reads_them`: the `.outb` files written by
//!   OpenFAST that pCrunch ships as test data (FileFmtID 2, 3 and 4), read by our reader and by
//!   openfast-io; the packed ones (FileFmtID 2 and 4) are also re-packed by our writer and the
//!   16-bit codes compared with OpenFAST's.
//!
//! The Python tests need `python3 -m pip install openfast-io==5.0.0 pcrunch==2.1.5` (`.ci/run`
//! installs them); without them they print SKIPPED, and fail under `FWT_REQUIRE_REFERENCE=1`.
//! Run with the figures:
//!
//!     cargo test --release -p fwt-sim --test outb_readers -- --nocapture

use std::path::{Path, PathBuf};
use std::process::Command;

use fwt_core::testdata::require_or_skip;
use fwt_sim::case::Case;
use fwt_sim::output::{
    ChannelInfo, OpenFastOutbWriter, OutFile, OutHeader, OutbFileFmt, OutputSink,
    read_openfast_out, read_openfast_outb,
};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fwt-outb-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the 60 s pitch decay into `dir` and returns its `.out`, `.outb` and `.csv` paths.
fn run_decay(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let case_file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge/free_decay_pitch4.toml");
    let case = Case::load(
        &case_file,
        &[
            "simulation.duration=60".to_string(),
            r#"simulation.outputs=["out","outb","csv"]"#.to_string(),
        ],
    )
    .unwrap();
    fwt_sim::runner::run(&case, dir, false).unwrap();
    let p = |ext: &str| dir.join(format!("free_decay_pitch4.{ext}"));
    assert!(
        !p("outb.part").exists(),
        "the row file is removed by finish()"
    );
    (p("out"), p("outb"), p("csv"))
}

/// The lossless CSV: `Time [s],PtfmSurge [m],...` then numbers; columns of values.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.split(" [").next().unwrap().to_string())
        .collect();
    let mut columns = vec![Vec::new(); names.len()];
    for line in lines {
        for (j, f) in line.split(',').enumerate() {
            columns[j].push(f.parse::<f64>().unwrap());
        }
    }
    (names, columns)
}

/// Half a packing step of a channel plus the f32 rounding of OpenFAST's scale arithmetic: the
/// bound stated in docs/output-formats.md.
fn packing_bound(xs: &[f64]) -> (f64, f64) {
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let step = (hi - lo).max(f64::from(f32::EPSILON.sqrt())) / 65535.0;
    let scale = lo.abs().max(hi.abs());
    (step, 0.51 * step + 4.0 * f64::from(f32::EPSILON) * scale)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn outb_of_a_run_equals_its_out_and_csv_within_the_quantisation() {
    let dir = scratch("run");
    let (out_path, outb_path, csv_path) = run_decay(&dir);
    let out = read_openfast_out(&out_path).unwrap();
    let outb = read_openfast_outb(&outb_path).unwrap();
    let (csv_names, csv) = read_csv(&csv_path);
    assert_eq!(outb.names, out.names);
    assert_eq!(outb.units, out.units);
    assert_eq!(outb.names, csv_names);
    assert_eq!(outb.n_rows(), 1201);
    assert!(max_abs_diff(outb.time(), &csv[0]) < 1e-12);

    let (mut worst_steps, mut worst_range, mut worst_name) = (0.0f64, 0.0f64, String::new());
    assert_eq!(csv.len(), outb.names.len());
    for (j, xs) in csv.iter().enumerate().skip(1) {
        let (step, bound) = packing_bound(xs);
        let vs_csv = max_abs_diff(&outb.columns[j], xs);
        let vs_out = max_abs_diff(&outb.columns[j], &out.columns[j]);
        let scale = xs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // The `.out` itself is rounded to 8 significant digits.
        let out_rounding = 5e-8 * scale;
        assert!(
            vs_csv <= bound,
            "{}: |outb - csv| = {vs_csv} > {bound}",
            outb.names[j]
        );
        assert!(
            vs_out <= bound + out_rounding,
            "{}: |outb - out| = {vs_out} > {}",
            outb.names[j],
            bound + out_rounding
        );
        let range = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - xs.iter().copied().fold(f64::INFINITY, f64::min);
        if vs_csv / step > worst_steps {
            worst_steps = vs_csv / step;
            worst_name = outb.names[j].clone();
        }
        if range > f64::from(f32::EPSILON.sqrt()) {
            worst_range = worst_range.max(vs_csv / range);
        }
    }
    println!(
        "outb vs csv, {} channels x {} rows: largest error {worst_steps:.4} packing steps \
         ({worst_name}); {worst_range:.3e} of the channel's range where the range exceeds \
         sqrt(eps_f32)",
        outb.names.len() - 1,
        outb.n_rows()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `python3` with openfast-io and pCrunch, or a skip (a failure under FWT_REQUIRE_REFERENCE=1).
fn python_readers_ready() -> bool {
    let ok = Command::new("python3")
        .args([
            "-c",
            "import openfast_io.FAST_output_reader, pCrunch; from pCrunch import OpenFASTBinary",
        ])
        .output()
        .is_ok_and(|o| o.status.success());
    ok || require_or_skip(
        "python3 with openfast-io and pCrunch is needed \
         (python3 -m pip install openfast-io==5.0.0 pcrunch==2.1.5)",
    )
}

struct PyRead {
    reader: String,
    names: Vec<String>,
    units: Vec<String>,
    /// `columns[j][i]`, as the Python reader returned them.
    columns: Vec<Vec<f64>>,
}

fn python_read(path: &Path, readers: &[&str]) -> Vec<PyRead> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/outb_reference.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(path)
        .args(readers)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{} {}: {}",
        script.display(),
        path.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8(o.stdout).unwrap();
    let mut reads: Vec<PyRead> = Vec::new();
    let mut lines = text.lines().peekable();
    while let Some(head) = lines.next() {
        let reader = head.strip_prefix("reader ").unwrap().to_string();
        let split = |l: Option<&str>| -> Vec<String> {
            l.unwrap().split('\t').map(str::to_string).collect()
        };
        let names = split(lines.next());
        let units = split(lines.next());
        let mut columns = vec![Vec::new(); names.len()];
        while let Some(l) = lines.next_if(|l| !l.starts_with("reader ")) {
            for (j, f) in l.split('\t').enumerate() {
                columns[j].push(f.parse::<f64>().unwrap());
            }
        }
        reads.push(PyRead {
            reader,
            names,
            units,
            columns,
        });
    }
    assert_eq!(reads.len(), readers.len());
    reads
}

#[test]
fn independent_readers_read_our_outb_as_our_out() {
    if !python_readers_ready() {
        return;
    }
    let dir = scratch("python");
    let (out_path, outb_path, csv_path) = run_decay(&dir);
    let out = read_openfast_out(&out_path).unwrap();
    let ours = read_openfast_outb(&outb_path).unwrap();
    let (_, csv) = read_csv(&csv_path);
    for py in python_read(&outb_path, &["openfast_io", "pcrunch"]) {
        assert_eq!(py.names, out.names, "{}", py.reader);
        assert_eq!(py.units, out.units, "{}", py.reader);
        assert_eq!(py.columns[0].len(), out.n_rows(), "{}", py.reader);
        // pCrunch decodes in f32 ((int16 - float32) / float32): one more f32 rounding.
        let decode = if py.reader == "pcrunch" { 2.0 } else { 0.0 };
        let mut worst_steps = 0.0f64;
        let mut worst_vs_out = 0.0f64;
        assert_eq!(csv.len(), out.names.len());
        for (j, xs) in csv.iter().enumerate() {
            let scale = xs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let (step, bound) = if j == 0 {
                (1.0, 1e-9 * scale)
            } else {
                packing_bound(xs)
            };
            let bound = bound + decode * f64::from(f32::EPSILON) * scale;
            let vs_out = max_abs_diff(&py.columns[j], &out.columns[j]);
            let vs_csv = max_abs_diff(&py.columns[j], xs);
            assert!(
                vs_out <= bound + 5e-8 * scale && vs_csv <= bound,
                "{} {}: |python - out| = {vs_out}, |python - csv| = {vs_csv}, bound {bound}",
                py.reader,
                out.names[j]
            );
            if j > 0 {
                worst_steps = worst_steps.max(vs_csv / step);
                worst_vs_out = worst_vs_out.max(vs_out / step);
            }
            if py.reader == "openfast_io" {
                assert_eq!(
                    py.columns[j], ours.columns[j],
                    "openfast-io and read_openfast_outb differ in {}",
                    out.names[j]
                );
            }
        }
        println!(
            "{}: names and units equal to the .out's; values vs .csv at most {worst_steps:.4} \
             packing steps, vs .out at most {worst_vs_out:.4} packing steps{}",
            py.reader,
            if py.reader == "openfast_io" {
                "; bit-identical to read_openfast_outb"
            } else {
                ""
            }
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The `.outb` files that pCrunch ships as test data, written by OpenFAST.
fn openfast_written_files() -> Vec<PathBuf> {
    let o = Command::new("python3")
        .args([
            "-c",
            "import os, pCrunch; print(os.path.join(os.path.dirname(pCrunch.__file__), 'test', 'data'))",
        ])
        .output()
        .unwrap();
    let dir = PathBuf::from(String::from_utf8(o.stdout).unwrap().trim());
    let mut files = Vec::new();
    let mut pending = vec![dir];
    while let Some(d) = pending.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                pending.push(p);
            } else if p.extension().is_some_and(|x| x == "outb") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

/// `(ColScl, ColOff)` of each channel of a packed `.outb`, as bits.
fn scales(bytes: &[u8], fmt: OutbFileFmt, n_out: usize) -> Vec<(u32, u32)> {
    let at = if fmt == OutbFileFmt::ChanLenIn {
        28
    } else {
        26
    };
    let f = |k: usize| u32::from_le_bytes(bytes[at + 4 * k..at + 4 * k + 4].try_into().unwrap());
    (0..n_out).map(|j| (f(j), f(n_out + j))).collect()
}

/// The 16-bit codes at the end of a packed `.outb` (FileFmtID 2 or 4).
fn codes(bytes: &[u8], n: usize) -> Vec<i16> {
    bytes[bytes.len() - 2 * n..]
        .chunks_exact(2)
        .map(|c| i16::from_le_bytes([c[0], c[1]]))
        .collect()
}

#[test]
fn openfast_written_outb_files_read_as_openfast_io_reads_them() {
    if !python_readers_ready() {
        return;
    }
    let files = openfast_written_files();
    if files.len() < 3 && !require_or_skip("pCrunch's test data with OpenFAST .outb files") {
        return;
    }
    let dir = scratch("openfast");
    let mut ids = Vec::new();
    for path in &files {
        let bytes = std::fs::read(path).unwrap();
        let id = i16::from_le_bytes([bytes[0], bytes[1]]);
        ids.push(id);
        let ours: OutFile = read_openfast_outb(path).unwrap_or_else(|e| panic!("{e}"));
        let py = &python_read(path, &["openfast_io"])[0];
        let name = path.file_name().unwrap().to_string_lossy();
        assert_eq!(ours.names, py.names, "{name}");
        // A unit stored without parentheses (OpenFAST writes `INVALID` for an unknown channel)
        // is kept whole by our reader; openfast-io drops its first and last characters.
        for (a, b) in ours.units.iter().zip(&py.units) {
            let mut cut = a.chars();
            cut.next();
            cut.next_back();
            let cut: String = cut.collect();
            assert!(a == b || *b == cut, "{name}: unit {a:?}, openfast-io {b:?}");
        }
        assert_eq!(ours.units.len(), py.units.len(), "{name}");
        for j in 0..ours.names.len() {
            for (i, (a, b)) in ours.columns[j].iter().zip(&py.columns[j]).enumerate() {
                assert!(
                    a == b || (a.is_nan() && b.is_nan()),
                    "{name} {} row {i}: ours {a}, openfast-io {b}",
                    ours.names[j]
                );
            }
        }
        let fmt = OutbFileFmt::from_id(id).unwrap();
        if !fmt.is_packed() {
            println!(
                "{name} (FileFmtID {id}): {} x {} read as openfast-io reads it",
                ours.n_rows(),
                ours.names.len()
            );
            continue;
        }
        // Re-pack OpenFAST's decoded values with our writer: the same codes come back when our
        // quantisation is OpenFAST's.
        let repacked = dir.join(format!("{name}"));
        let mut w = OpenFastOutbWriter::create(&repacked, OutHeader::new("repack"))
            .unwrap()
            .with_format(fmt);
        let channels: Vec<ChannelInfo> = ours.names[1..]
            .iter()
            .zip(&ours.units[1..])
            .map(|(n, u)| ChannelInfo::new(n.as_str(), u.as_str(), "openfast"))
            .collect();
        w.begin(&channels).unwrap();
        let mut row = vec![0.0; channels.len()];
        for i in 0..ours.n_rows() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = ours.columns[j + 1][i];
            }
            w.row(ours.columns[0][i], &row).unwrap();
        }
        w.finish().unwrap();
        let n_out = channels.len();
        let mine = std::fs::read(&repacked).unwrap();
        let (theirs_scale, mine_scale) = (scales(&bytes, fmt, n_out), scales(&mine, fmt, n_out));
        let (a, b) = (
            codes(&bytes, ours.n_rows() * n_out),
            codes(&mine, ours.n_rows() * n_out),
        );
        // Where our ColScl and ColOff from the decoded values equal OpenFAST's, every code must
        // be OpenFAST's. Where they differ, OpenFAST's own extremes were not on the end codes
        // -32768 and 32767 (its f32 offset loses codes when |mean| >> range), so the original
        // range cannot be recovered from the file: those channels are only counted.
        let mut same_scale = 0;
        let mut codes_compared = 0;
        for j in 0..n_out {
            if theirs_scale[j] != mine_scale[j] {
                continue;
            }
            same_scale += 1;
            for i in 0..ours.n_rows() {
                let (x, y) = (a[i * n_out + j], b[i * n_out + j]);
                assert_eq!(
                    x, y,
                    "{name} {} row {i}: OpenFAST code {x}, ours {y}",
                    channels[j].name
                );
                codes_compared += 1;
            }
        }
        println!(
            "{name} (FileFmtID {id}): {} x {} read as openfast-io reads it; re-packed: ColScl and \
             ColOff equal OpenFAST's in {same_scale} of {n_out} channels, and there all \
             {codes_compared} codes equal OpenFAST's",
            ours.n_rows(),
            ours.names.len()
        );
        // FileFmtID 2 files come from FAST 8 / OpenFAST < 2.4, often single-precision builds
        // whose scale arithmetic differs; FileFmtID 4 files are from the double-precision
        // builds whose arithmetic the writer follows.
        assert!(
            fmt != OutbFileFmt::ChanLenIn || same_scale * 100 >= n_out * 95,
            "{name}: only {same_scale} of {n_out} scales equal"
        );
    }
    for id in [2, 3, 4] {
        assert!(ids.contains(&id), "no FileFmtID {id} file among {files:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
