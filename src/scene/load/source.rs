//! Where in the scene file a value was written: byte spans turned into `file:line:column`
//! errors, the spans of a table's keys, and the hint for a key left in the wrong table.

use std::ops::Range;

use super::raw::S;
use crate::Error;

/// Turns byte offsets into `file:line:column` errors.
pub(super) struct Source<'a> {
    pub(super) text: &'a str,
    pub(super) origin: &'a str,
}

impl Source<'_> {
    pub(super) fn error(&self, span: Range<usize>, message: impl Into<String>) -> Error {
        let at = span.start.min(self.text.len());
        let before = &self.text[..floor_char_boundary(self.text, at)];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        Error::Scene {
            origin: self.origin.to_string(),
            line,
            column,
            message: message.into(),
        }
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The spans of a table's keys, so that a [`FieldError`](crate::scene::FieldError) can point at the value at fault.
pub(super) struct Spans {
    pub(super) table: Range<usize>,
    keys: Vec<(&'static str, Range<usize>)>,
}

impl Spans {
    pub(super) fn new(table: Range<usize>) -> Spans {
        Spans {
            table,
            keys: Vec::new(),
        }
    }

    pub(super) fn of(&self, key: &str) -> Range<usize> {
        self.keys
            .iter()
            .find(|(k, _)| *k == key)
            .map_or(self.table.clone(), |(_, s)| s.clone())
    }

    /// Takes the value of an optional key, remembering where it was written.
    pub(super) fn take<T>(&mut self, key: &'static str, value: S<T>) -> Option<T> {
        value.map(|v| {
            self.keys.push((key, v.span()));
            v.into_inner()
        })
    }
}

/// The keys of each table, for the hint on a key found in the wrong one.
const TABLE_KEYS: [(&str, &[&str]); 7] = [
    ("[camera]", &["position", "look_at", "up", "fov"]),
    ("[animation]", &["frames", "interpolation"]),
    (
        // Its other keys are [camera]'s, which the hint names already.
        "[[camera.keys]]",
        &["frame"],
    ),
    (
        "[render]",
        &[
            "width",
            "height",
            "samples",
            "max_depth",
            "background",
            "ambient",
            "min_weight",
            "accel",
            "png",
        ],
    ),
    (
        "[[objects]]",
        &[
            "center", "radius", "point", "normal", "vertices", "corner", "u", "v", "file", "mesh",
        ],
    ),
    ("[[lights]]", &["position", "color", "intensity"]),
    (
        "[materials.NAME]",
        &[
            "color",
            "ambient",
            "ior",
            "fresnel",
            "tint",
            "shininess",
            "specular",
            "diffuse",
            "checker",
        ],
    ),
];

/// `message` of an unknown field, with a hint when the field belongs to another table: a
/// deleted `[camera]` header leaves its keys in the table above, where they are unknown.
pub(super) fn misplaced_hint(message: &str) -> String {
    let field = message
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split('`').next());
    let Some(field) = field else {
        return message.to_string();
    };
    let tables: Vec<&str> = TABLE_KEYS
        .iter()
        .filter(|(_, keys)| keys.contains(&field))
        .map(|(table, _)| *table)
        .collect();
    if tables.is_empty() {
        return message.to_string();
    }
    format!(
        "{message}; `{field}` belongs in {}: is its table header missing above it?",
        tables.join(" or ")
    )
}
