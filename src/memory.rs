//! How much memory a command may plan to use, and the estimates it is checked against
//! ([`crate::Work::memory_estimate`], [`crate::Scene::parse_memory_estimate`],
//! [`MESH_BYTES_PER_BYTE`]); what no estimate foresees ends in one line (the binary's
//! allocator, `whitted::oom`).

use crate::{Error, Result};

/// Peak memory of loading an OBJ file, per byte of the file: measured 5.5 (a 37.5 MB file of
/// 1e6 triangles: 206 MB at the peak of a CPU render of it), so 8.
pub const MESH_BYTES_PER_BYTE: u64 = 8;

/// Peak memory of loading an OBJ file per triangle its faces make (polygons fanned), flat
/// and smooth: measured 280 and 510 B (a face of 1e6 references to 1,000 positions, 3.9 MB:
/// 279 and 511 MB), 330 and 530 B (2e5 pentagons), so 360 and 560. With
/// [`MESH_BYTES_PER_BYTE`], the larger of the two estimates counts: a file of few positions
/// and long faces is light in bytes and heavy in triangles.
pub const MESH_BYTES_PER_TRIANGLE: u64 = 360;
/// See [`MESH_BYTES_PER_TRIANGLE`].
pub const SMOOTH_MESH_BYTES_PER_TRIANGLE: u64 = 560;

/// Bytes one material of an MTL file takes while it is read (tobj's record with its maps,
/// its name in two maps, the scene material made from it): measured 1,240 with the whole
/// process's peak (300k materials of one `Kd` each: 373 MB, tests/memory.rs), so 1,400.
pub const MTL_BYTES_PER_MATERIAL: u64 = 1400;

/// The memory a command may plan to use: WHITTED_MAX_MEMORY (bytes, or with a K, M or G
/// suffix) if set, else what the kernel reports as available (MemAvailable); None where
/// neither is known.
pub fn available() -> Result<Option<u64>> {
    if let Some(raw) = std::env::var_os("WHITTED_MAX_MEMORY") {
        let Some(v) = raw.to_str() else {
            return Err(Error::Environment(format!(
                "WHITTED_MAX_MEMORY={}: not UTF-8; expected bytes, or a number with K, M or G",
                crate::escape(&raw.to_string_lossy(), 40)
            )));
        };
        let bad = || {
            Error::Environment(format!(
                "WHITTED_MAX_MEMORY={}: expected bytes, or a number with K, M or G",
                crate::escape(v, 40)
            ))
        };
        let t = v.trim();
        let (digits, unit) = match t.char_indices().last() {
            Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c.to_ascii_uppercase()),
            _ => (t, 'B'),
        };
        let scale: u64 = match unit {
            'B' => 1,
            'K' => 1 << 10,
            'M' => 1 << 20,
            'G' => 1 << 30,
            _ => return Err(bad()),
        };
        let n: u64 = digits.trim().parse().map_err(|_| bad())?;
        return Ok(Some(n.saturating_mul(scale)));
    }
    let Ok(info) = std::fs::read_to_string("/proc/meminfo") else {
        return Ok(None);
    };
    Ok(info
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .map(|kb| kb * 1024))
}

/// Bytes as GiB, for messages.
pub fn gib(bytes: u64) -> f64 {
    bytes as f64 / (1u64 << 30) as f64
}

/// Bytes for messages: in GiB from 1 GiB up (one decimal), in MiB below (so that a limit of
/// 10M does not read "0.0 GiB").
pub fn amount(bytes: u64) -> String {
    if bytes >= 1 << 30 {
        format!("{:.1} GiB", gib(bytes))
    } else {
        format!("{:.1} MiB", bytes as f64 / (1u64 << 20) as f64)
    }
}

/// `Err` with a line naming `what`, when `need` bytes are more than [`available`].
pub fn check(what: &str, need: u64) -> Result<()> {
    if let Some(have) = available()?
        && need > have
    {
        return Err(Error::Limits(format!(
            "{what} needs about {} of memory, more than the {} available (set WHITTED_MAX_MEMORY to change the limit)",
            amount(need),
            amount(have)
        )));
    }
    Ok(())
}

/// This process's peak resident memory so far, in bytes (VmHWM of /proc/self/status), where
/// the kernel tells it.
pub fn peak() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse::<u64>()
        .ok()?;
    Some(kb * 1024)
}

/// `, peak 23.4 MB` for a summary line, or nothing where the peak is not known.
pub fn peak_note() -> String {
    peak().map_or(String::new(), |b| {
        format!(", peak {:.1} MB", b as f64 / 1e6)
    })
}
