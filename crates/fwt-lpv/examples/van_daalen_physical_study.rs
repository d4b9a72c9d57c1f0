//! Figures of the gray-box section of docs/lpv.md: fit errors of the shipped gray-box models
//! per number of states, free roll from several angles against the nonlinear convolution
//! (NRMSE), run times, Kr at 8 deg (thesis Fig. 4.22) and the PNGs
//! docs/lpv/gray_box_from_20deg.png, docs/lpv/gray_box_kr_8deg.png.
//!
//! cargo run --release -p fwt-lpv --example van_daalen_physical_study
use fwt_core::metrics::nrmse;
use fwt_lpv::body::{RollModel, Variant, simulate};
use fwt_lpv::grid::OutOfGrid;
use fwt_lpv::models::GridModels;
use fwt_lpv::physical::{PhysicalFamily, PhysicalModels};
use plotters::prelude::*;
use std::path::Path;

mod common;
use common::plot;

fn stats(v: &[f64]) -> (f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    (s[s.len() / 2], *s.last().unwrap())
}

fn physical_model(g: &GridModels, f: &PhysicalFamily) -> RollModel {
    RollModel::physical(g, f, OutOfGrid::Clamp, 0.01, 30.0).unwrap()
}

fn main() {
    let dir = Path::new("cases/van_daalen");
    let g = GridModels::load(&dir.join("models.json")).unwrap();
    let p = PhysicalModels::load(&dir.join("models_physical.json")).unwrap();
    println!(
        "BEM with sensors {:.1} s; per family fits (s): {:?}",
        p.bem_seconds,
        p.families
            .iter()
            .map(|f| (f.n_states(), (f.fit_seconds * 10.0).round() / 10.0))
            .collect::<Vec<_>>()
    );
    println!("\n## fit errors over the kept nodes (median / max)");
    println!(
        "| n | kept | Kr | free surface | far field | dropped (Kr error > limit) | rejected unstable steps | cond(T) |"
    );
    for f in &p.families {
        let kept: Vec<_> = f.fits.iter().filter(|x| x.kept).collect();
        let (km, kx) = stats(&kept.iter().map(|x| x.kr_error).collect::<Vec<_>>());
        let (sm, sx) = stats(
            &kept
                .iter()
                .map(|x| x.free_surface_error)
                .collect::<Vec<_>>(),
        );
        let (fm, fx) = stats(&kept.iter().map(|x| x.far_field_error).collect::<Vec<_>>());
        let dropped: Vec<String> = f
            .fits
            .iter()
            .filter(|x| !x.kept && x.pitch.abs() <= 19.5f64.to_radians() + 1e-9)
            .map(|x| format!("{:.1}", x.pitch.to_degrees()))
            .collect();
        println!(
            "| {} | {:.1}..{:.1} deg ({}) | {km:.3} / {kx:.3} | {sm:.3} / {sx:.3} | {fm:.3} / {fx:.3} | {} | {} | {:.2e} |",
            f.n_states(),
            f.pitches[0].to_degrees(),
            f.pitches.last().unwrap().to_degrees(),
            f.pitches.len(),
            if dropped.is_empty() {
                "none inside ±19.5".to_string()
            } else {
                format!(
                    "{} nodes ({} .. {})",
                    dropped.len(),
                    dropped[0],
                    dropped.last().unwrap()
                )
            },
            f.fits.iter().map(|x| x.rejected_unstable).sum::<usize>(),
            f.t_condition
        );
        let worst_pole = kept
            .iter()
            .map(|x| x.spectral_abscissa)
            .fold(f64::NEG_INFINITY, f64::max);
        let all_pole = f
            .fits
            .iter()
            .map(|x| x.spectral_abscissa)
            .fold(f64::NEG_INFINITY, f64::max);
        println!(
            "   largest pole real part: kept {worst_pole:.4}, all fitted {all_pole:.4} rad/s; |C1 B|/|B| of N4SID {:.3e}",
            f.reference_c1b_ratio
        );
    }
    println!("\n## Kr at 8 deg (relative error against the BEM)");
    let i8 = g
        .pitches
        .iter()
        .position(|x| (x.to_degrees() - 8.0).abs() < 1e-6)
        .unwrap();
    let local = &g.locals[i8];
    let kr = local.radiation_response();
    let balanced = g.balanced[i8].to_model().unwrap();
    let err = |resp: &dyn Fn(f64) -> fwt_ident::C64| {
        let (mut a, mut b) = (0.0, 0.0);
        for (k, &w) in local.omegas.iter().enumerate() {
            a += (resp(w) - kr[k]).norm_sqr();
            b += kr[k].norm_sqr();
        }
        (a / b).sqrt()
    };
    println!(
        "balanced n = 4: {:.4}",
        err(&|w| balanced.freq_response(w)[(0, 0)])
    );
    let mut kr_series = vec![
        (
            local
                .omegas
                .iter()
                .zip(&kr)
                .map(|(&w, k)| (w, k.re))
                .collect(),
            BLACK,
        ),
        (
            local
                .omegas
                .iter()
                .zip(&kr)
                .map(|(&w, k)| (w, k.im))
                .collect(),
            RGBColor(120, 120, 120),
        ),
    ];
    let colours = [
        RGBColor(220, 30, 30),
        RGBColor(30, 30, 220),
        RGBColor(20, 160, 20),
    ];
    for (f, c) in p.families.iter().zip(colours) {
        if let Some(j) = f
            .pitches
            .iter()
            .position(|x| (x.to_degrees() - 8.0).abs() < 1e-6)
        {
            let m = f.optimised[j].to_model().unwrap();
            println!(
                "gray box n = {}: {:.4}",
                f.n_states(),
                err(&|w| m.freq_response(w)[(0, 0)])
            );
            let fine: Vec<f64> = (1..=600).map(|k| 0.02 * k as f64).collect();
            kr_series.push((
                fine.iter()
                    .map(|&w| (w, m.freq_response(w)[(0, 0)].re))
                    .collect(),
                c,
            ));
            kr_series.push((
                fine.iter()
                    .map(|&w| (w, m.freq_response(w)[(0, 0)].im))
                    .collect(),
                RGBColor(c.0 / 2 + 127, c.1 / 2 + 127, c.2 / 2 + 127),
            ));
        } else {
            println!("gray box n = {}: 8 deg not kept", f.n_states());
        }
    }
    std::fs::create_dir_all("docs/lpv").unwrap();
    plot(
        "docs/lpv/gray_box_kr_8deg.png",
        &kr_series,
        (0.0, 12.0),
        (-600.0, 800.0),
        (1.0, 100.0),
    );

    println!("\n## free roll against nonlinear_conv (NRMSE, 60 s, dt 0.01 s)");
    let angles = [5.0f64, 10.0, 15.0, 20.0];
    let mut header = "| variant |".to_string();
    for a in angles {
        header += &format!(" from {a} deg |");
    }
    println!("{header}");
    let refs: Vec<_> = angles
        .iter()
        .map(|a| {
            simulate(
                RollModel::new(&g, Variant::NonlinearConv, OutOfGrid::Clamp, 0.01, 30.0).unwrap(),
                a.to_radians(),
                60.0,
                &|_| 0.0,
            )
            .unwrap()
        })
        .collect();
    let mut row = "| lpv_balanced |".to_string();
    for (a, r) in angles.iter().zip(&refs) {
        let m = RollModel::new(&g, Variant::LpvBalanced, OutOfGrid::Clamp, 0.01, 30.0).unwrap();
        let t = simulate(m, a.to_radians(), 60.0, &|_| 0.0).unwrap();
        row += &format!(" {:.4} |", nrmse(&t.pitch, &r.pitch));
    }
    println!("{row}");
    let mut from20 = vec![(
        refs[3]
            .time
            .iter()
            .zip(&refs[3].pitch)
            .map(|(&t, &x)| (t, x.to_degrees()))
            .collect::<Vec<_>>(),
        BLACK,
    )];
    for (f, c) in p.families.iter().zip(colours) {
        let mut row = format!("| lpv_physical n = {} |", f.n_states());
        for (k, (a, r)) in angles.iter().zip(&refs).enumerate() {
            let m = physical_model(&g, f);
            match simulate(m, a.to_radians(), 60.0, &|_| 0.0) {
                Ok(t) => {
                    row += &format!(" {:.4} |", nrmse(&t.pitch, &r.pitch));
                    if k == 3 {
                        from20.push((
                            t.time
                                .iter()
                                .zip(&t.pitch)
                                .map(|(&t, &x)| (t, x.to_degrees()))
                                .collect(),
                            c,
                        ));
                    }
                }
                Err(e) => row += &format!(" {e} |"),
            }
        }
        println!("{row}");
    }
    plot(
        "docs/lpv/gray_box_from_20deg.png",
        &from20,
        (0.0, 60.0),
        (-20.0, 20.0),
        (5.0, 5.0),
    );

    println!("\n## run time, 60 s from 20 deg, own simulator (Heun, dt 0.01 s), median of 5");
    let time = |make: &dyn Fn() -> RollModel| {
        let mut v: Vec<f64> = (0..5)
            .map(|_| {
                let m = make();
                let t0 = std::time::Instant::now();
                let r = simulate(m, 20f64.to_radians(), 60.0, &|_| 0.0).unwrap();
                let s = t0.elapsed().as_secs_f64();
                assert!(r.pitch.len() == 6001);
                s
            })
            .collect();
        v.sort_by(f64::total_cmp);
        v[2]
    };
    let tn =
        time(&|| RollModel::new(&g, Variant::NonlinearConv, OutOfGrid::Clamp, 0.01, 30.0).unwrap());
    let tb =
        time(&|| RollModel::new(&g, Variant::LpvBalanced, OutOfGrid::Clamp, 0.01, 30.0).unwrap());
    println!(
        "nonlinear_conv {:.2} ms, lpv_balanced {:.2} ms",
        tn * 1e3,
        tb * 1e3
    );
    for f in &p.families {
        let tp = time(&|| physical_model(&g, f));
        println!(
            "lpv_physical n = {}: {:.2} ms ({:.0}x faster than nonlinear_conv)",
            f.n_states(),
            tp * 1e3,
            tn / tp
        );
    }
}
