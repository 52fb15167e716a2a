//! Replays as animated GIFs: every frame drawn and LZW-compressed in parallel, in one fixed palette.
//!
//! The palette is fixed (a 6 x 6 x 6 colour cube and a 39-step grey ramp), so quantising a pixel is
//! arithmetic, not a search: a 30-s replay at 15 frames a second takes a few seconds (docs/performance.md).
//! The last palette entry is transparent: a frame leaves the pixels that did not change since the one
//! before transparent, which LZW squeezes to almost nothing.

use super::Film;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Levels of the grey ramp after the 216 colours of the cube.
const GREYS: u32 = 39;

/// The palette index left transparent: "as in the frame before".
const UNCHANGED: u8 = 255;

/// The palette as RGB triples: the colour cube, then the grey ramp.
pub fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(3 * 256);
    for r in 0..6u32 {
        for g in 0..6u32 {
            for b in 0..6u32 {
                p.extend([r, g, b].map(|c| (c * 51) as u8));
            }
        }
    }
    for k in 0..GREYS {
        let v = (k * 255 + (GREYS - 1) / 2) / (GREYS - 1);
        p.extend([v as u8; 3]);
    }
    // The transparent entry's colour is never shown.
    p.extend([255; 3]);
    p
}

/// The palette index of a colour: the grey ramp for near-greys (the ground, the grid, the text), else the
/// nearest level of the cube on each channel.
pub fn index([r, g, b]: [u8; 3]) -> u8 {
    let (hi, lo) = (r.max(g).max(b), r.min(g).min(b));
    if hi - lo <= 10 {
        let v = (u32::from(r) + u32::from(g) + u32::from(b)) / 3;
        return (216 + (v * (GREYS - 1) + 127) / 255) as u8;
    }
    let q = |c: u8| (u32::from(c) * 5 + 127) / 255;
    (36 * q(r) + 6 * q(g) + q(b)) as u8
}

/// The film as GIF bytes, looping forever, frames drawn on `threads` threads. Each frame is shown until the
/// next one's time; the last is held a second and a half before the loop starts again.
pub fn gif(film: &Film, threads: usize) -> Vec<u8> {
    let n = film.len();
    // Draw and quantise every frame, then compress each against the one before.
    let indexed = parallel(n, threads, |k| quantised(film, k));
    let frames = parallel(n, threads, |k| {
        let [w, h] = film.view(k).size().map(|s| s as u16);
        let pixels: Vec<u8> = match k.checked_sub(1) {
            None => indexed[k].clone(),
            Some(before) => indexed[k]
                .iter()
                .zip(&indexed[before])
                .map(|(&now, &was)| if now == was { UNCHANGED } else { now })
                .collect(),
        };
        let mut frame = gif::Frame::from_indexed_pixels(w, h, pixels, Some(UNCHANGED));
        frame.dispose = gif::DisposalMethod::Keep;
        frame.make_lzw_pre_encoded();
        frame
    });
    let [w, h] = film.view(0).size().map(|s| s as u16);
    let mut out = Vec::new();
    {
        // Writing into a Vec cannot fail; the frames have the encoder's size and palette.
        let mut encoder =
            gif::Encoder::new(&mut out, w, h, &palette()).expect("GIF header into memory");
        let _ = encoder.set_repeat(gif::Repeat::Infinite);
        let centiseconds = |t: f64| (100.0 * t).round() as i64;
        for (k, mut frame) in frames.into_iter().enumerate() {
            frame.delay = if k + 1 < n {
                (centiseconds(film.times[k + 1]) - centiseconds(film.times[k])).clamp(2, 6000)
                    as u16
            } else {
                150
            };
            let _ = encoder.write_lzw_pre_encoded_frame(&frame);
        }
    }
    out
}

/// `job(k)` for k in 0..n on `threads` threads, in order.
fn parallel<T: Send>(n: usize, threads: usize, job: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let next = AtomicUsize::new(0);
    let mut slots: Vec<Option<T>> = (0..n).map(|_| None).collect();
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads.clamp(1, n.max(1)))
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= n {
                            break done;
                        }
                        done.push((k, job(k)));
                    }
                })
            })
            .collect();
        for w in workers {
            // A worker only computes in memory; what a panicked one left undone is done below.
            if let Ok(done) = w.join() {
                for (k, v) in done {
                    slots[k] = Some(v);
                }
            }
        }
    });
    slots
        .into_iter()
        .enumerate()
        .map(|(k, v)| v.unwrap_or_else(|| job(k)))
        .collect()
}

/// Frame `k` drawn and quantised to palette indices.
fn quantised(film: &Film, k: usize) -> Vec<u8> {
    film.picture(k)
        .rgb
        .chunks_exact(3)
        .map(|c| index([c[0], c[1], c[2]]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_palette_has_256_colours_and_every_index_points_near_its_colour() {
        let p = palette();
        assert_eq!(p.len(), 3 * 256);
        for c in [
            [255, 255, 255],
            [0, 0, 0],
            [200, 200, 200],
            [235, 180, 30],
            [50, 110, 215],
            [215, 55, 50],
            [40, 150, 70],
        ] {
            let i = usize::from(index(c));
            let q = &p[3 * i..3 * i + 3];
            for k in 0..3 {
                assert!(
                    (i32::from(q[k]) - i32::from(c[k])).abs() <= 26,
                    "{c:?} -> {q:?}"
                );
            }
        }
        assert_eq!(index([255, 255, 255]), 254);
        assert!((0..=255).all(|v| index([v, v, v]) != UNCHANGED));
    }
}
