//! The crate graph the architecture promises (docs/architecture.md, "Crates and their
//! dependencies"): the port interface depends on nothing of ours, the coordinator only on the
//! port interface, and no domain crate on another domain crate except where the architecture
//! document says why. Read from the manifests (normal, build and dev dependencies), so a new
//! dependency edge or a new crate fails here until the document and this table agree.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Crates that model one physical or numerical domain.
const DOMAIN: &[&str] = &[
    "fwt-aero",
    "fwt-bvp2d",
    "fwt-control",
    "fwt-hydro",
    "fwt-ident",
    "fwt-lpv",
    "fwt-struct",
];

/// Domain-to-domain edges that docs/architecture.md justifies, with a phrase of that
/// justification the document must contain.
const DOCUMENTED_EDGES: &[(&str, &str, &str)] = &[
    ("fwt-lpv", "fwt-bvp2d", "LPV bodies: bvp2d pose sweeps"),
    ("fwt-lpv", "fwt-ident", "N4SID fits"),
];

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// The `fwt-*` crates a manifest names in `[dependencies]`, `[build-dependencies]` and
/// `[dev-dependencies]`.
fn fwt_dependencies(manifest: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(manifest).unwrap();
    let table: toml::Table = text.parse().unwrap();
    let mut out = BTreeSet::new();
    for section in ["dependencies", "build-dependencies", "dev-dependencies"] {
        if let Some(deps) = table.get(section).and_then(|d| d.as_table()) {
            out.extend(deps.keys().filter(|k| k.starts_with("fwt-")).cloned());
        }
    }
    out
}

#[test]
fn crate_graph_matches_the_architecture() {
    let root = workspace();
    let architecture = std::fs::read_to_string(root.join("docs/architecture.md")).unwrap();
    let mut crates: Vec<String> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| root.join("crates").join(n).join("Cargo.toml").is_file())
        .collect();
    crates.sort();
    let mut violations = Vec::new();
    for name in &crates {
        let deps = fwt_dependencies(&root.join("crates").join(name).join("Cargo.toml"));
        let allowed: Box<dyn Fn(&str) -> bool> = match name.as_str() {
            "fwt-core" => Box::new(|_| false),
            "fwt-coordinator" => Box::new(|d| d == "fwt-core"),
            // The application crate assembles everything.
            "fwt-sim" => Box::new(|d| d != "fwt-sim"),
            n if DOMAIN.contains(&n) => Box::new(move |d: &str| {
                d == "fwt-core"
                    || DOCUMENTED_EDGES
                        .iter()
                        .any(|(from, to, _)| *from == name.as_str() && *to == d)
            }),
            other => {
                violations.push(format!(
                    "crates/{other} is not classified: add it to this test and to docs/architecture.md"
                ));
                continue;
            }
        };
        for d in &deps {
            if !allowed(d) {
                violations.push(format!("{name} depends on {d}"));
            }
        }
        assert!(
            architecture.contains(name.as_str()),
            "docs/architecture.md does not mention {name}"
        );
    }
    for (from, to, phrase) in DOCUMENTED_EDGES {
        assert!(
            architecture.contains(phrase),
            "the edge {from} -> {to} is allowed because docs/architecture.md says \"{phrase}\", which it no longer does"
        );
    }
    assert!(violations.is_empty(), "crate graph: {violations:#?}");
    // The table above covers every crate the workspace builds.
    assert!(crates.len() >= DOMAIN.len() + 3, "crates found: {crates:?}");
}

/// faer is built without its rayon feature (docs/architecture.md, "Threads and bits"): with it,
/// every dense decomposition and product takes its blocking from the global thread pool, and the
/// coupled flexible turbine's results changed in the last bits with the number of cores (a 15 s
/// window of `full_14mps_steady` from one checkpoint differed between a 2-thread and a
/// sequential faer, and the sequential run was 15 % faster). Read from `Cargo.lock`, so a crate
/// that switches the feature back on anywhere in the graph fails here.
#[test]
fn faer_is_sequential_everywhere() {
    let lock = std::fs::read_to_string(workspace().join("Cargo.lock")).unwrap();
    let table: toml::Table = lock.parse().unwrap();
    let packages = table["package"].as_array().unwrap();
    let faer: Vec<_> = packages
        .iter()
        .filter(|p| p["name"].as_str() == Some("faer"))
        .collect();
    assert!(!faer.is_empty(), "faer is not in Cargo.lock");
    for p in faer {
        let deps: Vec<&str> = p
            .get("dependencies")
            .and_then(|d| d.as_array())
            .map(|d| d.iter().filter_map(|v| v.as_str()).collect())
            .unwrap_or_default();
        assert!(
            !deps.iter().any(|d| d.starts_with("rayon")),
            "faer {} is built with rayon: {deps:?}",
            p["version"]
        );
    }
}
