//! Builds the ITI-barge gray-box (physical basis) LPV radiation models of thesis 4.4.1.3
//! (`fwt_lpv::barge_physical`): the BEM pose grid with 12 potential sensors (cached under
//! `target/fwt-cache/` by a content hash, like `build_itibarge`'s), the reference pose at
//! 240 frequencies, N4SID reference model, T, the constrained per-node fits with continuation;
//! writes the model file and prints the statistics quoted in docs/hydro.md.
//!
//! Usage: build_itibarge_physical [dxi3_m] [dxi5_deg] [out.json] [cache_dir] [--probe]
//! defaults: 0.2 m, 1 deg (the grid of barge_lpv.json),
//! cases/nrel5mw_itibarge/hydro/barge_lpv_physical.json, target/fwt-cache.
//! `--probe`: time one pose of the BEM, the reference identification and the reference fit,
//! then stop. Environment: FWT_GRAY_BETA (smoothness β, default 0), FWT_GRAY_ITER
//! (iterations per node, default 60).
use fwt_lpv::barge::{BargeSpec, lambda_inf, pose_grid_cached};
use fwt_lpv::barge_physical::{
    BargePhysicalModels, FAR_FIELD_X, GridFamilySettings, augmented, build_family, pose_at,
    sensor_grid_settings, thesis_layout,
};
use std::path::PathBuf;

fn main() {
    let mut args: Vec<String> = std::env::args().collect();
    let probe = args.iter().any(|a| a == "--probe");
    args.retain(|a| a != "--probe");
    let dxi3: f64 = args.get(1).map_or(0.2, |a| a.parse().expect("dxi3 (m)"));
    let dxi5: f64 = args.get(2).map_or(1.0, |a| a.parse().expect("dxi5 (deg)"));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = args
        .get(3)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("cases/nrel5mw_itibarge/hydro/barge_lpv_physical.json"));
    let cache = args
        .get(4)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/fwt-cache"));
    let spec = BargeSpec::iti_barge();
    let layout = thesis_layout(FAR_FIELD_X);
    let settings = sensor_grid_settings(&spec, dxi3, dxi5, &layout);
    let mut fam = GridFamilySettings::thesis();
    if let Ok(b) = std::env::var("FWT_GRAY_BETA") {
        fam.fit.smoothness = b.parse().expect("FWT_GRAY_BETA");
    }
    if let Ok(b) = std::env::var("FWT_GRAY_MARGIN") {
        fam.fit.stability_margin = b.parse().expect("FWT_GRAY_MARGIN");
    }
    if let Ok(b) = std::env::var("FWT_GRAY_ITER") {
        fam.fit.max_iterations = b.parse().expect("FWT_GRAY_ITER");
    }
    let total = std::time::Instant::now();
    if probe {
        let t = std::time::Instant::now();
        let s0 = pose_at(&spec, &settings, 0.0, 0.0, &settings.omegas).expect("BEM");
        println!(
            "one pose, {} frequencies, {} sensors: {:.2} s",
            settings.omegas.len(),
            settings.sensors.len(),
            t.elapsed().as_secs_f64()
        );
        let t = std::time::Instant::now();
        let sr = pose_at(
            &spec,
            &settings,
            fam.reference[0],
            fam.reference[1],
            &settings.omegas,
        )
        .expect("BEM");
        let rr = pose_at(
            &spec,
            &settings,
            fam.reference[0],
            fam.reference[1],
            &fam.reference_omegas,
        )
        .expect("BEM");
        println!(
            "reference pose at 60 + 240 frequencies: {:.2} s",
            t.elapsed().as_secs_f64()
        );
        let linf = lambda_inf(&sr, &settings);
        let data = augmented(
            &rr,
            &settings.sensors,
            &layout,
            &fam.reference_omegas,
            &linf,
        )
        .expect("augmented");
        let t = std::time::Instant::now();
        let rm = fwt_lpv::physical::reference_model_with_decay(
            &layout,
            &fam.reference_omegas,
            &data,
            Some(2.0 * fam.fit.stability_margin),
        )
        .expect("reference");
        println!(
            "reference N4SID + T: {:.2} s, cond(T) {:.3e}, |C1 B|/|B| {:.3}, spectral abscissa {:.4}",
            t.elapsed().as_secs_f64(),
            rm.t_condition,
            rm.c1b_ratio,
            rm.physical.spectral_abscissa().unwrap()
        );
        let d60 = augmented(&sr, &settings.sensors, &layout, &settings.omegas, &linf).unwrap();
        if std::env::var_os("FWT_GRAY_DUMP").is_some() {
            for k in [0usize, 1, 3, 7, 15, 29, 59] {
                let row: Vec<String> = d60[k]
                    .iter()
                    .map(|z| format!("{:.2e}/{:.0}", z.norm(), z.arg().to_degrees()))
                    .collect();
                println!("w {:.2}: {}", settings.omegas[k], row.join(" "));
            }
        }
        let e0 =
            fwt_lpv::physical::fit_errors(&layout, &rm.physical, &settings.omegas, &d60).unwrap();
        println!("errors of the N4SID model on the grid frequencies (Kr, fs, ff): {e0:?}");
        let ev = rm.physical.a.eigenvalues().unwrap();
        let mut ev: Vec<_> = ev.iter().map(|z| (z.re, z.im)).collect();
        ev.sort_by(|a, b| b.0.total_cmp(&a.0));
        println!("reference poles: {ev:.4?}");
        let t = std::time::Instant::now();
        let (m, f) =
            fwt_lpv::physical::fit_pose(&layout, &settings.omegas, &d60, &rm.physical, &fam.fit)
                .expect("fit");
        println!(
            "reference fit: {:.2} s, {} iterations, {} unstable rejected, errors Kr {:.4} fs {:.4} ff {:.4}, abscissa {:.4}",
            t.elapsed().as_secs_f64(),
            f.iterations,
            f.rejected_unstable,
            f.kr_error,
            f.free_surface_error,
            f.far_field_error,
            f.spectral_abscissa
        );
        let d0 = augmented(
            &s0,
            &settings.sensors,
            &layout,
            &settings.omegas,
            &lambda_inf(&s0, &settings),
        )
        .unwrap();
        let t = std::time::Instant::now();
        let (_, f) =
            fwt_lpv::physical::fit_pose(&layout, &settings.omegas, &d0, &m, &fam.fit).expect("fit");
        println!(
            "neighbour fit (0, 0 deg, from 3 deg): {:.2} s, {} iterations, errors Kr {:.4} fs {:.4} ff {:.4}",
            t.elapsed().as_secs_f64(),
            f.iterations,
            f.kr_error,
            f.free_surface_error,
            f.far_field_error
        );
        return;
    }
    let t = std::time::Instant::now();
    let (grid, cached) = pose_grid_cached(&spec, &settings, &cache).expect("pose grid");
    println!(
        "pose grid {} x {} with {} sensors: {} in {:.1} s (uncached build took {:.1} s), key {}",
        settings.xi3.len(),
        settings.xi5.len(),
        settings.sensors.len(),
        if cached {
            "read from the cache"
        } else {
            "computed"
        },
        t.elapsed().as_secs_f64(),
        grid.build_seconds,
        grid.key
    );
    let t = std::time::Instant::now();
    let reference = pose_at(
        &spec,
        &settings,
        fam.reference[0],
        fam.reference[1],
        &fam.reference_omegas,
    )
    .expect("reference BEM");
    let ref_seconds = t.elapsed().as_secs_f64();
    let family = build_family(&layout, &grid, &reference, &fam).expect("family");
    let fits = &family.fits;
    let stat = |v: Vec<f64>| {
        let mut v = v;
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[v.len() - 1])
    };
    let kept: Vec<_> = fits.iter().filter(|f| f.kept).collect();
    let (km, kx) = stat(kept.iter().map(|f| f.kr_error).collect());
    let (am, ax) = stat(fits.iter().map(|f| f.kr_error).collect());
    let (fm, fx) = stat(kept.iter().map(|f| f.free_surface_error).collect());
    let (gm, gx) = stat(kept.iter().map(|f| f.far_field_error).collect());
    let worst = fits
        .iter()
        .max_by(|a, b| a.kr_error.total_cmp(&b.kr_error))
        .unwrap();
    println!(
        "reference: cond(T) {:.3e}, |C1 B|/|B| {:.3}; fits {:.1} s (reference BEM {ref_seconds:.1} s)",
        family.t_condition, family.reference_c1b_ratio, family.fit_seconds
    );
    println!(
        "kept xi3 {:.2}..{:.2} m, xi5 {:.1}..{:.1} deg ({} of {} nodes)",
        family.xi3[0],
        family.xi3[family.xi3.len() - 1],
        family.xi5[0].to_degrees(),
        family.xi5[family.xi5.len() - 1].to_degrees(),
        kept.len(),
        fits.len()
    );
    println!(
        "Kr error kept median {km:.4} max {kx:.4}; all nodes median {am:.4} max {ax:.4} (worst at xi3 {} m, xi5 {:.1} deg)",
        worst.xi3,
        worst.xi5.to_degrees()
    );
    println!(
        "free-surface error kept median {fm:.4} max {fx:.4}; far-field median {gm:.4} max {gx:.4}"
    );
    println!(
        "largest pole real part (kept) {:.4}; unstable steps rejected {}; iterations median {}",
        kept.iter()
            .map(|f| f.spectral_abscissa)
            .fold(f64::NEG_INFINITY, f64::max),
        fits.iter().map(|f| f.rejected_unstable).sum::<usize>(),
        {
            let mut it: Vec<usize> = fits.iter().map(|f| f.iterations).collect();
            it.sort();
            it[it.len() / 2]
        }
    );
    let provenance = format!(
        "cargo run --release -p fwt-lpv --example build_itibarge_physical -- {dxi3} {dxi5}; pose grid key {} (BEM with sensors {:.1} s uncached), beta {}, {} iterations per node; whole build {:.1} s",
        grid.key,
        grid.build_seconds,
        fam.fit.smoothness,
        fam.fit.max_iterations,
        total.elapsed().as_secs_f64()
    );
    let models = BargePhysicalModels {
        description: format!(
            "ITI barge 2D section {} m x {} m, gray-box LPV radiation on the physical basis (thesis 4.4.1.3), {} states, 3 inputs",
            spec.width,
            spec.height,
            family.n_states()
        ),
        provenance,
        grid_key: grid.key.clone(),
        spec: spec.clone(),
        settings: settings.clone(),
        family,
        bem_seconds: grid.build_seconds,
    };
    models.save(&out).expect("save");
    println!(
        "wrote {} ({:.1} s in all)",
        out.display(),
        total.elapsed().as_secs_f64()
    );
}
