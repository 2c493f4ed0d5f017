//! The values of `render`'s `--frames` and `--shard`.

/// `--frames A..B`, `A..=B` or `K`, as the half-open range of frames.
pub(super) fn parse_frames(s: &str) -> Result<std::ops::Range<u32>, String> {
    let form = || {
        format!(
            "expected A..B (frames A to B - 1), A..=B or K (whole numbers, e.g. 0..8), got `{s}`"
        )
    };
    let number = |t: &str| t.trim().parse::<u32>().map_err(|_| form());
    let range = if let Some((a, b)) = s.split_once("..=") {
        number(a)?..number(b)?.checked_add(1).ok_or_else(form)?
    } else if let Some((a, b)) = s.split_once("..") {
        number(a)?..number(b)?
    } else {
        let k = number(s)?;
        k..k.checked_add(1).ok_or_else(form)?
    };
    if range.is_empty() {
        return Err(format!("`{s}` holds no frame: B must be past A"));
    }
    Ok(range)
}

/// `--shard I/N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Shard {
    pub(super) index: usize,
    pub(super) count: usize,
}

pub(super) fn parse_shard(s: &str) -> Result<Shard, String> {
    let form = || format!("expected I/N (whole numbers with 0 <= I < N, e.g. 0/4), got `{s}`");
    let (i, n) = s.split_once('/').ok_or_else(form)?;
    let (Ok(index), Ok(count)) = (i.trim().parse::<usize>(), n.trim().parse::<usize>()) else {
        return Err(form());
    };
    if count == 0 {
        return Err(format!("`{s}`: N must be at least 1"));
    }
    if index >= count {
        return Err(format!(
            "`{s}`: I must be less than N (the shards of {count} are 0 to {})",
            count - 1
        ));
    }
    Ok(Shard { index, count })
}
