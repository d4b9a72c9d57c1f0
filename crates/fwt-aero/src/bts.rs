//! TurbSim binary full-field files (`.bts`): reader, writer and the frozen-turbulence lookup.
//!
//! Layout (little endian): `i16` id (7 periodic, 8 not), `i32` nz, ny, n_tower, nt, `f32` dz, dy,
//! dt, u_hub, z_hub, z_bottom, `f32` slope and offset for u, v, w, `i32` description length and
//! its bytes, then for each time step the grid (z outer, y inner, 3 components) and the tower
//! points as `i16`, velocity = (value - offset) / slope.

use std::path::Path;

use nalgebra::Vector3;

use crate::error::AeroError;

/// A turbulence box on a regular y-z grid, advected along +X at `mean_speed`.
#[derive(Clone, Debug, PartialEq)]
pub struct TurbulenceBox {
    pub ny: usize,
    pub nz: usize,
    pub nt: usize,
    /// Grid spacings (m) and time step (s).
    pub dy: f64,
    pub dz: f64,
    pub dt: f64,
    /// Height of the lowest grid row (m).
    pub z_bottom: f64,
    /// Hub height (m) and mean hub-height speed (m/s).
    pub z_hub: f64,
    pub mean_speed: f64,
    /// Periodic in time (TurbSim id 7).
    pub periodic: bool,
    /// Velocities, index `((it * nz + iz) * ny + iy) * 3 + k` (m/s).
    pub data: Vec<f32>,
    pub description: String,
}

impl TurbulenceBox {
    /// Lateral coordinate of grid column `iy` (the grid is centred on y = 0).
    pub fn y(&self, iy: usize) -> f64 {
        -0.5 * (self.ny as f64 - 1.0) * self.dy + iy as f64 * self.dy
    }

    fn at(&self, it: usize, iz: usize, iy: usize) -> Vector3<f64> {
        let i = ((it * self.nz + iz) * self.ny + iy) * 3;
        Vector3::new(
            self.data[i] as f64,
            self.data[i + 1] as f64,
            self.data[i + 2] as f64,
        )
    }

    /// Velocity at time `t` and point `p`: Taylor's frozen turbulence, the plane seen at `x`
    /// is the one at the grid at time `t - x / mean_speed`; trilinear in (t, z, y), clamped at the
    /// grid edges (and at the ends in time unless periodic).
    pub fn velocity(&self, t: f64, p: &Vector3<f64>) -> Vector3<f64> {
        let tau = t - p.x / self.mean_speed.max(1e-6);
        let span_t = self.nt as f64 * self.dt;
        let tt = if self.periodic {
            tau.rem_euclid(span_t) / self.dt
        } else {
            (tau / self.dt).clamp(0.0, (self.nt - 1) as f64)
        };
        let (it0, wt) = split(tt, self.nt, self.periodic);
        let (iz0, wz) = split((p.z - self.z_bottom) / self.dz, self.nz, false);
        let (iy0, wy) = split((p.y - self.y(0)) / self.dy, self.ny, false);
        let next = |i: usize, n: usize, periodic: bool| {
            if i + 1 < n {
                i + 1
            } else if periodic {
                0
            } else {
                i
            }
        };
        let (it1, iz1, iy1) = (
            next(it0, self.nt, self.periodic),
            next(iz0, self.nz, false),
            next(iy0, self.ny, false),
        );
        let mut v = Vector3::zeros();
        for (it, a) in [(it0, 1.0 - wt), (it1, wt)] {
            for (iz, b) in [(iz0, 1.0 - wz), (iz1, wz)] {
                for (iy, c) in [(iy0, 1.0 - wy), (iy1, wy)] {
                    let w = a * b * c;
                    if w != 0.0 {
                        v += self.at(it, iz, iy) * w;
                    }
                }
            }
        }
        v
    }

    /// Reads a `.bts` file.
    pub fn read(path: &Path) -> Result<Self, AeroError> {
        let bytes = std::fs::read(path).map_err(AeroError::io(path))?;
        Self::parse(&bytes, path)
    }

    /// Parses `.bts` bytes (`path` for messages; "line" in errors is the byte offset).
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Self, AeroError> {
        let mut r = Reader {
            b: bytes,
            at: 0,
            path,
        };
        let id = r.i16()?;
        if id != 7 && id != 8 {
            return Err(AeroError::parse(
                path,
                0,
                format!("not a TurbSim full-field file: id {id} (expected 7 or 8)"),
            ));
        }
        let nz = r.i32()?;
        let ny = r.i32()?;
        let n_tower = r.i32()?;
        let nt = r.i32()?;
        if nz < 1 || ny < 1 || n_tower < 0 || nt < 1 {
            return Err(AeroError::parse(
                path,
                2,
                format!("bad grid size nz {nz} ny {ny} ntwr {n_tower} nt {nt}"),
            ));
        }
        let (nz, ny, n_tower, nt) = (nz as usize, ny as usize, n_tower as usize, nt as usize);
        let dz = r.f32()? as f64;
        let dy = r.f32()? as f64;
        let dt = r.f32()? as f64;
        let mean_speed = r.f32()? as f64;
        let z_hub = r.f32()? as f64;
        let z_bottom = r.f32()? as f64;
        let mut slope = [0f32; 3];
        let mut offset = [0f32; 3];
        for k in 0..3 {
            slope[k] = r.f32()?;
            offset[k] = r.f32()?;
            if slope[k] == 0.0 || !slope[k].is_finite() || !offset[k].is_finite() {
                return Err(AeroError::parse(
                    path,
                    r.at,
                    "scaling slope must be finite and non-zero, offset finite",
                ));
            }
        }
        let nchar = r.i32()?.max(0) as usize;
        let desc = r.take(nchar)?;
        let description = String::from_utf8_lossy(desc).into_owned();
        // The header's sizes come from the file: their product is checked (no overflow) and the
        // data must be in the file before anything is allocated, so the allocation is bounded by
        // twice the file size.
        let too_big = || {
            AeroError::parse(
                path,
                2,
                format!(
                    "grid size nz {nz} x ny {ny} (+ {n_tower} tower points) x nt {nt} is too large"
                ),
            )
        };
        let points = nz
            .checked_mul(ny)
            .and_then(|p| p.checked_add(n_tower))
            .ok_or_else(too_big)?;
        let expected = points
            .checked_mul(nt)
            .and_then(|p| p.checked_mul(3 * 2))
            .ok_or_else(too_big)?;
        if bytes.len() - r.at < expected {
            return Err(AeroError::parse(
                path,
                r.at,
                format!(
                    "file too short: {} bytes of velocity data, {expected} expected",
                    bytes.len() - r.at
                ),
            ));
        }
        let mut data = Vec::with_capacity(nt * nz * ny * 3);
        for _ in 0..nt {
            for _ in 0..nz * ny {
                for k in 0..3 {
                    let v = r.i16()? as f32;
                    data.push((v - offset[k]) / slope[k]);
                }
            }
            r.take(n_tower * 6)?;
        }
        if !(dz > 0.0 && dy > 0.0 && dt > 0.0 && mean_speed.is_finite()) {
            return Err(AeroError::parse(
                path,
                0,
                "grid spacings and time step must be positive",
            ));
        }
        if ![dz, dy, dt, z_hub, z_bottom].iter().all(|x| x.is_finite()) {
            return Err(AeroError::parse(
                path,
                0,
                "grid spacings, time step and heights must be finite",
            ));
        }
        Ok(TurbulenceBox {
            ny,
            nz,
            nt,
            dy,
            dz,
            dt,
            z_bottom,
            z_hub,
            mean_speed,
            periodic: id == 7,
            data,
            description,
        })
    }

    /// Writes the box to a `.bts` file.
    pub fn write(&self, path: &Path) -> Result<(), AeroError> {
        std::fs::write(path, self.to_bts_bytes()).map_err(AeroError::io(path))
    }

    /// The box as `.bts` bytes (no tower points), scaling each component to the full `i16` range.
    pub fn to_bts_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(&(if self.periodic { 7i16 } else { 8i16 }).to_le_bytes());
        for v in [self.nz as i32, self.ny as i32, 0, self.nt as i32] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in [
            self.dz,
            self.dy,
            self.dt,
            self.mean_speed,
            self.z_hub,
            self.z_bottom,
        ] {
            out.extend_from_slice(&(v as f32).to_le_bytes());
        }
        let mut slope = [1f32; 3];
        let mut offset = [0f32; 3];
        for k in 0..3 {
            let (lo, hi) = self
                .data
                .iter()
                .skip(k)
                .step_by(3)
                .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
            let range = ((hi - lo) as f64).max(1e-2);
            slope[k] = (65000.0 / range) as f32;
            offset[k] = (-32500.0 - slope[k] as f64 * lo as f64) as f32;
        }
        for k in 0..3 {
            out.extend_from_slice(&slope[k].to_le_bytes());
            out.extend_from_slice(&offset[k].to_le_bytes());
        }
        out.extend_from_slice(&(self.description.len() as i32).to_le_bytes());
        out.extend_from_slice(self.description.as_bytes());
        for (i, &v) in self.data.iter().enumerate() {
            let k = i % 3;
            let q = (v as f64 * slope[k] as f64 + offset[k] as f64)
                .round()
                .clamp(-32768.0, 32767.0) as i16;
            out.extend_from_slice(&q.to_le_bytes());
        }
        out
    }
}

fn split(x: f64, n: usize, periodic: bool) -> (usize, f64) {
    if n == 1 {
        return (0, 0.0);
    }
    let max = if periodic { n as f64 } else { (n - 1) as f64 };
    let x = x.clamp(0.0, max);
    let i = (x.floor() as usize).min(if periodic { n - 1 } else { n - 2 });
    (i, (x - i as f64).clamp(0.0, 1.0))
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], AeroError> {
        if self.at + n > self.b.len() {
            return Err(AeroError::parse(
                self.path,
                self.at,
                "unexpected end of file",
            ));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn i16(&mut self) -> Result<i16, AeroError> {
        Ok(i16::from_le_bytes(self.take(2)?.try_into().unwrap()))
    }
    fn i32(&mut self) -> Result<i32, AeroError> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn f32(&mut self) -> Result<f32, AeroError> {
        Ok(f32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear_box() -> TurbulenceBox {
        // u = 10 + 0.1 y + 0.05 z + 0.2 t, v = 1, w = -0.5: trilinear interpolation is exact
        let (ny, nz, nt, dy, dz, dt, z0) = (5, 4, 6, 3.0, 2.0, 0.5, 80.0);
        let mut b = TurbulenceBox {
            ny,
            nz,
            nt,
            dy,
            dz,
            dt,
            z_bottom: z0,
            z_hub: 83.0,
            mean_speed: 10.0,
            periodic: false,
            data: vec![],
            description: "test".into(),
        };
        let mut data = Vec::new();
        for it in 0..nt {
            for iz in 0..nz {
                for iy in 0..ny {
                    let (y, z, t) = (b.y(iy), z0 + iz as f64 * dz, it as f64 * dt);
                    data.extend_from_slice(&[
                        (10.0 + 0.1 * y + 0.05 * z + 0.2 * t) as f32,
                        1.0,
                        -0.5,
                    ]);
                }
            }
        }
        b.data = data;
        b
    }

    #[test]
    fn interpolation_is_exact_for_linear_fields_and_follows_taylor() {
        let b = linear_box();
        let p = Vector3::new(0.0, 1.3, 84.1);
        let v = b.velocity(1.1, &p);
        let expect = 10.0 + 0.1 * 1.3 + 0.05 * 84.1 + 0.2 * 1.1;
        assert!((v.x - expect).abs() < 1e-5, "{} vs {expect}", v.x);
        // 5 m downstream at U = 10 m/s sees the plane 0.5 s earlier
        let w = b.velocity(1.6, &Vector3::new(5.0, 1.3, 84.1));
        assert!((w.x - v.x).abs() < 1e-5);
    }

    #[test]
    fn bts_round_trip_within_quantisation() {
        let b = linear_box();
        let bytes = b.to_bts_bytes();
        let c = TurbulenceBox::parse(&bytes, Path::new("t.bts")).unwrap();
        assert_eq!((c.ny, c.nz, c.nt), (b.ny, b.nz, b.nt));
        for (x, y) in b.data.iter().zip(&c.data) {
            assert!((x - y).abs() < 1e-3);
        }
        let err = TurbulenceBox::parse(&bytes[..bytes.len() - 10], Path::new("t.bts"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("too short"), "{err}");
    }

    // Issue 19: the header's sizes were multiplied unchecked (overflow) and allocated before the
    // file length was compared; now an absurd header is an error and nothing is allocated.
    #[test]
    fn absurd_header_sizes_are_refused_before_allocating() {
        let bytes = linear_box().to_bts_bytes();
        let with = |at: usize, v: i32| {
            let mut b = bytes.clone();
            b[at..at + 4].copy_from_slice(&v.to_le_bytes());
            b
        };
        let mut huge = with(2, i32::MAX); // nz
        huge[6..10].copy_from_slice(&i32::MAX.to_le_bytes()); // ny
        huge[14..18].copy_from_slice(&i32::MAX.to_le_bytes()); // nt
        let err = TurbulenceBox::parse(&huge, Path::new("h.bts"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("too large"), "{err}");
        // large but representable: refused by the length check, not by an allocation failure
        let err = TurbulenceBox::parse(&with(14, i32::MAX), Path::new("h.bts"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("too short"), "{err}");
        // a NaN slope (bytes 42..46: after id, 4 sizes and 6 floats) is refused
        let mut nan = bytes.clone();
        nan[42..46].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(TurbulenceBox::parse(&nan, Path::new("n.bts")).is_err());
    }
}
