//! A small z-buffered triangle rasteriser for the PNG pictures the commands write (orthographic,
//! Lambert shading). Pictures are for looking at results, so clarity beats speed here.

use std::path::Path;

use glam::{Quat, Vec3};

/// An RGB image with a depth buffer.
pub struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
    depth: Vec<f32>,
}

/// Where a panel of the canvas looks: world points are rotated by `rotation` about `center`, then
/// x goes right and y up, `pixels_per_metre`, with `center` at pixel `origin`; nothing is drawn
/// outside the panel `(x, y, width, height)`.
#[derive(Clone, Copy)]
pub struct View {
    pub rotation: Quat,
    pub center: Vec3,
    pub pixels_per_metre: f32,
    pub origin: (f32, f32),
    pub panel: (f32, f32, f32, f32),
}

impl View {
    fn project(&self, p: Vec3) -> Vec3 {
        let q = self.rotation * (p - self.center);
        Vec3::new(
            self.origin.0 + q.x * self.pixels_per_metre,
            self.origin.1 - q.y * self.pixels_per_metre,
            q.z,
        )
    }

    /// A view that fits the box `[lo, hi]` (seen through `rotation`) into a panel of the given size.
    pub fn fit(rotation: Quat, lo: Vec3, hi: Vec3, panel: (f32, f32, f32, f32)) -> View {
        let (x, y, w, h) = panel;
        let center = (lo + hi) * 0.5;
        let corners = (0..8).map(|i| {
            let c = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            rotation * (c - center)
        });
        let extent = corners.fold(Vec3::ZERO, |m, c| m.max(c.abs()));
        let ppm = 0.45 * (w / extent.x.max(1e-6)).min(h / extent.y.max(1e-6));
        View {
            rotation,
            center,
            pixels_per_metre: ppm,
            origin: (x + w / 2.0, y + h / 2.0),
            panel,
        }
    }
}

impl Canvas {
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> Canvas {
        Canvas {
            width,
            height,
            rgb: vec![background; width * height],
            depth: vec![f32::NEG_INFINITY; width * height],
        }
    }

    /// Draws a triangle mesh with per-vertex colours, lit from the viewer's upper left.
    pub fn draw_mesh(
        &mut self,
        view: &View,
        positions: &[Vec3],
        normals: &[Vec3],
        colors: &[Vec3],
        indices: &[u32],
    ) {
        let light = Vec3::new(-0.4, 0.6, 1.0).normalize();
        let projected: Vec<Vec3> = positions.iter().map(|&p| view.project(p)).collect();
        let shade: Vec<Vec3> = (0..positions.len())
            .map(|i| {
                let n = normals.get(i).map_or(Vec3::Z, |&n| view.rotation * n);
                colors.get(i).copied().unwrap_or(Vec3::splat(0.8))
                    * (0.25 + 0.75 * n.dot(light).max(0.0))
            })
            .collect();
        for t in indices.chunks_exact(3) {
            let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
            if a.max(b).max(c) >= projected.len() {
                continue;
            }
            self.triangle(
                [projected[a], projected[b], projected[c]],
                [shade[a], shade[b], shade[c]],
                view.panel,
            );
        }
    }

    fn triangle(&mut self, p: [Vec3; 3], c: [Vec3; 3], panel: (f32, f32, f32, f32)) {
        let area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
        if area.abs() < 1e-12 {
            return;
        }
        let (px0, py0) = (panel.0.max(0.0), panel.1.max(0.0));
        let px1 = (panel.0 + panel.2).min(self.width as f32) - 1.0;
        let py1 = (panel.1 + panel.3).min(self.height as f32) - 1.0;
        let x0 = p
            .iter()
            .map(|v| v.x)
            .fold(f32::INFINITY, f32::min)
            .floor()
            .max(px0) as usize;
        let x1 = p
            .iter()
            .map(|v| v.x)
            .fold(f32::NEG_INFINITY, f32::max)
            .ceil()
            .min(px1);
        let y0 = p
            .iter()
            .map(|v| v.y)
            .fold(f32::INFINITY, f32::min)
            .floor()
            .max(py0) as usize;
        let y1 = p
            .iter()
            .map(|v| v.y)
            .fold(f32::NEG_INFINITY, f32::max)
            .ceil()
            .min(py1);
        if x1 < px0 || y1 < py0 {
            return;
        }
        for y in y0..=y1 as usize {
            for x in x0..=x1 as usize {
                let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                let w0 = ((p[1].x - px) * (p[2].y - py) - (p[2].x - px) * (p[1].y - py)) / area;
                let w1 = ((p[2].x - px) * (p[0].y - py) - (p[0].x - px) * (p[2].y - py)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * p[0].z + w1 * p[1].z + w2 * p[2].z;
                let i = y * self.width + x;
                if z > self.depth[i] {
                    self.depth[i] = z;
                    let col =
                        (c[0] * w0 + c[1] * w1 + c[2] * w2).clamp(Vec3::ZERO, Vec3::ONE) * 255.0;
                    self.rgb[i] = [col.x as u8, col.y as u8, col.z as u8];
                }
            }
        }
    }

    /// Fills an axis-aligned rectangle (for separators and simple markers).
    pub fn fill_rect(&mut self, x: usize, y: usize, w: usize, h: usize, color: [u8; 3]) {
        for yy in y..(y + h).min(self.height) {
            for xx in x..(x + w).min(self.width) {
                self.rgb[yy * self.width + xx] = color;
            }
        }
    }

    /// Width and height in pixels.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The pixels as RGB bytes, row by row (for drawing text on them with plotters).
    pub fn rgb_bytes_mut(&mut self) -> &mut [u8] {
        self.rgb.as_flattened_mut()
    }

    pub fn save_png(&self, path: &Path) -> std::io::Result<()> {
        let file = std::io::BufWriter::new(std::fs::File::create(path)?);
        let mut encoder = png::Encoder::new(file, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(self.rgb.as_flattened())
            .map_err(std::io::Error::other)?;
        Ok(())
    }
}

/// One posed mesh: its index in the asset, positions and normals (model space).
pub type Posed = (usize, Vec<Vec3>, Vec<Vec3>);

/// Model-space points of every mesh of `asset` posed by `local` (skinned and rigid), per mesh.
pub fn posed_meshes(
    asset: &rigkit::io::Asset,
    local: &[rigkit::Transform],
    world: &[glam::Affine3A],
) -> Result<Vec<Posed>, rigkit::Error> {
    let mut out: Vec<Posed> = asset
        .skin_meshes(local, rigkit::skin::Method::Linear)?
        .into_iter()
        .map(|s| (s.mesh, s.positions, s.normals))
        .collect();
    for (i, m) in asset.meshes.iter().enumerate() {
        if m.skin.is_none() {
            let w = world[m.node];
            out.push((
                i,
                m.positions.iter().map(|p| w.transform_point3(*p)).collect(),
                m.normals
                    .iter()
                    .map(|n| w.transform_vector3(*n).normalize_or_zero())
                    .collect(),
            ));
        }
    }
    Ok(out)
}

/// A distinct colour per joint, blended by skin weight: shows where the weights change.
pub fn weight_colors(joints: &[u16], weights: &[f32], width: usize) -> Vec<Vec3> {
    let palette = |j: u16| {
        let h = j as f32 * 0.618_034;
        let f = |o: f32| 0.55 + 0.4 * (std::f32::consts::TAU * (h + o)).cos();
        Vec3::new(f(0.0), f(1.0 / 3.0), f(2.0 / 3.0))
    };
    joints
        .chunks_exact(width)
        .zip(weights.chunks_exact(width))
        .map(|(js, ws)| {
            js.iter()
                .zip(ws)
                .fold(Vec3::ZERO, |acc, (&j, &w)| acc + palette(j) * w)
        })
        .collect()
}

impl Canvas {
    /// Writes `text` with its top-left corner at pixel `(x, y)`, `size` pixels high, in dark
    /// grey, when a font is available (see `plot::register_font`); returns whether it could.
    pub fn text(&mut self, x: i32, y: i32, size: u32, text: &str) -> bool {
        use plotters::prelude::*;
        if crate::plot::register_font().is_err() {
            return false;
        }
        let (w, h) = (self.width as u32, self.height as u32);
        // Shrunk until it fits between x and the canvas's right edge.
        let size = crate::plot::fit_size(text, size, w.saturating_sub(x.max(0) as u32 + 4));
        let buffer = self.rgb.as_flattened_mut();
        let backend = BitMapBackend::with_buffer(buffer, (w, h));
        let area = backend.into_drawing_area();
        let style = ("sans-serif", size)
            .into_font()
            .color(&RGBColor(40, 40, 40));
        area.draw(&Text::new(text.to_string(), (x, y), style))
            .is_ok()
            && area.present().is_ok()
    }
}
