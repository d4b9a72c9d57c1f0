//! Determinism of `fwt-sim ident` (issue 19): the identified radiation model of the shipped ITI
//! case is byte-identical run to run and with 1 or 4 rayon threads (`RAYON_NUM_THREADS`). Before
//! faer's dense kernels were made sequential in `ident`, the `.ss` files of 1 and 2 threads
//! differed (fit errors in the 4th digit).

use std::path::{Path, PathBuf};
use std::process::Command;

fn ident(case: &Path, out: &Path, threads: Option<usize>) -> Vec<u8> {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fwt-sim"));
    c.arg("ident").arg(case).arg("--out").arg(out);
    match threads {
        Some(n) => c.env("RAYON_NUM_THREADS", n.to_string()),
        None => c.env_remove("RAYON_NUM_THREADS"),
    };
    let o = c.output().expect("run fwt-sim ident");
    assert!(
        o.status.success(),
        "fwt-sim ident failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read(out.join("ident_radiation.ss")).unwrap()
}

#[test]
fn the_identified_radiation_model_does_not_depend_on_the_thread_count() {
    let cases = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw_itibarge");
    let dir = std::env::temp_dir().join(format!("fwt_ident_determinism_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // the shipped case without its multi-SISO baselines (most of the time, not the model)
    let text: String = std::fs::read_to_string(cases.join("ident_radiation.toml"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("baseline_"))
        .map(|l| {
            if l.starts_with("wamit_root") {
                format!("wamit_root = \"{}\"\n", cases.join("hydro/Barge").display())
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let case = dir.join("ident_radiation.toml");
    std::fs::write(&case, text + "baseline_states_per_entry = 0\n").unwrap();
    let one = ident(&case, &dir.join("t1"), Some(1));
    let four = ident(&case, &dir.join("t4"), Some(4));
    let default = ident(&case, &dir.join("td"), None);
    let again = ident(&case, &dir.join("td2"), None);
    assert!(one.len() > 1000, "{} bytes", one.len());
    assert!(one == four, "1 and 4 threads give different models");
    assert!(
        one == default,
        "1 thread and the default pool give different models"
    );
    assert!(default == again, "two runs give different models");
    std::fs::remove_dir_all(&dir).ok();
}
