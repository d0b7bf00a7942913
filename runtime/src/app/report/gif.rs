//! The animated GIF of the whole arm over the run, with the planned CP_n path and the actual one so far.

use super::geometry::{fit_bounds, Geometry};
use super::plot::err;
use super::strobe::{cp_paths, draw_scene, scene_points, zone_outline, Layer, Scene};
use super::trace::Trace;
use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

/// Animation file name.
pub const GIF_FILE: &str = "arm.gif";
/// Frame size (pixels).
pub const GIF_SIZE: (u32, u32) = (480, 480);
/// Number of frames (even time steps).
pub const FRAMES: usize = 80;

/// Draws the animation of run `name` into `dir`; returns the number of frames.
pub fn draw_gif(tr: &Trace, geo: &Geometry<'_>, name: &str, dir: &Path) -> Result<usize> {
    let rows = tr.at_even_times(FRAMES);
    let poses: Vec<_> = rows.iter().map(|&i| geo.pose(i)).collect::<Result<_>>()?;
    let (_, planned) = cp_paths(tr, 600)?;
    let cx = tr.col("cpx")?;
    let cy = tr.col("cpy")?;
    let t = tr.t();
    let (w, h) = GIF_SIZE;
    let title_h = 30;
    let font = 12;
    let rail = geo.rail();
    let actual_all: Vec<(f64, f64)> = tr.decimate(600).iter().map(|&i| (cx[i], cy[i])).collect();
    let pw = w as f64 - 8.0 - 16.0 - (font * 4) as f64;
    let ph = (h - title_h) as f64 - 16.0 - (font * 3) as f64;
    let bounds = fit_bounds(
        scene_points(poses.iter(), true, &actual_all, &planned, rail)
            .into_iter()
            .chain(std::iter::once(geo.origin()))
            .chain(zone_outline(geo.zones())),
        pw,
        ph,
    );
    let span = t[t.len() - 1] - t[0];
    let delay = ((1000.0 * span / rows.len().max(1) as f64).round() as u32).clamp(40, 250);
    let path = dir.join(GIF_FILE);
    // under a temporary name, renamed into place once complete (no reader sees half an animation)
    let tmp = crate::app::command::staged::Staged::new(dir, GIF_FILE)?;
    let file = std::io::BufWriter::new(tmp.file());
    let palette = palette();
    let mut enc = ::gif::Encoder::new(file, w as u16, h as u16, &palette).map_err(err)?;
    enc.set_repeat(::gif::Repeat::Infinite).map_err(err)?;
    // the static background (axes, rail, planned path) is drawn once and copied into each frame
    let mut bg = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut bg, (w, h)).into_drawing_area();
        let (_, body) = root.split_vertically(title_h);
        let scene = Scene {
            bounds,
            cp_planned: &planned,
            cp_actual: &[],
            poses: Vec::new(),
            with_arm: true,
            rail,
            origin: geo.origin(),
            font,
            line_width: 2,
            layer: Layer::Background,
            scale: 1,
            zones: geo.zones(),
        };
        draw_scene(&body, &scene)?;
        root.present().map_err(err)?;
    }
    let mut rgb = bg.clone();
    let mut prev: Option<Vec<u8>> = None;
    let last_frame = rows.len() - 1;
    for (k, (&i, pose)) in rows.iter().zip(poses).enumerate() {
        rgb.copy_from_slice(&bg);
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            let (top, body) = root.split_vertically(title_h);
            top.draw(&Text::new(
                format!("{name}   t = {:.2} s", t[i]),
                (10, 6),
                ("sans-serif", 16).into_font().color(&BLACK),
            ))
            .map_err(err)?;
            let stride = (i / 400).max(1);
            let mut actual: Vec<(f64, f64)> = (0..=i).step_by(stride).map(|j| (cx[j], cy[j])).collect();
            actual.push((cx[i], cy[i]));
            draw_scene(
                &body,
                &Scene {
                    bounds,
                    cp_planned: &planned,
                    cp_actual: &actual,
                    poses: vec![(pose, 1.0)],
                    with_arm: true,
                    rail,
                    origin: geo.origin(),
                    font,
                    line_width: 2,
                    layer: Layer::Foreground,
                    scale: 1,
                    zones: geo.zones(),
                },
            )?;
            root.present().map_err(err)?;
        }
        let idx: Vec<u8> = rgb.chunks_exact(3).map(|p| quantize(p[0], p[1], p[2])).collect();
        // only the rectangle that changed since the previous frame is stored
        let (x0, y0, x1, y1) = match &prev {
            None => (0, 0, w as usize, h as usize),
            Some(p) => changed_box(p, &idx, w as usize, h as usize).unwrap_or((0, 0, 1, 1)),
        };
        let mut sub = Vec::with_capacity((x1 - x0) * (y1 - y0));
        for y in y0..y1 {
            sub.extend_from_slice(&idx[y * w as usize + x0..y * w as usize + x1]);
        }
        let mut frame = ::gif::Frame::from_indexed_pixels((x1 - x0) as u16, (y1 - y0) as u16, &sub, None);
        frame.left = x0 as u16;
        frame.top = y0 as u16;
        frame.dispose = ::gif::DisposalMethod::Keep;
        // hold the last frame a little longer before the loop restarts
        let d = if k == last_frame { delay.max(1500) } else { delay };
        frame.delay = ((d + 5) / 10) as u16;
        enc.write_frame(&frame).map_err(err)?;
        prev = Some(idx);
    }
    let mut file = enc.into_inner().map_err(err)?;
    std::io::Write::flush(&mut file).with_context(|| format!("cannot write {}", path.display()))?;
    drop(file);
    tmp.commit(&path)?;
    Ok(rows.len())
}

/// The fixed global palette: a 6x6x6 colour cube then 40 greys (256 entries, RGB).
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(768);
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend([r * 51, g * 51, b * 51]);
            }
        }
    }
    for k in 0..40u32 {
        let v = (k * 255 / 39) as u8;
        p.extend([v, v, v]);
    }
    p
}

/// Palette index of an RGB colour: the nearest grey for near-neutral colours, else the nearest cube entry.
fn quantize(r: u8, g: u8, b: u8) -> u8 {
    let (mx, mn) = (r.max(g).max(b), r.min(g).min(b));
    if mx - mn < 10 {
        let v = (r as u32 + g as u32 + b as u32) / 3;
        return 216 + ((v * 39 + 127) / 255) as u8;
    }
    let q = |c: u8| (c as u32 + 25) / 51;
    (q(r) * 36 + q(g) * 6 + q(b)) as u8
}

/// Smallest rectangle (x0, y0, x1, y1), end-exclusive, holding every pixel that differs; None if none do.
fn changed_box(a: &[u8], b: &[u8], w: usize, h: usize) -> Option<(usize, usize, usize, usize)> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let (ra, rb) = (&a[y * w..(y + 1) * w], &b[y * w..(y + 1) * w]);
        if ra == rb {
            continue;
        }
        let first = ra.iter().zip(rb).position(|(p, q)| p != q).unwrap_or(0);
        let last = w - ra
            .iter()
            .rev()
            .zip(rb.iter().rev())
            .position(|(p, q)| p != q)
            .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(y);
        y1 = y1.max(y + 1);
    }
    (x1 > x0).then_some((x0, y0, x1, y1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_round_trips_pure_colours() {
        let p = palette();
        assert_eq!(p.len(), 768);
        for &(r, g, b) in &[(255u8, 255u8, 255u8), (0, 0, 0), (255, 0, 0), (0, 51, 153)] {
            let i = quantize(r, g, b) as usize * 3;
            assert_eq!((p[i], p[i + 1], p[i + 2]), (r, g, b));
        }
        assert_eq!(changed_box(&[0, 0, 0, 0], &[0, 0, 0, 1], 2, 2), Some((1, 1, 2, 2)));
        assert_eq!(changed_box(&[0, 0], &[0, 0], 2, 1), None);
    }
}
