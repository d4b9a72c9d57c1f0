//! `[waves]` and `[[hydro.drag_members]]` problems are refused naming the file and the key
//! (components-file problems also the file, line and column), before anything runs.

use std::path::{Path, PathBuf};

use fwt_sim::case::Case;

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/nrel5mw_itibarge")
}

/// The Hs 2 m case in a scratch folder (absolute paths), its `[waves]` replaced by `waves`,
/// with a components file `sea.csv` of the given text.
fn scratch(test: &str, waves: &str, csv: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fwt-waves-case-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(cases_dir().join("wave_excitation_hs2.toml")).unwrap();
    let (head, _) = text.split_once("[waves]").unwrap();
    let head = head
        .replace(
            "file = \"structure.toml\"",
            &format!("file = {:?}", cases_dir().join("structure.toml")),
        )
        .replace(
            "potential_file = \"hydro/Barge\"",
            &format!("potential_file = {:?}", cases_dir().join("hydro/Barge")),
        );
    std::fs::write(dir.join("sea.csv"), csv).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(&path, format!("{head}[waves]\n{waves}\n")).unwrap();
    path
}

const CSV: &str = "# N = 400\nindex,k_rad_per_m,omega_rad_s,direction_deg,ReDFT_m,ImDFT_m\n\
10,1.0E-02,3.0E-01,0.0,2.0,-1.0\n11,1.2E-02,3.3E-01,0.0,0.5,0.25\n";

fn error(test: &str, waves: &str, csv: &str, overrides: &[&str]) -> String {
    let path = scratch(test, waves, csv);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    match Case::load(&path, &o) {
        Ok(_) => panic!("{test}: accepted"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.starts_with(&path.display().to_string()), "{test}: {s}");
            s
        }
    }
}

#[test]
fn wave_and_drag_keys_are_checked() {
    // shipped in the repository: a missing database is a failure, not a skip (issue 19)
    assert!(
        cases_dir().join("hydro/Barge.3").is_file(),
        "the barge database is shipped in cases/nrel5mw_itibarge/hydro"
    );
    // A good components case and a good synthesis case load.
    Case::load(&scratch("ok1", "components = \"sea.csv\"", CSV), &[]).unwrap();
    Case::load(
        &scratch("ok2", "hs = 2.0\ntp = \"10 s\"\nseed = 3", CSV),
        &[],
    )
    .unwrap();

    let e = error("mixed", "components = \"sea.csv\"\nhs = 2.0", CSV, &[]);
    assert!(
        e.contains(": waves.hs: does not apply with waves.components"),
        "{e}"
    );
    let e = error("no_tp", "hs = 2.0", CSV, &[]);
    assert!(e.contains(": waves.tp: missing"), "{e}");
    let e = error("gamma", "hs = 2.0\ntp = 10.0\ngamma = 0.5", CSV, &[]);
    assert!(e.contains(": waves.gamma: must be >= 1"), "{e}");
    let e = error(
        "band",
        "hs = 2.0\ntp = 10.0\nomega_min = 3.0\nomega_max = 2.0",
        CSV,
        &[],
    );
    assert!(e.contains(": waves.omega_max:"), "{e}");
    let e = error("unit", "hs = \"2 s\"\ntp = 10.0", CSV, &[]);
    assert!(e.contains(": waves.hs:"), "{e}");
    let e = error("missing_file", "components = \"none.csv\"", CSV, &[]);
    assert!(
        e.contains(": waves.components: file") && e.contains("not found"),
        "{e}"
    );
    let bad = CSV.replace("0.5,0.25", "0.5,x");
    let e = error("bad_csv", "components = \"sea.csv\"", &bad, &[]);
    assert!(
        e.contains("sea.csv:4: column 6 (`ImDFT_m`): `x` is not a number"),
        "{e}"
    );
    let e = error(
        "heading",
        "components = \"sea.csv\"\nheading = 30.0",
        CSV,
        &[],
    );
    assert!(
        e.contains(": waves.heading: 30.000 deg differs from the direction 0.000 deg"),
        "{e}"
    );
    let e = error(
        "model",
        "hs = 2.0\ntp = 10.0\nexcitation = \"magic\"",
        CSV,
        &[],
    );
    assert!(
        e.contains(": waves.excitation: unknown model `magic`"),
        "{e}"
    );
    let e = error(
        "ss_file",
        "hs = 2.0\ntp = 10.0\nexcitation = \"state_space\"",
        CSV,
        &[],
    );
    assert!(e.contains(": waves.excitation_file: missing"), "{e}");
    let ss = cases_dir().join("hydro/Barge.ssexctn");
    if ss.is_file() {
        let waves = format!(
            "hs = 2.0\ntp = 10.0\nheading = 90.0\nexcitation = \"state_space\"\nexcitation_file = {ss:?}"
        );
        let e = error("ss_heading", &waves, CSV, &[]);
        assert!(e.contains("identified for waves towards 0.000 deg"), "{e}");
    }
    let e = error("unknown", "hs = 2.0\ntp = 10.0\nheight = 3.0", CSV, &[]);
    assert!(e.contains("height"), "{e}");
    // [waves] without [hydro].
    let path = scratch("no_hydro", "hs = 2.0\ntp = 10.0", CSV);
    let text = std::fs::read_to_string(&path).unwrap();
    let start = text.find("[hydro]").unwrap();
    let end = text.find("[waves]").unwrap();
    std::fs::write(&path, format!("{}{}", &text[..start], &text[end..])).unwrap();
    let e = Case::load(&path, &[]).unwrap_err().to_string();
    assert!(e.contains(": waves: [waves] needs [hydro]"), "{e}");
    // Drag members.
    for (test, from, to, key) in [
        (
            "diameter",
            "diameter = 45.1352",
            "diameter = -1.0",
            "hydro.drag_members[0].diameter",
        ),
        (
            "cd",
            "cd_transverse = 1.0",
            "cd_transverse = -1.0",
            "hydro.drag_members[0].cd_transverse",
        ),
        (
            "strips",
            "strips = 8",
            "strips = 0",
            "hydro.drag_members[0].strips",
        ),
        (
            "length",
            "end = [0.0, 0.0, 0.0]",
            "end = [0.0, 0.0, -4.0]",
            "hydro.drag_members[0].end",
        ),
        (
            "seabed",
            "start = [0.0, 0.0, -4.0]",
            "start = [0.0, 0.0, -200.0]",
            "hydro.drag_members[0].start",
        ),
    ] {
        let path = scratch(test, "hs = 2.0\ntp = 10.0", CSV);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains(from), "{from}");
        std::fs::write(&path, text.replace(from, to)).unwrap();
        let e = Case::load(&path, &[]).unwrap_err().to_string();
        assert!(e.contains(&format!(": {key}:")), "{test}: {e}");
    }
}
