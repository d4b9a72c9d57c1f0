//! The quasi-steady root does not depend on the history of the solves: a solve started from a
//! previous inflow angle (with or without the slope of a last solve) returns the root the
//! quadrant scan picks; tracking is only a faster way to it. Near the NREL 5-MW tip at high
//! local speed ratio the residual also has a root at a small negative inflow angle (about -1 deg,
//! the propeller-brake quadrant the scan visits second); a flexible blade's start-up transient
//! (sections moving downwind at a few m/s) once carried the tracked angle there, where it stayed
//! (axial induction 0.98 instead of 0.42 at 59 m, rotor Cp 0.37 instead of 0.49 in steady 8 m/s
//! wind on a fixed base).

mod common;

use fwt_aero::bem::{BemOptions, SectionSpec, solve, solve_tracked};

#[test]
fn the_solved_inflow_angle_does_not_depend_on_where_the_solve_started() {
    let def = common::case_rotor();
    let tip = def.hub_radius + def.blade.stations.last().unwrap().span;
    let opt = BemOptions::default();
    let (mut starts, mut worst) = (0, 0.0f64);
    for st in def.blade.stations.iter().rev().take(8) {
        let sec = SectionSpec {
            r: def.hub_radius + st.span,
            chord: st.chord,
            n_blades: 3.0,
            hub_radius: def.hub_radius,
            tip_radius: tip,
        };
        if sec.r >= tip - 1e-9 {
            continue;
        }
        let polar = &def.airfoils[st.airfoil];
        // Axial inflow from 0.5 to 12 m/s (a blade moving downwind at a few m/s in 8 m/s wind
        // sees the low end) at 9.2 rpm.
        for k in 0..=23 {
            let vx = 0.5 + 0.5 * k as f64;
            let vy = 9.2f64 * std::f64::consts::TAU / 60.0 * sec.r;
            let reference = solve(vx, vy, st.twist, &sec, polar, &opt, None);
            for start_deg in [-5.0, -2.0, -1.0, -0.5, 0.05, 0.2, 0.8, 3.0, 6.0, 12.0, 25.0] {
                let g = f64::to_radians(start_deg);
                let plain = solve(vx, vy, st.twist, &sec, polar, &opt, Some(g));
                let (tracked, _) =
                    solve_tracked(vx, vy, st.twist, &sec, polar, &opt, Some(g), Some(1.0));
                for q in [plain, tracked] {
                    starts += 1;
                    let d = (q.phi - reference.phi).abs();
                    worst = worst.max(d);
                    assert!(
                        d < 1e-9,
                        "r {:.2} m, vx {vx} m/s, vy {vy:.2} m/s: started at {start_deg} deg, got {:.4} deg (a = {:.3}), the scan picks {:.4} deg (a = {:.3})",
                        sec.r,
                        q.phi.to_degrees(),
                        q.a,
                        reference.phi.to_degrees(),
                        reference.a
                    );
                }
            }
        }
    }
    println!("{starts} started solves, largest difference to the scan's root {worst:.2e} rad");
}
