//! Image PNGs: the image in dB with axes in metres, a colour bar and object markers.

use crate::raster::{self, Heatmap, RasterError};
use planner::Vec3;
use radar_model::{GridAxis, Image, WorldAxis};
use sim_core::{RunProducts, Scene, Staging};
use std::path::Path;

/// PNG markers: (horizontal m, vertical m, label).
type Markers = Vec<(f64, f64, String)>;

/// Dynamic range shown in image PNGs (dB).
pub const PNG_DYNAMIC_RANGE_DB: f32 = 30.0;

fn to_db(v: &[f32], max: f32) -> Vec<f32> {
    v.iter()
        .map(|x| 20.0 * (x.max(f32::MIN_POSITIVE) / max).log10())
        .collect()
}

/// A projection of a 3-D image: max over `drop` (array axis index), keeping the other two
/// in order.
fn max_projection(image: &Image, drop: usize) -> (Vec<f32>, [usize; 2]) {
    let g = &image.grid;
    let keep: Vec<usize> = (0..3).filter(|&k| k != drop).collect();
    let shape = g.shape();
    let (r, c) = (shape[keep[0]], shape[keep[1]]);
    let mut out = vec![0f32; r * c];
    for (k, v) in image.values.iter().enumerate() {
        let idx = g.unravel(k);
        let o = idx[keep[0]] * c + idx[keep[1]];
        out[o] = out[o].max(*v);
    }
    (out, [keep[0], keep[1]])
}

/// Render an image as PNG: a 2-D image as it is; a 3-D one as maximum projections.
pub fn write_image_png(
    image: &Image,
    markers: &[(Vec3, String)],
    title: &str,
    path: &Path,
) -> Result<(), RasterError> {
    write_planes_png(&[image], markers, title, path)
}

/// Render one image in the colour map, or three on one grid as red, green and blue (each in
/// dB below the largest value of the three); 2-D as they are, 3-D as maximum projections.
fn write_planes_png(
    planes: &[&Image],
    markers: &[(Vec3, String)],
    title: &str,
    path: &Path,
) -> Result<(), RasterError> {
    let Some(first) = planes.first() else {
        return Err(RasterError::NoPanels);
    };
    let g = &first.grid;
    let max = planes
        .iter()
        .map(|p| p.max())
        .fold(f32::MIN_POSITIVE, f32::max);
    let range = (-PNG_DYNAMIC_RANGE_DB, 0.0);
    let label = |a: &GridAxis| format!("{} [m]", a.world.name());
    let extent = |a: &GridAxis| (a.coord(0), a.coord(a.len.saturating_sub(1)));
    let mk = |hw: WorldAxis, vw: WorldAxis| -> Markers {
        markers
            .iter()
            .map(|(p, n)| (p[hw.index()], p[vw.index()], n.clone()))
            .collect()
    };
    // One view per projection (2-D: the image itself): each plane in dB, the kept axes
    // (vertical, horizontal) and the title.
    let views: Vec<(Vec<Vec<f32>>, [usize; 2], String)> = if g.axes.len() == 2 {
        let db = planes.iter().map(|p| to_db(&p.values, max)).collect();
        vec![(db, [0, 1], title.to_string())]
    } else {
        [0usize, 1]
            .iter()
            .filter(|_| g.axes.len() == 3)
            .map(|&drop| {
                let mut keep = [0, 0];
                let db = planes
                    .iter()
                    .map(|p| {
                        let (v, k) = max_projection(p, drop);
                        keep = k;
                        to_db(&v, max)
                    })
                    .collect();
                (
                    db,
                    keep,
                    format!("{title}: max over {}", g.axes[drop].world.name()),
                )
            })
            .collect()
    };
    let labels: Vec<(String, String, Markers)> = views
        .iter()
        .map(|(_, keep, _)| {
            let (va, ha) = (&g.axes[keep[0]], &g.axes[keep[1]]);
            (label(ha), label(va), mk(ha.world, va.world))
        })
        .collect();
    let panels: Vec<Heatmap<'_>> = views
        .iter()
        .zip(&labels)
        .map(|((db, keep, t), (hl, vl, m))| {
            let (va, ha) = (&g.axes[keep[0]], &g.axes[keep[1]]);
            Heatmap {
                values_db: &db[0],
                rows: va.len,
                cols: ha.len,
                h_range_m: extent(ha),
                v_range_m: extent(va),
                h_label: hl,
                v_label: vl,
                title: t,
                db_range: range,
                markers: m,
                rgb_db: match db.as_slice() {
                    [r, g, b] => Some([r.as_slice(), g.as_slice(), b.as_slice()]),
                    _ => None,
                },
            }
        })
        .collect();
    raster::save_png(&panels, path)
}

/// `image_pauli.png`: the Pauli decomposition (`sim_core::polarimetry`) as red `|HH − VV|`,
/// green `|HV|`, blue `|HH + VV|`, each over [`PNG_DYNAMIC_RANGE_DB`] below the largest of
/// the three, with the objects marked.
pub fn write_pauli_png(
    pauli: &sim_core::polarimetry::Pauli,
    markers: &[(Vec3, String)],
    name: &str,
    path: &Path,
) -> Result<(), PngError> {
    let plane = |values: &Vec<f32>| Image {
        grid: pauli.grid.clone(),
        values: values.clone(),
    };
    let planes = [plane(&pauli.red), plane(&pauli.green), plane(&pauli.blue)];
    let title = format!("{name} Pauli: R |HH-VV|, G |HV|, B |HH+VV| ({PNG_DYNAMIC_RANGE_DB} dB)");
    write_planes_png(&[&planes[0], &planes[1], &planes[2]], markers, &title, path).map_err(
        |source| PngError {
            file: path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            source,
        },
    )
}

/// Why a PNG could not be written.
#[derive(Debug, thiserror::Error)]
#[error("rendering {file}: {source}")]
pub struct PngError {
    /// The file.
    pub file: String,
    /// The cause.
    pub source: RasterError,
}

/// `image.png` (and `slices.png`) of a run into a staging folder: each image in dB over
/// [`PNG_DYNAMIC_RANGE_DB`], the scene's objects marked where they should image.
pub fn stage_pngs(
    scene: &Scene,
    products: &RunProducts,
    staging: &Staging,
) -> Result<(), PngError> {
    let markers = products.object_markers();
    let name = &scene.spec.name;
    let title = format!("{name} ({PNG_DYNAMIC_RANGE_DB} dB)");
    let png = |stem: &str, image: &Image, title: &str| {
        let file = format!("{stem}.png");
        write_image_png(image, &markers, title, &staging.path(&file))
            .map_err(|source| PngError { file, source })
    };
    png("image", &products.formed.image, &title)?;
    if let Some(si) = &products.slices {
        png("slices", si, &format!("{name} slices"))?;
    }
    Ok(())
}
