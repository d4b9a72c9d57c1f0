//! Builds the gray-box (physical-basis) LPV models of the van Daalen cylinder (thesis 4.3.2.3):
//! BEM with potential sensors at every pitch of -range..range deg every `step` deg, then for
//! each number of states of Table 4.1 the reference identification at θ_ref, T, and the fits of
//! Eq. 4.40 walking outward from θ_ref; prints the fit table and writes the JSON.
//!
//! cargo run --release -p fwt-lpv --example build_van_daalen_physical -- [step_deg=0.5] [range_deg=30] [states=8,12,16] [keep_deg=19.5] [max_kr_error=0.2] [out=cases/van_daalen/models_physical.json] [smoothness=1e-3,3e-3,3e-3 (one per states value, or one for all)]
use fwt_lpv::local::{CylinderSpec, LocalSettings};
use fwt_lpv::physical::{
    FamilySettings, FitSettings, PhysicalModels, SensorLayout, build_family, pose_responses,
    union_points,
};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or(d.to_string());
    let step: f64 = arg(1, "0.5").parse().expect("step_deg");
    let range: f64 = arg(2, "30").parse().expect("range_deg");
    let states: Vec<usize> = arg(3, "8,12,16")
        .split(',')
        .map(|s| s.parse().expect("states"))
        .collect();
    let keep: f64 = arg(4, "19.5").parse().expect("keep_deg");
    let max_kr_error: f64 = arg(5, "0.2").parse().expect("max_kr_error");
    let out = arg(6, "cases/van_daalen/models_physical.json");
    let smoothness: Vec<f64> = arg(7, "1e-3,3e-3,3e-3")
        .split(',')
        .map(|s| s.parse().expect("smoothness"))
        .collect();
    let spec = CylinderSpec::default();
    let settings = LocalSettings::van_daalen(spec.rho, spec.g);
    let count = (2.0 * range / step).round() as usize + 1;
    let pitches: Vec<f64> = (0..count)
        .map(|i| (-range + step * i as f64).to_radians())
        .collect();
    let layouts: Vec<SensorLayout> = states
        .iter()
        .map(|&n| SensorLayout::table_4_1(n).expect("layout"))
        .collect();
    let points = union_points(&layouts);
    let t0 = std::time::Instant::now();
    let responses = pose_responses(&spec, &settings, &pitches, &points).expect("BEM");
    // N4SID at θ_ref needs more frequencies than the grid has for 12 and 16 states (horizon
    // p > n with (l + 1) p <= 2 q): 240 frequencies 0.05..12 rad/s at the reference poses.
    let mut dense = settings.clone();
    dense.omegas = (1..=240).map(|k| 0.05 * k as f64).collect();
    let ref_pitches: Vec<f64> = layouts
        .iter()
        .map(|l| {
            *pitches
                .iter()
                .min_by(|a, b| {
                    (*a - l.theta_ref)
                        .abs()
                        .total_cmp(&(*b - l.theta_ref).abs())
                })
                .unwrap()
        })
        .collect();
    let ref_responses =
        pose_responses(&spec, &dense, &ref_pitches, &points).expect("BEM at the reference poses");
    let bem_seconds = t0.elapsed().as_secs_f64();
    println!(
        "BEM with {} potential sensors at {count} poses, {} frequencies, and at {} reference poses with {} frequencies: {bem_seconds:.1} s",
        points.len(),
        settings.omegas.len(),
        ref_pitches.len(),
        dense.omegas.len()
    );
    let iref = responses.len() / 2;
    println!(
        "peak |K| at {:.1} deg per sensor:",
        responses[iref].pitch.to_degrees()
    );
    for (j, p) in points.iter().enumerate() {
        let peak = responses[iref]
            .potentials
            .iter()
            .map(|v| v[j].norm())
            .fold(0.0, f64::max);
        let last = responses[iref].potentials.last().unwrap()[j];
        println!(
            "  ({:5.1}, {:5.1}) m: peak {peak:.4e}, at {:.1} rad/s {:.4e} {:+.4e}i",
            p[0],
            p[1],
            settings.omegas.last().unwrap(),
            last.re,
            last.im
        );
    }
    let kr_peak = responses[iref]
        .kr
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max);
    println!("  Kr peak {kr_peak:.4e}");
    let mut families = Vec::new();
    for (k, (layout, reference)) in layouts.iter().zip(&ref_responses).enumerate() {
        let family_settings = FamilySettings {
            fit: FitSettings {
                smoothness: smoothness[k.min(smoothness.len() - 1)],
                ..FitSettings::default()
            },
            max_kr_error,
            max_pitch: keep.to_radians(),
        };
        let f =
            build_family(layout, &responses, Some(reference), &family_settings).expect("family");
        println!(
            "n = {} (smoothness {:.0e}): theta_ref {:.1} deg, cond(T) {:.3e}, |C1 B|/|B| of the identification {:.3e}, fits {:.1} s, kept {:.1}..{:.1} deg ({} nodes)",
            f.n_states(),
            family_settings.fit.smoothness,
            layout.theta_ref.to_degrees(),
            f.t_condition,
            f.reference_c1b_ratio,
            f.fit_seconds,
            f.pitches[0].to_degrees(),
            f.pitches.last().unwrap().to_degrees(),
            f.pitches.len()
        );
        println!(
            "  pitch_deg  kr_err  fs_err  ff_err  max_re_pole  iters  rejected_unstable  kept"
        );
        for p in &f.fits {
            println!(
                "  {:6.1} {:.4} {:.4} {:.4} {:+.4} {:3} {:3} {}",
                p.pitch.to_degrees(),
                p.kr_error,
                p.free_surface_error,
                p.far_field_error,
                p.spectral_abscissa,
                p.iterations,
                p.rejected_unstable,
                p.kept
            );
        }
        families.push(f);
    }
    let models = PhysicalModels {
        description: "van Daalen cylinder gray-box models built by fwt_lpv::physical::build_family (example build_van_daalen_physical)".into(),
        spec,
        settings,
        families,
        bem_seconds,
    };
    models.save(std::path::Path::new(&out)).expect("save");
    println!(
        "wrote {out} ({} kB), total {:.1} s",
        std::fs::metadata(&out).map(|m| m.len() / 1000).unwrap_or(0),
        t0.elapsed().as_secs_f64()
    );
}
