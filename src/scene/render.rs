//! What a built scene gives: pictures by rpict, illuminance and flux at sensor grids by rtrace.

use std::path::Path;

use super::{Built, Error, Grid, GridValues};
use crate::engine::Engine;
use crate::picture::{self, Picture};
use crate::radiance::RenderOptions;
use crate::radiance::rpict::{Rpict, View};
use crate::radiance::rtrace::{Ray, Rtrace};

impl Built {
    /// Renders a view to `out` (Radiance HDR) and reads it back.
    pub fn render(
        &self,
        engine: &Engine,
        view: &View,
        x: u32,
        y: u32,
        opts: &RenderOptions,
        out: &Path,
    ) -> Result<Picture, Error> {
        let mut r = Rpict::new(&self.octree, view.clone(), x, y)
            .options(opts.clone())
            .cwd(&self.dir);
        for s in &self.search {
            r = r.search(s.clone());
        }
        r.render(engine, out)?;
        Ok(Picture::read(out)?)
    }

    /// Luminous flux (lm) landing on the grids' cells: Σ E·dx·dy.
    pub fn flux(
        &self,
        engine: &Engine,
        grids: &[Grid],
        opts: &RenderOptions,
    ) -> Result<f64, Error> {
        let mut total = 0.0;
        for g in grids {
            let v = self.illuminance(engine, g, opts)?;
            total += v.values.iter().sum::<f64>() * g.dx * g.dy;
        }
        Ok(total)
    }

    /// Illuminance (lux) at a grid's sensors, with rtrace -I.
    pub fn illuminance(
        &self,
        engine: &Engine,
        grid: &Grid,
        opts: &RenderOptions,
    ) -> Result<GridValues, Error> {
        let points = grid.points();
        let rays: Vec<Ray> = points.iter().map(|&p| Ray::new(p, grid.normal)).collect();
        let mut rt = Rtrace::new(&self.octree)
            .options(opts.clone())
            .irradiance(true)
            .cwd(&self.dir);
        for s in &self.search {
            rt = rt.search(s.clone());
        }
        let v = rt.run(engine, &rays)?;
        let values = v
            .iter()
            .map(|c| picture::luminance64([c[0] as f64, c[1] as f64, c[2] as f64]))
            .collect();
        Ok(GridValues {
            nx: grid.nx,
            ny: grid.ny,
            points,
            values,
        })
    }
}
