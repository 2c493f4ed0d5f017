//! The camera path: the `[animation]` table and its `[[camera.keys]]`, checked at load, the
//! cameras between the keys included.

use toml::Spanned;

use super::named;
use super::raw::{RawAnimation, RawKey};
use super::source::{Source, Spans};
use crate::Result;
use crate::scene::{Animation, Camera, CameraKey, Interpolation, MAX_FRAMES};

/// The `[animation]` table and the `[[camera.keys]]`, checked: at least two keys at
/// increasing frames inside the animation, each value a camera's, and every frame's camera
/// one that renders (a path may pass through a camera that looks at itself).
pub(super) fn animation(
    src: &Source,
    base: &Camera,
    table: Option<Spanned<RawAnimation>>,
    keys: Vec<Spanned<RawKey>>,
) -> Result<Option<Animation>> {
    let Some(table) = table else {
        return match keys.first() {
            None => Ok(None),
            Some(k) => Err(src.error(
                k.span(),
                "[[camera.keys]] need an [animation] table with `frames`",
            )),
        };
    };
    let mut sp = Spans::new(table.span());
    let (frames, interpolation) = table_values(src, &mut sp, table.into_inner())?;
    if keys.len() < 2 {
        return Err(src.error(
            sp.table.clone(),
            format!(
                "[animation] needs at least two [[camera.keys]] (got {})",
                keys.len()
            ),
        ));
    }
    let mut out: Vec<CameraKey> = Vec::new();
    for key in keys {
        let key = camera_key(src, base, key, frames, out.last().map(|k| k.frame))?;
        out.push(key);
    }
    let path = Animation {
        frames,
        keys: out,
        interpolation,
    };
    check_between_keys(src, &sp, &path)?;
    Ok(Some(path))
}

/// The `[animation]` table's `frames` (required, in 1..=MAX_FRAMES) and `interpolation`.
fn table_values(src: &Source, sp: &mut Spans, a: RawAnimation) -> Result<(u32, Interpolation)> {
    let frames_span = a.frames.as_ref().map(|f| f.span());
    let Some(frames) = sp.take("frames", a.frames) else {
        return Err(src.error(
            sp.table.clone(),
            "[animation] needs `frames`, the number of frames",
        ));
    };
    let frames = u32::try_from(frames)
        .ok()
        .filter(|f| (1..=MAX_FRAMES).contains(f))
        .ok_or_else(|| {
            src.error(
                frames_span.clone().unwrap_or(0..0),
                format!("frames must be in 1..={MAX_FRAMES}, got {frames}"),
            )
        })?;
    let interpolation = named(
        src,
        sp,
        ("interpolation", a.interpolation),
        &Interpolation::NAMES,
        Interpolation::from_name,
    )?
    .unwrap_or_default();
    Ok((frames, interpolation))
}

/// One `[[camera.keys]]` table, checked: a frame inside the animation's `frames`, after the
/// key `before` (the previous key's frame), and a camera that renders; what it does not give
/// is `base`'s, the `[camera]` table's.
fn camera_key(
    src: &Source,
    base: &Camera,
    key: Spanned<RawKey>,
    frames: u32,
    before: Option<u32>,
) -> Result<CameraKey> {
    let mut ks = Spans::new(key.span());
    let k = key.into_inner();
    let frame_span = k.frame.as_ref().map(|f| f.span());
    let Some(frame) = ks.take("frame", k.frame) else {
        return Err(src.error(ks.table.clone(), "a camera key needs `frame`"));
    };
    let span = frame_span.unwrap_or(0..0);
    let frame = u32::try_from(frame)
        .ok()
        .filter(|&f| f < frames)
        .ok_or_else(|| {
            src.error(
                span.clone(),
                format!("a key's frame must be in 0..{frames} (0 to frames - 1), got {frame}"),
            )
        })?;
    if let Some(before) = before
        && frame <= before
    {
        return Err(src.error(
            span,
            format!("camera keys must be at increasing frames: {frame} comes after {before}"),
        ));
    }
    let camera = super::camera_fields(&mut ks, base, (k.position, k.look_at, k.up, k.fov));
    camera
        .basis()
        .map_err(|e| src.error(ks.of(e.key), format!("camera key: {}", e.message)))?;
    Ok(CameraKey { frame, camera })
}

/// Refuses a path whose camera between keys does not render: one that looks at itself, or
/// with up along the view, is refused here rather than at the frame (measured: a million
/// frames, the whole process that loads them and renders one, 0.19 s).
fn check_between_keys(src: &Source, sp: &Spans, path: &Animation) -> Result<()> {
    for f in 0..path.frames {
        if let Err(e) = path.camera_at(f).basis() {
            return Err(src.error(
                sp.table.clone(),
                format!("the camera of frame {f} (between keys): {}", e.message),
            ));
        }
    }
    Ok(())
}
