//! Draws the pitching-platform case against AeroDyn: `docs/aero_pitching_platform.png` (Cl-alpha
//! hysteresis loop of the section at 30.75 m span, rotor torque, axial induction and separation
//! state over time). Our series is the coordinator's run of the case (`fwt-sim run
//! cases/nrel5mw/pitching_platform_run.toml`, which `cargo xtask validate` writes to
//! `target/validation/pitching_platform_run/`), not the stand-alone RK4 driver: time-domain
//! results in docs/ come from the one coordinator.
//!
//! `cargo run --release -p fwt-aero --example pitching_platform_figure [OURS_OUT] [REFERENCE_OUT_GZ] [PNG]`

use std::path::PathBuf;

use plotters::prelude::*;

/// Names and rows of a reference output, read by the project's one `.out` reader.
fn read_out(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let out = fwt_core::openfast_out::read_openfast_out(path).expect("reference output");
    let rows = (0..out.n_rows())
        .map(|i| out.columns.iter().map(|c| c[i]).collect())
        .collect();
    (out.names, rows)
}

fn register_font(root: &std::path::Path) -> bool {
    for p in [
        root.join("xtask/assets/DejaVuSans.ttf"),
        PathBuf::from("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"),
    ] {
        if let Ok(bytes) = std::fs::read(&p) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return true;
            }
        }
    }
    false
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut args = std::env::args().skip(1);
    let ours_path = args.next().map(PathBuf::from).unwrap_or_else(|| {
        root_dir.join("target/validation/pitching_platform_run/pitching_platform_run.out")
    });
    let reference = args.next().map(PathBuf::from).unwrap_or_else(|| {
        root_dir.join(
            "../shared/reference/openfast/aero_pitching_platform/aero_pitching_platform.out.gz",
        )
    });
    let png = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root_dir.join("docs/aero_pitching_platform.png"));
    let ours = fwt_core::openfast_out::read_openfast_out(&ours_path).map_err(|e| {
        format!("{e} (write it with `cargo xtask validate --case pitching_platform_run`)")
    })?;
    let ours_column = |n: &str| ours.channel(n).map(<[f64]>::to_vec);
    let (names, rows) = read_out(&reference);
    let col = |n: &str| -> Vec<f64> {
        let j = names.iter().position(|x| x == n).unwrap();
        rows.iter().map(|r| r[j]).collect()
    };
    let t = ours_column("Time").unwrap();
    let last_cycle = t.iter().position(|&x| x >= 50.0 - 1e-9).unwrap();
    let has_text = register_font(&root_dir);
    let area = BitMapBackend::new(&png, (1500, 520)).into_drawing_area();
    area.fill(&WHITE)?;
    let panels = area.split_evenly((1, 3));
    let ours_style = ShapeStyle::from(&BLUE).stroke_width(2);
    let ref_style = ShapeStyle::from(&RED).stroke_width(2);
    let caption = |c: &mut ChartBuilder<'_, '_, BitMapBackend<'_>>, s: &str| {
        if has_text {
            c.caption(s, ("sans-serif", 20));
        }
    };
    // (a) Cl-alpha loop over the last cycle
    {
        let (a1, c1) = (
            ours_column("B1N1Alpha").unwrap(),
            ours_column("B1N1Cl").unwrap(),
        );
        let (a2, c2) = (col("B1N1Alpha"), col("B1N1Cl"));
        let mut b = ChartBuilder::on(&panels[0]);
        caption(&mut b, "Cl-alpha, r = 30.75 m from root, t = 50-60 s");
        let mut chart = b
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-3.0..14.0, 0.0..1.6)?;
        let mut mesh = chart.configure_mesh();
        if has_text {
            mesh.x_desc("angle of attack (deg)").y_desc("Cl (-)");
        } else {
            mesh.disable_x_axis().disable_y_axis();
        }
        mesh.draw()?;
        chart
            .draw_series(LineSeries::new(
                a2[last_cycle..]
                    .iter()
                    .zip(&c2[last_cycle..])
                    .map(|(a, c)| (*a, *c)),
                ref_style,
            ))?
            .label("AeroDyn")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED));
        chart
            .draw_series(LineSeries::new(
                a1[last_cycle..]
                    .iter()
                    .zip(&c1[last_cycle..])
                    .map(|(a, c)| (*a, *c)),
                ours_style,
            ))?
            .label("fwt-sim (coordinator)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE));
        if has_text {
            chart
                .configure_series_labels()
                .background_style(WHITE)
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .label_font(("sans-serif", 16))
                .draw()?;
        }
    }
    // (b) torque
    {
        let (q1, q2) = (ours_column("RtAeroMxh").unwrap(), col("RtAeroMxh"));
        let mut b = ChartBuilder::on(&panels[1]);
        caption(&mut b, "rotor aerodynamic torque (MN m)");
        let mut chart = b
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..60.0, 0.0..9.0)?;
        let mut mesh = chart.configure_mesh();
        if has_text {
            mesh.x_desc("time (s)");
        }
        mesh.draw()?;
        chart.draw_series(LineSeries::new(
            t.iter().zip(&q2).map(|(a, b)| (*a, b / 1e6)),
            ref_style,
        ))?;
        chart.draw_series(LineSeries::new(
            t.iter().zip(&q1).map(|(a, b)| (*a, b / 1e6)),
            ours_style,
        ))?;
    }
    // (c) axial induction and separation state
    {
        let mut b = ChartBuilder::on(&panels[2]);
        caption(&mut b, "axial induction a and separation f_s, r = 30.75 m");
        let mut chart = b
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..60.0, 0.0..1.05)?;
        let mut mesh = chart.configure_mesh();
        if has_text {
            mesh.x_desc("time (s)");
        }
        mesh.draw()?;
        chart.draw_series(LineSeries::new(
            t.iter().zip(&col("B1N1AxInd")).map(|(a, b)| (*a, *b)),
            ref_style,
        ))?;
        chart.draw_series(LineSeries::new(
            t.iter()
                .zip(&ours_column("B1N1AxInd").unwrap())
                .map(|(a, b)| (*a, *b)),
            ours_style,
        ))?;
        let dashed_ref = ShapeStyle::from(&RGBColor(255, 150, 150)).stroke_width(2);
        let dashed_ours = ShapeStyle::from(&RGBColor(120, 160, 255)).stroke_width(2);
        chart.draw_series(LineSeries::new(
            t.iter()
                .zip(&col("AB1N010UA_x4"))
                .skip(1)
                .map(|(a, b)| (*a, *b)),
            dashed_ref,
        ))?;
        chart.draw_series(LineSeries::new(
            t.iter()
                .zip(&ours_column("AB1N010UA_x4").unwrap())
                .map(|(a, b)| (*a, *b)),
            dashed_ours,
        ))?;
    }
    area.present()?;
    println!("wrote {}", png.display());
    Ok(())
}
