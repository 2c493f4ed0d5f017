//! `whitted stitch`: region EXR files (`whitted render --region ... -o TILE.exr`) put back
//! into the full image, checking that they cover it exactly once.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;

use whitted::Image;
use whitted::image::Tile;

#[derive(Args)]
pub(crate) struct StitchArgs {
    /// The full image to write (.exr, linear; or .png, sRGB-encoded unless --linear).
    #[arg(value_name = "OUT")]
    output: PathBuf,
    /// A PNG OUT stores the clamped linear value itself, with no transfer curve.
    #[arg(long)]
    linear: bool,
    /// The regions' EXR files, in any order.
    #[arg(value_name = "TILE.exr", required = true)]
    tiles: Vec<PathBuf>,
}

pub(crate) fn stitch(args: StitchArgs) -> Result<()> {
    whitted::image::check_output_path(&args.output)?;
    if let Some(tile) = (args.tiles.iter()).find(|t| whitted::fsio::same_file(t, &args.output)) {
        bail!(
            "{}: that is the tile {} given; the full image would overwrite it (name another \
             file for OUT, the first argument)",
            args.output.display(),
            tile.display()
        );
    }
    let output = whitted::fsio::PendingFile::create(&args.output)?;
    let mut full: Option<(Image, Vec<Option<usize>>)> = None;
    let mut first_render = None;
    let mut first_provenance = Vec::new();
    for (k, path) in args.tiles.iter().enumerate() {
        let tile = Tile::open(path)?;
        let (w, h) = tile.full;
        check_full_size(path, (w, h), full.is_none())?;
        // Tiles of one render only: the same scene, settings and backend ([`render_id`]).
        if k > 0 && tile.render != first_render {
            let id = |r: Option<u64>| r.map_or("none".to_string(), |v| format!("{v:016x}"));
            bail!(
                "{}: a tile of another render than {} (whittedRender {} against {}: the scene, \
                 its settings or the backend differ); stitch the tiles of one render",
                path.display(),
                args.tiles[0].display(),
                id(tile.render),
                id(first_render)
            );
        }
        first_render = tile.render;
        if k == 0 {
            first_provenance = tile.provenance.clone();
        }
        let (image, owner) =
            full.get_or_insert_with(|| (Image::new(w, h), vec![None; w as usize * h as usize]));
        if (image.width, image.height) != (w, h) {
            bail!(
                "{}: a tile of a {w}x{h} image, but {} is of a {}x{} one",
                path.display(),
                args.tiles[0].display(),
                image.width,
                image.height
            );
        }
        place(&args.tiles, k, &tile, image, owner)?;
    }
    let Some((image, owner)) = full else {
        bail!("no tiles given");
    };
    check_covered(&image, &owner)?;
    let png = match args.linear {
        true => whitted::image::PngEncoding::Linear,
        false => whitted::image::PngEncoding::Srgb,
    };
    // The first tile's provenance: every tile is of the same render (whittedRender).
    let save = whitted::image::Save {
        png,
        provenance: first_provenance,
        ..Default::default()
    };
    image.save_pending(output, save)?;
    say!(
        "{} tiles -> {}x{} {}",
        args.tiles.len(),
        image.width,
        image.height,
        whitted::escape(&args.output.to_string_lossy(), 2000)
    );
    Ok(())
}

/// Refuses the full size `(w, h)` a tile's file gives past what whitted renders, and, for the
/// `first` tile, past the memory there is, before anything that size is allocated.
fn check_full_size(path: &Path, (w, h): (u32, u32), first: bool) -> Result<()> {
    let most = whitted::scene::limits::MAX_DIMENSION;
    if w > most || h > most {
        bail!(
            "{}: a tile of a {w}x{h} image, larger than the {most}x{most} whitted renders",
            path.display()
        );
    }
    if first {
        // 12 bytes a pixel for the image, 16 for which tile holds it.
        whitted::memory::check(
            &format!("stitching a {w}x{h} image"),
            w as u64 * h as u64 * 28,
        )?;
    }
    Ok(())
}

/// Copies tile `k` of `tiles` into its place in `image`, noting in `owner` which tile gave
/// each pixel; a pixel another tile gave already is refused, naming both.
fn place(
    tiles: &[PathBuf],
    k: usize,
    tile: &Tile,
    image: &mut Image,
    owner: &mut [Option<usize>],
) -> Result<()> {
    let w = image.width;
    for row in 0..tile.image.height {
        for col in 0..tile.image.width {
            let (x, y) = (tile.x + col, tile.y + row);
            let i = y as usize * w as usize + x as usize;
            if let Some(other) = owner[i] {
                bail!(
                    "{} and {} overlap at pixel ({x}, {y}): each pixel must come from one tile",
                    tiles[other].display(),
                    tiles[k].display()
                );
            }
            owner[i] = Some(k);
            image.pixels[i] = tile.image.get(col, row);
        }
    }
    Ok(())
}

/// Refuses an image that the tiles leave pixels of uncovered, naming the first.
fn check_covered(image: &Image, owner: &[Option<usize>]) -> Result<()> {
    let missing = owner.iter().filter(|o| o.is_none()).count();
    if let Some(i) = owner.iter().position(Option::is_none) {
        let w = image.width as usize;
        bail!(
            "the tiles leave {missing} pixels of the {}x{} image uncovered, the first at ({}, {})",
            image.width,
            image.height,
            i % w,
            i / w
        );
    }
    Ok(())
}
