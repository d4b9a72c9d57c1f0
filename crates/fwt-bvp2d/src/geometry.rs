//! Body sections, poses (thesis Eq. 3.12), clipping by the still-water line, hydrostatics
//! (thesis Eq. 3.59-3.62).

use crate::error::{Bvp2dError, Result};
use std::f64::consts::PI;

/// Tolerance (m) below which a coordinate is considered to lie on the still-water line.
const WATERLINE_TOL: f64 = 1e-9;

/// Platform pose in the Oxz plane: surge and heave of the reference point and pitch about it.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Surge displacement xi1 of the reference point (m).
    pub xi1: f64,
    /// Heave displacement xi3 of the reference point (m).
    pub xi3: f64,
    /// Pitch rotation xi5 about the reference point (rad); positive pitch lowers the +x side.
    pub xi5: f64,
}

impl Pose {
    /// Pose from surge (m), heave (m) and pitch in degrees.
    pub fn from_degrees(xi1: f64, xi3: f64, xi5_deg: f64) -> Self {
        Self {
            xi1,
            xi3,
            xi5: xi5_deg.to_radians(),
        }
    }
}

/// A closed body section: a polygon in body coordinates (x', z') measured from the
/// reference point (the centre of gravity in the thesis), plus the earth position of the
/// reference point at zero pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    vertices: Vec<[f64; 2]>,
    reference_point: [f64; 2],
}

impl Section {
    /// Polygon given by its vertices in body coordinates (either orientation, not closed:
    /// the last vertex connects back to the first). `reference_point` is the earth position
    /// (x0, z0) of the body origin at zero pose (m).
    pub fn polygon(vertices: Vec<[f64; 2]>, reference_point: [f64; 2]) -> Result<Self> {
        if vertices.len() < 3 {
            return Err(Bvp2dError::InvalidPolygon(format!(
                "{} vertices given, at least 3 expected",
                vertices.len()
            )));
        }
        if vertices
            .iter()
            .flatten()
            .chain(reference_point.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Bvp2dError::InvalidPolygon("non-finite coordinate".into()));
        }
        let mut vertices = vertices;
        let area = signed_area(&vertices);
        if area.abs() < 1e-12 {
            return Err(Bvp2dError::InvalidPolygon("zero enclosed area".into()));
        }
        // Clockwise storage: traversing a clockwise boundary keeps the body on the right,
        // so the normal (dz, -dx)/ds points into the body (out of the fluid), Eq. 3.50.
        if area > 0.0 {
            vertices.reverse();
        }
        Ok(Self {
            vertices,
            reference_point,
        })
    }

    /// Rectangle `width` x `height` whose bottom is at body z' = `bottom` and whose
    /// centreline is x' = 0 (m).
    pub fn rectangle(
        width: f64,
        height: f64,
        bottom: f64,
        reference_point: [f64; 2],
    ) -> Result<Self> {
        crate::error::check_positive("width", width)?;
        crate::error::check_positive("height", height)?;
        let (a, top) = (0.5 * width, bottom + height);
        Self::polygon(
            vec![[a, top], [a, bottom], [-a, bottom], [-a, top]],
            reference_point,
        )
    }

    /// Rectangle with rounded corners of radius `radius`, each quarter arc replaced by
    /// `arc_segments` chords whose vertices lie on the arc (m).
    pub fn rounded_rectangle(
        width: f64,
        height: f64,
        radius: f64,
        bottom: f64,
        arc_segments: usize,
        reference_point: [f64; 2],
    ) -> Result<Self> {
        crate::error::check_positive("width", width)?;
        crate::error::check_positive("height", height)?;
        crate::error::check_positive("radius", radius)?;
        if 2.0 * radius >= width.min(height) {
            return Err(Bvp2dError::InvalidInput {
                name: "radius",
                value: radius,
                expected: "less than half the width and half the height",
            });
        }
        let n = arc_segments.max(1);
        let (a, top) = (0.5 * width, bottom + height);
        let centres = [
            [a - radius, top - radius, 0.0],
            [-a + radius, top - radius, 0.5 * PI],
            [-a + radius, bottom + radius, PI],
            [a - radius, bottom + radius, 1.5 * PI],
        ];
        let mut v = Vec::with_capacity(4 * (n + 1));
        for c in centres {
            for i in 0..=n {
                let t = c[2] + 0.5 * PI * i as f64 / n as f64;
                v.push([c[0] + radius * t.cos(), c[1] + radius * t.sin()]);
            }
        }
        Self::polygon(v, reference_point)
    }

    /// Isosceles triangle with a horizontal top of `width` at z' = `apex + height` and its
    /// apex pointing down at (0, `apex`) (m).
    pub fn triangle(width: f64, height: f64, apex: f64, reference_point: [f64; 2]) -> Result<Self> {
        crate::error::check_positive("width", width)?;
        crate::error::check_positive("height", height)?;
        let top = apex + height;
        Self::polygon(
            vec![[0.5 * width, top], [0.0, apex], [-0.5 * width, top]],
            reference_point,
        )
    }

    /// Polygon from a text file: one vertex `x z` (m, body coordinates) per line,
    /// blank lines and `#` comments ignored.
    pub fn from_file(path: &std::path::Path, reference_point: [f64; 2]) -> Result<Self> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Bvp2dError::PolygonFile {
            file: file.clone(),
            line: 0,
            message: format!("cannot read: {e}"),
        })?;
        let mut v = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let body = line.split('#').next().unwrap_or("").trim();
            if body.is_empty() {
                continue;
            }
            let nums: Vec<&str> = body
                .split(|c: char| c.is_whitespace() || c == ',')
                .filter(|s| !s.is_empty())
                .collect();
            let parsed: Option<Vec<f64>> = nums.iter().map(|s| s.parse::<f64>().ok()).collect();
            match parsed {
                Some(p) if p.len() == 2 => v.push([p[0], p[1]]),
                _ => {
                    return Err(Bvp2dError::PolygonFile {
                        file,
                        line: i + 1,
                        message: format!("expected two numbers `x z` (m), found `{body}`"),
                    });
                }
            }
        }
        Self::polygon(v, reference_point).map_err(|e| Bvp2dError::PolygonFile {
            file,
            line: 0,
            message: e.to_string(),
        })
    }

    /// Vertices in body coordinates, clockwise.
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }

    /// Earth position of the reference point at zero pose (m).
    pub fn reference_point(&self) -> [f64; 2] {
        self.reference_point
    }

    /// Earth coordinates of the vertices at `pose` (Eq. 3.12), clockwise.
    pub fn placed_vertices(&self, pose: &Pose) -> Vec<[f64; 2]> {
        let (s, c) = pose.xi5.sin_cos();
        let x0 = self.reference_point[0] + pose.xi1;
        let z0 = self.reference_point[1] + pose.xi3;
        self.vertices
            .iter()
            .map(|&[xb, zb]| [x0 + c * xb + s * zb, z0 - s * xb + c * zb])
            .collect()
    }

    /// Wetted surface at `pose` in water of depth `depth` (m).
    pub fn wetted(&self, pose: &Pose, depth: f64) -> Result<WettedSurface> {
        crate::error::check_positive("depth", depth)?;
        let placed = self.placed_vertices(pose);
        let (xi1, xi3, xi5_deg) = (pose.xi1, pose.xi3, pose.xi5.to_degrees());
        if placed.iter().all(|p| p[1] >= -WATERLINE_TOL) {
            return Err(Bvp2dError::Dry { xi1, xi3, xi5_deg });
        }
        if placed.iter().all(|p| p[1] < -WATERLINE_TOL) {
            return Err(Bvp2dError::FullySubmerged { xi1, xi3, xi5_deg });
        }
        let clipped = clip_below_waterline(&placed);
        // Waterline edges: both ends on z = 0 (clockwise, so they run in +x direction).
        let n = clipped.len();
        let on_line = |p: &[f64; 2]| p[1].abs() <= WATERLINE_TOL;
        let waterline: Vec<usize> = (0..n)
            .filter(|&i| {
                on_line(&clipped[i])
                    && on_line(&clipped[(i + 1) % n])
                    && clipped[(i + 1) % n][0] > clipped[i][0]
            })
            .collect();
        if waterline.len() != 1 {
            return Err(Bvp2dError::NotRepresentable {
                method: "geometry",
                reason: format!(
                    "the section crosses the still-water line in {} segments; exactly one waterline segment is supported",
                    waterline.len()
                ),
            });
        }
        // Start the wetted polyline at the right end A of the waterline segment.
        let start = (waterline[0] + 1) % n;
        let mut points: Vec<[f64; 2]> = (0..n).map(|k| clipped[(start + k) % n]).collect();
        // The polyline runs A -> ... -> D; the last vertex is D (left waterline end).
        points
            .iter_mut()
            .filter(|p| on_line(p))
            .for_each(|p| p[1] = 0.0);
        dedup_close(&mut points);
        if points.len() < 3 {
            return Err(Bvp2dError::Dry { xi1, xi3, xi5_deg });
        }
        if points.iter().any(|p| p[1] <= -depth) {
            return Err(Bvp2dError::NotRepresentable {
                method: "geometry",
                reason: format!("the wetted surface reaches the sea bed z = -{depth} m"),
            });
        }
        if points[1..points.len() - 1].iter().any(|p| p[1] >= 0.0) {
            return Err(Bvp2dError::NotRepresentable {
                method: "geometry",
                reason:
                    "the wetted surface touches the still-water line between its waterline ends"
                        .into(),
            });
        }
        let reference = [
            self.reference_point[0] + pose.xi1,
            self.reference_point[1] + pose.xi3,
        ];
        Ok(WettedSurface {
            points,
            reference,
            depth,
            pose: *pose,
        })
    }
}

/// The wetted surface SB at a pose: a polyline from the right waterline point A, around the
/// submerged part (fluid on its left), to the left waterline point D.
#[derive(Debug, Clone, PartialEq)]
pub struct WettedSurface {
    points: Vec<[f64; 2]>,
    reference: [f64; 2],
    depth: f64,
    pose: Pose,
}

/// Hydrostatics of a wetted surface (thesis Eq. 3.59-3.62), per unit length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hydrostatics {
    /// Submerged area A0 (m^2).
    pub area: f64,
    /// Centre of buoyancy (x, z) (m).
    pub centre_of_buoyancy: [f64; 2],
    /// Waterline ends (x_D, x_A) (m).
    pub waterline: [f64; 2],
    /// Static buoyancy Fb0 = [0, rho g A0, -rho g A0 (xB - x0)] (N/m, N, N m/m).
    pub buoyancy: [f64; 3],
    /// Hydrostatic stiffness Khs in DoFs (1, 3, 5) about the reference point (N/m^2, N/m, N/rad).
    pub stiffness: [[f64; 3]; 3],
}

impl WettedSurface {
    /// Vertices A ... D (m).
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }
    /// Earth position (x0, z0) of the reference point, about which moments are taken (m).
    pub fn reference(&self) -> [f64; 2] {
        self.reference
    }
    /// Water depth h (m).
    pub fn depth(&self) -> f64 {
        self.depth
    }
    /// Pose that produced this surface.
    pub fn pose(&self) -> Pose {
        self.pose
    }
    /// Waterline ends (x_D, x_A) (m).
    pub fn waterline(&self) -> [f64; 2] {
        [self.points[self.points.len() - 1][0], self.points[0][0]]
    }
    /// Leftmost and rightmost x of the wetted surface (m).
    pub fn x_range(&self) -> [f64; 2] {
        let lo = self
            .points
            .iter()
            .map(|p| p[0])
            .fold(f64::INFINITY, f64::min);
        let hi = self
            .points
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max);
        [lo, hi]
    }
    /// Whether (x, z) lies strictly inside the submerged part of the body.
    pub fn contains(&self, x: f64, z: f64) -> bool {
        if z >= 0.0 {
            return false;
        }
        let p = &self.points;
        let mut inside = false;
        let n = p.len();
        for i in 0..n {
            let (a, b) = (p[i], p[(i + 1) % n]);
            if (a[1] > z) != (b[1] > z) {
                let xc = a[0] + (z - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if x < xc {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Hydrostatics with density `rho` (kg/m^3) and gravity `g` (m/s^2), Eq. 3.59-3.62.
    pub fn hydrostatics(&self, rho: f64, g: f64) -> Hydrostatics {
        let p = &self.points;
        let n = p.len();
        let (mut a2, mut sx, mut sz) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let (q, r) = (p[i], p[(i + 1) % n]);
            let cross = q[0] * r[1] - r[0] * q[1];
            a2 += cross;
            sx += (q[0] + r[0]) * cross;
            sz += (q[1] + r[1]) * cross;
        }
        // The closed polygon is clockwise, so the shoelace sum is negative.
        let area = -0.5 * a2;
        let xb = sx / (3.0 * a2);
        let zb = sz / (3.0 * a2);
        let [xd, xa] = self.waterline();
        let [x0, z0] = self.reference;
        let l0 = xa - xd;
        let lx = ((xa - x0).powi(2) - (xd - x0).powi(2)) / 2.0;
        let lxx = ((xa - x0).powi(3) - (xd - x0).powi(3)) / 3.0;
        let rg = rho * g;
        Hydrostatics {
            area,
            centre_of_buoyancy: [xb, zb],
            waterline: [xd, xa],
            buoyancy: [0.0, rg * area, -rg * area * (xb - x0)],
            stiffness: [
                [0.0, 0.0, 0.0],
                [0.0, rg * l0, -rg * lx],
                [0.0, -rg * lx, rg * lxx + rg * area * (zb - z0)],
            ],
        }
    }
}

fn signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    0.5 * (0..n)
        .map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1])
        .sum::<f64>()
}

/// Sutherland-Hodgman clip of a polygon against the half plane z <= 0.
fn clip_below_waterline(poly: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let n = poly.len();
    let inside = |p: &[f64; 2]| p[1] <= WATERLINE_TOL;
    let mut out = Vec::with_capacity(n + 2);
    for i in 0..n {
        let (cur, next) = (poly[i], poly[(i + 1) % n]);
        if inside(&cur) {
            out.push([cur[0], cur[1].min(0.0)]);
        }
        if inside(&cur) != inside(&next) {
            let t = cur[1] / (cur[1] - next[1]);
            let x = cur[0] + t * (next[0] - cur[0]);
            let touches = |p: &[f64; 2]| inside(p) && p[1].abs() <= WATERLINE_TOL;
            // A vertex already on the waterline is the crossing point itself.
            if !touches(&cur) && !touches(&next) {
                out.push([x, 0.0]);
            }
        }
    }
    dedup_close(&mut out);
    // Close the ring without a duplicate of the first point.
    while out.len() > 1 && dist(&out[0], out.last().unwrap()) < 1e-12 {
        out.pop();
    }
    out
}

fn dist(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn dedup_close(v: &mut Vec<[f64; 2]>) {
    v.dedup_by(|a, b| dist(a, b) < 1e-12);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn barge() -> Section {
        Section::rectangle(40.0, 10.0, -4.0 + 0.281768, [0.0, -0.281768]).unwrap()
    }

    #[test]
    fn upright_barge_hydrostatics_match_closed_form() {
        let w = barge().wetted(&Pose::default(), 150.0).unwrap();
        let (rho, g) = (1025.0, 9.81);
        let h = w.hydrostatics(rho, g);
        assert!((h.area - 160.0).abs() < 1e-9);
        assert!(
            (h.centre_of_buoyancy[1] + 2.0).abs() < 1e-9 && h.centre_of_buoyancy[0].abs() < 1e-9
        );
        assert!((h.stiffness[1][1] - rho * g * 40.0).abs() < 1e-6);
        // K55 = rho g (B^3/12 + A0 (zB - z0)) about z0 = -0.281768.
        let k55 = rho * g * (40f64.powi(3) / 12.0 + 160.0 * (-2.0 + 0.281768));
        assert!((h.stiffness[2][2] - k55).abs() < 1e-6 * k55.abs());
        assert_eq!(w.points()[0], [20.0, 0.0]);
        assert_eq!(*w.points().last().unwrap(), [-20.0, 0.0]);
    }

    #[test]
    fn rotated_square_gives_right_angle_triangle() {
        let s = Section::rectangle(40.0, 40.0, -20.0, [0.0, 0.0]).unwrap();
        let w = s
            .wetted(&Pose::from_degrees(0.0, 0.0, 45.0), 150.0)
            .unwrap();
        let half_diag = 20.0 * 2f64.sqrt();
        assert_eq!(w.points().len(), 3);
        let h = w.hydrostatics(1000.0, 9.81);
        assert!((h.area - half_diag * half_diag).abs() < 1e-9);
        assert!((h.waterline[1] - h.waterline[0] - 2.0 * half_diag).abs() < 1e-9);
    }

    #[test]
    fn polygon_file_is_read_and_bad_lines_are_located() {
        let dir = std::env::temp_dir().join(format!("fwt_bvp2d_poly_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("box.txt");
        std::fs::write(&good, "# x z\n-1 -1\n1 -1\n\n1 1  # top right\n-1, 1\n").unwrap();
        let s = Section::from_file(&good, [0.0, 0.0]).unwrap();
        let h = s
            .wetted(&Pose::default(), 10.0)
            .unwrap()
            .hydrostatics(1000.0, 9.81);
        assert!((h.area - 2.0).abs() < 1e-12);
        let bad = dir.join("bad.txt");
        std::fs::write(&bad, "-1 -1\n1 -1\n1 one\n").unwrap();
        match Section::from_file(&bad, [0.0, 0.0]) {
            Err(Bvp2dError::PolygonFile { line, .. }) => assert_eq!(line, 3),
            other => panic!("expected a located error, got {other:?}"),
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_poses_give_named_errors() {
        let b = barge();
        assert!(matches!(
            b.wetted(&Pose::from_degrees(0.0, 20.0, 0.0), 150.0),
            Err(Bvp2dError::Dry { .. })
        ));
        assert!(matches!(
            b.wetted(&Pose::from_degrees(0.0, -20.0, 0.0), 150.0),
            Err(Bvp2dError::FullySubmerged { .. })
        ));
        assert!(matches!(
            b.wetted(&Pose::default(), 3.0),
            Err(Bvp2dError::NotRepresentable { .. })
        ));
        let u = Section::polygon(
            vec![
                [-3.0, 1.0],
                [-2.0, -1.0],
                [0.0, 0.5],
                [2.0, -1.0],
                [3.0, 1.0],
            ],
            [0.0, 0.0],
        )
        .unwrap();
        assert!(matches!(
            u.wetted(&Pose::default(), 10.0),
            Err(Bvp2dError::NotRepresentable { .. })
        ));
    }

    #[test]
    fn waterline_through_centre_bisects_symmetric_section_at_any_pitch() {
        let s = Section::rounded_rectangle(2.0, 2.0, 0.999, -1.0, 64, [0.0, 0.0]).unwrap();
        let a0 = s
            .wetted(&Pose::default(), 10.0)
            .unwrap()
            .hydrostatics(1000.0, 9.81)
            .area;
        let a1 = s
            .wetted(&Pose::from_degrees(3.0, 0.0, 30.0), 10.0)
            .unwrap()
            .hydrostatics(1000.0, 9.81)
            .area;
        // A line through the centre bisects any centrally symmetric section.
        assert!((a0 - a1).abs() < 1e-9 * a0, "{a0} {a1}");
    }
}
