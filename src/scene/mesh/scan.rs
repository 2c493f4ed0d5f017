//! The faces of an OBJ file read a second time from its text, for what tobj does not keep:
//! which position each corner shares, which faces give normals, the `usemtl` names.

/// The faces of an OBJ file as its text has them, one entry per triangle in tobj's order
/// (file order, polygons fanned from their first corner): what tobj does not keep.
pub(super) struct Scan {
    /// The OBJ position index (0-based) of each corner, shared between the groups tobj
    /// splits a file into, so that normals are summed across them.
    pub(super) corners: Vec<[usize; 3]>,
    /// Whether the face gives every corner a normal (`f 1//1 2//2 3//3`).
    pub(super) has_vn: Vec<bool>,
    /// How many positions (`v` lines) the file has.
    pub(super) positions: usize,
    /// The name of every `usemtl` line.
    pub(super) usemtl: Vec<String>,
}

/// [`Scan`] of the OBJ text, which tobj has read already (so it is well-formed); `triangles`
/// is how many tobj made, which the scan must match.
pub(super) fn scan(bytes: &[u8], triangles: usize) -> Result<Scan, String> {
    let mut s = Scan {
        corners: Vec::with_capacity(triangles),
        has_vn: Vec::with_capacity(triangles),
        positions: 0,
        usemtl: Vec::new(),
    };
    let mismatch = || "malformed OBJ: its faces could not be read a second time alike".to_string();
    let mut corner = Vec::new();
    for line in bytes.split(|&b| b == b'\n') {
        let line = String::from_utf8_lossy(line);
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => s.positions += 1,
            // tobj reads `l` lines as faces too (those of three or more corners).
            Some("f") | Some("l") => {
                corner.clear();
                for w in words {
                    let mut parts = w.split('/');
                    let v: isize = parts
                        .next()
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(mismatch)?;
                    let vn = parts.nth(1).is_some_and(|n| !n.is_empty());
                    // Negative indices count back from the last position read, as in tobj.
                    let v = if v < 0 {
                        s.positions as isize + v
                    } else {
                        v - 1
                    };
                    corner.push((usize::try_from(v).map_err(|_| mismatch())?, vn));
                }
                for k in 2..corner.len() {
                    // (A positive index may name a position written further down, as tobj
                    // allows: every index is checked once the file is read.)
                    let c = [corner[0], corner[k - 1], corner[k]];
                    s.corners.push(c.map(|(v, _)| v));
                    s.has_vn.push(c.iter().all(|(_, vn)| *vn));
                }
            }
            Some("usemtl") => {
                let name = line.split_once(' ').map_or("", |(_, n)| n.trim());
                s.usemtl.push(name.to_string());
            }
            _ => {}
        }
    }
    if s.corners.len() != triangles || s.corners.iter().flatten().any(|&v| v >= s.positions) {
        return Err(mismatch());
    }
    Ok(s)
}
