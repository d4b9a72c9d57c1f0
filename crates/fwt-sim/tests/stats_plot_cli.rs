//! `fwt-sim stats` and `fwt-sim plot` on a short free-decay run of ours (no `../shared`): the
//! table's columns and values, the PNGs, and clear errors for bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fwt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fwt-sim"))
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn free_decay(dir: &Path) -> PathBuf {
    let case = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/nrel5mw_itibarge/free_decay_pitch4.toml");
    let o = fwt(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "--set",
        "simulation.duration=40.0",
        "--set",
        "simulation.outputs=[\"out\"]",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    dir.join("free_decay_pitch4.out")
}

#[test]
fn stats_and_plot_of_a_run() {
    let dir = std::env::temp_dir().join(format!("fwt-stats-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = free_decay(&dir);
    let o = fwt(&[
        "stats",
        out.to_str().unwrap(),
        "--wohler",
        "PtfmPitch=5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let table = std::fs::read_to_string(dir.join("free_decay_pitch4.stats.csv")).unwrap();
    let mut lines = table.lines();
    assert_eq!(lines.next(), Some("channel,unit,mean,std,min,max,del,m"));
    let pitch: Vec<&str> = table
        .lines()
        .find(|l| l.starts_with("PtfmPitch,"))
        .unwrap()
        .split(',')
        .collect();
    assert_eq!(pitch[1], "deg");
    assert_eq!(pitch[7], "5.0");
    let v: Vec<f64> = pitch[2..7].iter().map(|s| s.parse().unwrap()).collect();
    // a decay from 4 deg: the maximum is the start, the minimum the first trough, the DEL
    // (ranges up to about 7 deg over 40 s at 1 Hz, m = 5) positive and below the largest range
    assert_eq!(v[3], 4.0);
    assert!(v[2] < -1.0 && v[1] > 0.5 && v[4] > 0.0 && v[4] < v[3] - v[2]);
    assert_eq!(table.lines().count() - 1, {
        let header = std::fs::read_to_string(&out).unwrap();
        header
            .lines()
            .find(|l| l.starts_with("Time"))
            .unwrap()
            .split('\t')
            .count()
            - 1
    });

    let plots = dir.join("plots");
    let o = fwt(&[
        "plot",
        out.to_str().unwrap(),
        "PtfmPitch",
        "PtfmSurge",
        "--reference",
        out.to_str().unwrap(),
        "--out",
        plots.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for name in [
        "free_decay_pitch4_PtfmPitch.png",
        "free_decay_pitch4_PtfmSurge.png",
    ] {
        let png = std::fs::read(plots.join(name)).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}");
        assert!(png.len() > 10_000, "{name}: {} bytes", png.len());
    }

    // bad input: channel, Wöhler specification, file
    let bad = dir.join("bad.out");
    std::fs::write(&bad, "\nTime\tA\n(s)\t(-)\n0.0\t1.0\n0.05\tx\n").unwrap();
    let (out_s, plots_s, dir_s, bad_s) = (
        out.to_str().unwrap(),
        plots.to_str().unwrap(),
        dir.to_str().unwrap(),
        bad.to_str().unwrap(),
    );
    let refusals: [(&[&str], &str); 4] = [
        (
            &["plot", out_s, "NoSuchChannel", "--out", plots_s],
            "no channel `NoSuchChannel`",
        ),
        (
            &["stats", out_s, "--wohler", "PtfmPitch", "--out", dir_s],
            "expected CHANNEL=m",
        ),
        (
            &["stats", out_s, "--wohler", "Nope*=3", "--out", dir_s],
            "no channel matching `Nope*`",
        ),
        (&["stats", bad_s, "--out", dir_s], "bad.out:5:"),
    ];
    for (args, expected) in refusals {
        let o = fwt(args);
        assert!(
            !o.status.success() && text(&o).contains(expected),
            "{args:?}: {}",
            text(&o)
        );
        assert!(!text(&o).contains("panicked"), "{args:?}: {}", text(&o));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A killed run's `.outb.part` row file becomes an `.outb` through `fwt-sim recover-outb`, and
/// `fwt-sim stats` reads `.outb` files like `.out` ones (within the 16-bit packing).
#[test]
fn recover_outb_then_stats_of_the_binary_output() {
    use fwt_sim::output::{ChannelInfo, OpenFastOutbWriter, OutHeader, OutputSink};
    let dir = std::env::temp_dir().join(format!("fwt-recover-outb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("killed.outb");
    let mut w = OpenFastOutbWriter::create(&path, OutHeader::new("killed")).unwrap();
    w.begin(&[ChannelInfo::new("PtfmPitch", "deg", "platform")])
        .unwrap();
    for k in 0..=400 {
        let t = 0.05 * k as f64;
        w.row(t, &[4.0 * (0.55 * t).cos()]).unwrap();
    }
    let part = w.part_path().to_owned();
    std::mem::forget(w); // as a kill: no destructor, no finish()
    let o = fwt(&["recover-outb", part.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("(401 rows)"), "{}", text(&o));
    let o = fwt(&[
        "stats",
        path.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let table = std::fs::read_to_string(dir.join("killed.stats.csv")).unwrap();
    let pitch: Vec<f64> = table
        .lines()
        .find(|l| l.starts_with("PtfmPitch,deg,"))
        .unwrap()
        .split(',')
        .skip(2)
        .map(|s| s.parse().unwrap())
        .collect();
    assert!((pitch[3] - 4.0).abs() < 8.0 / 65535.0, "max {}", pitch[3]);
    assert!((pitch[2] + 4.0).abs() < 1e-3, "min {}", pitch[2]);
    let o = fwt(&["recover-outb", path.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(text(&o).contains("<name>.outb.part"), "{}", text(&o));
    std::fs::remove_dir_all(&dir).ok();
}
