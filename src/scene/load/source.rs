//! Where in the scene file a value was written: byte spans turned into `file:line:column`
//! errors, and the spans of a table's keys.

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
