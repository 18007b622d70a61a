//! Sensor grids (work plane, ceiling, floor, every room surface) and the values read at them.

use std::path::Path;

use super::{Error, Room, io_err};

/// Rectangular grid of sensors: point (i, j) = origin + i·dx·u + j·dy·v, facing `normal`.
/// Values are stored row-major, `values[j * nx + i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub name: String,
    pub origin: [f64; 3],
    pub u: [f64; 3],
    pub v: [f64; 3],
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
    pub normal: [f64; 3],
}

impl Grid {
    /// Horizontal sensors facing up at `height`, cells of `spacing` metres, keeping `margin`
    /// from the walls; i runs along +x (west to east), j along +y (away from the façade).
    pub fn work_plane(room: &Room, height: f64, spacing: f64, margin: f64) -> Grid {
        Grid::horizontal("workplane", room, height, spacing, margin, [0.0, 0.0, 1.0])
    }

    /// The same layout just under the ceiling, facing down.
    pub fn ceiling(room: &Room, spacing: f64, margin: f64) -> Grid {
        Grid::horizontal(
            "ceiling",
            room,
            room.height - 0.005,
            spacing,
            margin,
            [0.0, 0.0, -1.0],
        )
    }

    /// The same layout just above the floor, facing up.
    pub fn floor(room: &Room, spacing: f64, margin: f64) -> Grid {
        Grid::horizontal("floor", room, 0.005, spacing, margin, [0.0, 0.0, 1.0])
    }

    fn horizontal(
        name: &str,
        room: &Room,
        z: f64,
        spacing: f64,
        margin: f64,
        normal: [f64; 3],
    ) -> Grid {
        let n = |len: f64| (((len - 2.0 * margin) / spacing).floor() as usize).max(1);
        let (nx, ny) = (n(room.width), n(room.depth));
        // centre the cells in the room
        let x0 = (room.width - (nx as f64 - 1.0) * spacing) / 2.0;
        let y0 = (room.depth - (ny as f64 - 1.0) * spacing) / 2.0;
        Grid {
            name: name.to_string(),
            origin: [x0, y0, z],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 1.0, 0.0],
            nx,
            ny,
            dx: spacing,
            dy: spacing,
            normal,
        }
    }

    /// Sensors covering every inner surface but the façade (floor, ceiling, back, west and
    /// east walls), one per cell of about `spacing` metres, 1 mm off the surface, facing into
    /// the room. Σ E·dx·dy over them is the light flux landing on those surfaces.
    pub fn room_surfaces(room: &Room, spacing: f64) -> Vec<Grid> {
        let (w, d, h) = (room.width, room.depth, room.height);
        let cells = |len: f64| ((len / spacing).ceil() as usize).max(1);
        let e = 0.001;
        let mk = |name: &str,
                  corner: [f64; 3],
                  u: [f64; 3],
                  lu: f64,
                  v: [f64; 3],
                  lv: f64,
                  normal: [f64; 3]| {
            let (nx, ny) = (cells(lu), cells(lv));
            let (dx, dy) = (lu / nx as f64, lv / ny as f64);
            let origin =
                [0, 1, 2].map(|k| corner[k] + 0.5 * dx * u[k] + 0.5 * dy * v[k] + e * normal[k]);
            Grid {
                name: name.to_string(),
                origin,
                u,
                v,
                nx,
                ny,
                dx,
                dy,
                normal,
            }
        };
        vec![
            mk(
                "floor",
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                w,
                [0.0, 1.0, 0.0],
                d,
                [0.0, 0.0, 1.0],
            ),
            mk(
                "ceiling",
                [0.0, 0.0, h],
                [1.0, 0.0, 0.0],
                w,
                [0.0, 1.0, 0.0],
                d,
                [0.0, 0.0, -1.0],
            ),
            mk(
                "back_wall",
                [0.0, d, 0.0],
                [1.0, 0.0, 0.0],
                w,
                [0.0, 0.0, 1.0],
                h,
                [0.0, -1.0, 0.0],
            ),
            mk(
                "west_wall",
                [0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                d,
                [0.0, 0.0, 1.0],
                h,
                [1.0, 0.0, 0.0],
            ),
            mk(
                "east_wall",
                [w, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                d,
                [0.0, 0.0, 1.0],
                h,
                [-1.0, 0.0, 0.0],
            ),
        ]
    }

    /// The sensor positions, row-major.
    pub fn points(&self) -> Vec<[f64; 3]> {
        let mut p = Vec::with_capacity(self.nx * self.ny);
        for j in 0..self.ny {
            for i in 0..self.nx {
                let (a, b) = (i as f64 * self.dx, j as f64 * self.dy);
                p.push([0, 1, 2].map(|k| self.origin[k] + a * self.u[k] + b * self.v[k]));
            }
        }
        p
    }
}

/// Illuminance (lux) at a grid's sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct GridValues {
    pub nx: usize,
    pub ny: usize,
    pub points: Vec<[f64; 3]>,
    /// lux, `values[j * nx + i]`
    pub values: Vec<f64>,
}

impl GridValues {
    pub fn mean(&self) -> f64 {
        self.values.iter().sum::<f64>() / self.values.len().max(1) as f64
    }
    pub fn min(&self) -> f64 {
        self.values.iter().copied().fold(f64::INFINITY, f64::min)
    }
    pub fn max(&self) -> f64 {
        self.values
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
    /// min / mean.
    pub fn uniformity(&self) -> f64 {
        let m = self.mean();
        if m > 0.0 { self.min() / m } else { 0.0 }
    }
    /// Illuminance-weighted mean position (where the light falls).
    pub fn centroid(&self) -> [f64; 3] {
        let s: f64 = self.values.iter().sum();
        if s <= 0.0 {
            return [f64::NAN; 3];
        }
        let mut c = [0.0; 3];
        for (p, v) in self.points.iter().zip(&self.values) {
            for k in 0..3 {
                c[k] += p[k] * v / s;
            }
        }
        c
    }

    /// CSV: one line per sensor, `x,y,z,lux`.
    pub fn write_csv(&self, path: &Path) -> Result<(), Error> {
        crate::fsutil::write_atomic(path, |w| {
            writeln!(w, "x_m,y_m,z_m,illuminance_lux")?;
            for (p, v) in self.points.iter().zip(&self.values) {
                writeln!(w, "{:.3},{:.3},{:.3},{:.1}", p[0], p[1], p[2], v)?;
            }
            Ok(())
        })
        .map_err(io_err(path))
    }
}
