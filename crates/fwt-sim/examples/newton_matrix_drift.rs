//! How the Newton matrix of a case drifts: two fresh matrices, at time T and GAP steps later,
//! compared by blocks of unknowns (rows <- columns, grouped by subsystem and variable kind) as
//! `|J1^-1 (J2 - J1)|` (what a stale matrix does to a Newton step) and `|J2 - J1| / |J1|`.
//! The diagnosis of docs/architecture.md ("Tried and not kept"):
//!
//!     cargo run --release -p fwt-sim --example newton_matrix_drift -- \
//!         cases/nrel5mw_itibarge/full_14mps_steady.toml 60 20
use fwt_sim::case::Case;
fn group(n: &str) -> String {
    let parts: Vec<&str> = n.split('.').collect();
    let sub = parts[0];
    let rest = parts.get(1).copied().unwrap_or("");
    let rest: String = rest.chars().filter(|c| !c.is_ascii_digit()).collect();
    format!("{sub}.{rest}")
}
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let t_first: f64 = args[1].parse().unwrap();
    let gap: usize = args[2].parse().unwrap();
    let case = Case::load(
        std::path::Path::new("cases/nrel5mw_itibarge/full_14mps_steady.toml"),
        &[],
    )
    .unwrap();
    let mut c = fwt_sim::runner::build(&case).unwrap();
    while c.time() < t_first - 1e-9 {
        c.step().unwrap();
    }
    let (j1, _) = c.newton_matrix_check().unwrap();
    for _ in 0..gap {
        c.step().unwrap();
    }
    let (j2, _) = c.newton_matrix_check().unwrap();
    let names = c.unknown_names().to_vec();
    let n = names.len();
    let groups: Vec<String> = names.iter().map(|s| group(s)).collect();
    let mut uniq: Vec<String> = groups.clone();
    uniq.sort();
    uniq.dedup();
    let gi: Vec<usize> = groups
        .iter()
        .map(|g| uniq.iter().position(|u| u == g).unwrap())
        .collect();
    let m = uniq.len();
    let mut d = vec![0.0f64; m * m];
    let mut a = vec![0.0f64; m * m];
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (j1[(i, j)], j2[(i, j)]);
            d[gi[i] * m + gi[j]] += (y - x) * (y - x);
            a[gi[i] * m + gi[j]] += x * x;
        }
    }
    // Effect on a Newton solve: || J1^-1 (J2 - J1) || by column groups, approx via dense solve
    let diff = &j2 - &j1;
    let lu = j1.partial_piv_lu();
    use faer::linalg::solvers::Solve;
    let e = lu.solve(&diff);
    let mut byc = vec![0.0f64; m * m];
    for i in 0..n {
        for j in 0..n {
            byc[gi[i] * m + gi[j]] += e[(i, j)] * e[(i, j)];
        }
    }
    let mut rows: Vec<(f64, String)> = Vec::new();
    for r in 0..m {
        for col in 0..m {
            if byc[r * m + col] > 0.0 {
                rows.push((
                    byc[r * m + col].sqrt(),
                    format!(
                        "{:>28} <- {:<28} |J1^-1 dJ| {:.3e}  |dJ|/|J1| {:.3e}",
                        uniq[r],
                        uniq[col],
                        byc[r * m + col].sqrt(),
                        (d[r * m + col] / a[r * m + col].max(1e-300)).sqrt()
                    ),
                ));
            }
        }
    }
    rows.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    for r in rows.iter().take(25) {
        println!("{}", r.1);
    }
}
