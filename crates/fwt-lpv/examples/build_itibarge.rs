//! Builds the ITI-barge pose-grid models of thesis 4.4.1 (`fwt_lpv::barge`): the BEM pose grid
//! (cached under `target/fwt-cache/` by a content hash of geometry and settings), local 3x3
//! radiation models by N4SID, balanced realisations and the basis correction; writes the model
//! file and prints the statistics quoted in docs/lpv.md.
//!
//! Usage: build_itibarge [dxi3_m] [dxi5_deg] [out.json] [cache_dir] [--wide]
//! `--wide` adds Fb and λ∞ on the whole thesis grid (ξ3 −2..2 m every 0.1 m, ξ5 −10..10 deg
//! every 0.5 deg, 1681 poses; its BEM is cached like the model grid's).
//! defaults: 0.1 m, 0.5 deg (the thesis grid, restricted to xi3 -2..0.6 m, xi5 -8..8 deg),
//! cases/nrel5mw_itibarge/hydro/barge_lpv.json, target/fwt-cache.
use fwt_lpv::barge::{BargeModels, BargeSpec, PoseGridSettings, pose_grid_cached};
use std::path::PathBuf;

fn main() {
    let mut args: Vec<String> = std::env::args().collect();
    let wide = args.iter().any(|a| a == "--wide");
    args.retain(|a| a != "--wide");
    let dxi3: f64 = args.get(1).map_or(0.1, |a| a.parse().expect("dxi3 (m)"));
    let dxi5: f64 = args.get(2).map_or(0.5, |a| a.parse().expect("dxi5 (deg)"));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = args
        .get(3)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("cases/nrel5mw_itibarge/hydro/barge_lpv.json"));
    let cache = args
        .get(4)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/fwt-cache"));
    let spec = BargeSpec::iti_barge();
    let settings = PoseGridSettings::thesis_restricted(&spec, dxi3, dxi5);
    let poses = settings.xi3.len() * settings.xi5.len();
    if std::env::var_os("FWT_CACHE_PATH_ONLY").is_some() {
        println!(
            "{}",
            fwt_lpv::barge::cache_path(&cache, &spec, &settings)
                .unwrap()
                .display()
        );
        return;
    }
    let t = std::time::Instant::now();
    let (grid, cached) = pose_grid_cached(&spec, &settings, &cache).expect("pose grid");
    let grid_wall = t.elapsed().as_secs_f64();
    println!(
        "pose grid {} x {} = {poses} poses x {} frequencies: {} in {grid_wall:.2} s (uncached build took {:.1} s), key {}",
        settings.xi3.len(),
        settings.xi5.len(),
        settings.omegas.len(),
        if cached {
            "read from the cache"
        } else {
            "computed"
        },
        grid.build_seconds,
        grid.key
    );
    let provenance = format!(
        "cargo run --release -p fwt-lpv --example build_itibarge -- {dxi3} {dxi5}; pose grid key {} (BEM {:.1} s uncached)",
        grid.key, grid.build_seconds
    );
    let mut models = BargeModels::build(&grid, &provenance).expect("models");
    let fits: Vec<f64> = models.nodes.iter().map(|n| n.fit_error).collect();
    let mut sorted = fits.clone();
    sorted.sort_by(f64::total_cmp);
    let unstable = models
        .nodes
        .iter()
        .filter(|n| n.max_pole_real >= 0.0)
        .count();
    let worst = models
        .nodes
        .iter()
        .max_by(|a, b| a.fit_error.total_cmp(&b.fit_error))
        .unwrap();
    println!(
        "models: {:.1} s; fit error median {:.4}, max {:.4} (xi3 {} m, xi5 {:.1} deg); unstable nodes {unstable}; corrected nodes {}, ambiguous {}; min MAC {:.3}",
        models.model_seconds,
        sorted[sorted.len() / 2],
        sorted[sorted.len() - 1],
        worst.xi3,
        worst.xi5.to_degrees(),
        models.corrected_nodes,
        models.ambiguous_nodes,
        models.min_mac
    );
    let mut tf: Vec<f64> = models.nodes.iter().map(|n| n.tracked_fit_error).collect();
    tf.sort_by(f64::total_cmp);
    println!(
        "tracked models: fit error median {:.4}, max {:.4}",
        tf[tf.len() / 2],
        tf[tf.len() - 1]
    );
    let r = &models.nodes[models.reference()];
    println!(
        "equilibrium node: Fb = {:?} N/m, K0 = {:?}, lambda_inf = {:?}",
        r.buoyancy, r.stiffness, r.lambda_inf
    );
    // Held-out nodes: every interior node interpolated halfway between its two neighbours
    // along one axis, relative FRF error (scaled Kr) against the model identified at the node.
    let nx3 = models.xi3.len();
    let s5 = models.settings.pitch_scaling;
    for (label, pick) in [
        ("balanced, corrected", 0usize),
        ("raw N4SID", 1),
        ("raw real Jordan", 2),
        ("tracked (continuation, real Jordan)", 3),
    ] {
        let fam = |k: usize| -> &fwt_lpv::barge::Mimo {
            let n = &models.nodes[k];
            match pick {
                0 => &n.balanced,
                1 => &n.raw,
                2 => &n.raw_jordan,
                _ => &n.tracked,
            }
        };
        let mut errs = Vec::new();
        for k in 0..models.nodes.len() {
            let (i3, i5) = (k % nx3, k / nx3);
            for (a, b) in [
                (i3 > 0 && i3 + 1 < nx3, (k.wrapping_sub(1), k + 1)),
                (
                    i5 > 0 && i5 + 1 < models.xi5.len(),
                    (k.wrapping_sub(nx3), k + nx3),
                ),
            ]
            .iter()
            .filter(|p| p.0)
            .map(|p| p.1)
            {
                let (fa, fb) = (fam(a).flat(), fam(b).flat());
                let mid: Vec<f64> = fa.iter().zip(&fb).map(|(x, y)| 0.5 * (x + y)).collect();
                let mut m = fam(k).clone();
                let (n, _) = (m.states, 0);
                m.a = mid[..n * n].to_vec();
                m.b = mid[n * n..n * n + 3 * n].to_vec();
                m.c = mid[n * n + 3 * n..].to_vec();
                let held = m.to_model().unwrap();
                let truth = fam(k).to_model().unwrap();
                let sc = [1.0, 1.0, s5];
                let (mut num, mut den) = (0.0, 0.0);
                for &w in &models.omegas {
                    let (h, t) = (held.freq_response(w), truth.freq_response(w));
                    for i in 0..3 {
                        for j in 0..3 {
                            num += ((h[(i, j)] - t[(i, j)]) * (sc[i] * sc[j])).norm_sqr();
                            den += (t[(i, j)] * (sc[i] * sc[j])).norm_sqr();
                        }
                    }
                }
                errs.push((num / den).sqrt());
            }
        }
        errs.sort_by(f64::total_cmp);
        println!(
            "held-out halfway interpolation, {label}: median {:.4}, max {:.3}, {} of {} above 10%",
            errs[errs.len() / 2],
            errs[errs.len() - 1],
            errs.iter().filter(|e| **e > 0.1).count(),
            errs.len()
        );
    }
    if wide {
        let full = PoseGridSettings::thesis_full(&spec);
        let t = std::time::Instant::now();
        let (g, cached) = pose_grid_cached(&spec, &full, &cache).expect("full pose grid");
        println!(
            "full thesis grid {} x {} = {} poses x {} frequencies: {} in {:.2} s (uncached build took {:.1} s), key {}",
            full.xi3.len(),
            full.xi5.len(),
            g.samples.len(),
            full.omegas.len(),
            if cached {
                "read from the cache"
            } else {
                "computed"
            },
            t.elapsed().as_secs_f64(),
            g.build_seconds,
            g.key
        );
        let t = std::time::Instant::now();
        let (_, again) = pose_grid_cached(&spec, &full, &cache).expect("full pose grid");
        println!(
            "  read again: cached = {again}, {:.3} s",
            t.elapsed().as_secs_f64()
        );
        let w = fwt_lpv::barge::WideStatics::from_grid(&g).expect("wide statics");
        // The equilibrium pose is in both grids (same BEM settings): same values.
        let z = w.xi3.iter().position(|v| v.abs() < 1e-12).unwrap()
            + w.xi3.len() * w.xi5.iter().position(|v| v.abs() < 1e-12).unwrap();
        let r = &models.nodes[models.reference()];
        let scale = r.lambda_inf[2][2].abs();
        for i in 0..3 {
            assert!((w.values[z][i] - r.buoyancy[i]).abs() <= 1e-9 * r.buoyancy[1].abs());
            for j in 0..3 {
                assert!((w.values[z][3 + 3 * i + j] - r.lambda_inf[i][j]).abs() <= 1e-9 * scale);
            }
        }
        models.statics_wide = Some(w);
        models.provenance += &format!(
            "; statics on the full thesis grid, key {} (BEM {:.1} s uncached)",
            g.key, g.build_seconds
        );
    }
    models.save(&out).expect("write");
    println!("wrote {}", out.display());
}
