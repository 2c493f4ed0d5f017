//! Rows as a text table in aligned columns and as CSV, each kind of row described once: its
//! columns (title, width, alignment), its CSV fields, and how one row fills either.

/// A column of a text table.
pub(crate) struct Column {
    /// The header's text.
    pub title: &'static str,
    /// Characters the column takes (wider cells are not cut).
    pub width: usize,
    /// Left-aligned (names) rather than right-aligned (numbers).
    pub left: bool,
}

/// A [`Column`]: its title, its width and whether it is left-aligned.
pub(crate) const fn column(title: &'static str, width: usize, left: bool) -> Column {
    Column { title, width, left }
}

/// A kind of row shown as a line of a text table and as a line of CSV.
pub(crate) trait Table {
    /// The text table's columns.
    const COLUMNS: &'static [Column];
    /// The CSV header's field names.
    const FIELDS: &'static [&'static str];
    /// The row's text cells, one per column of [`Table::COLUMNS`].
    fn cells(&self) -> Vec<String>;
    /// The row's CSV values, one per field of [`Table::FIELDS`].
    fn values(&self) -> Vec<String>;
}

/// The text table's header line.
pub(crate) fn header<T: Table>() -> String {
    aligned(T::COLUMNS, T::COLUMNS.iter().map(|c| c.title.to_string()))
}

/// `row` as a line of the text table, under [`header`].
pub(crate) fn line<T: Table>(row: &T) -> String {
    aligned(T::COLUMNS, row.cells())
}

/// The rows as CSV, one line per row under the header, every line ending in a line break.
pub(crate) fn csv<T: Table>(rows: &[T]) -> String {
    let mut out = T::FIELDS.join(",");
    out.push('\n');
    for r in rows {
        out.push_str(&r.values().join(","));
        out.push('\n');
    }
    out
}

/// The cells padded to their columns' widths and joined by one space.
fn aligned(columns: &[Column], cells: impl IntoIterator<Item = String>) -> String {
    let padded: Vec<String> = columns
        .iter()
        .zip(cells)
        .map(|(c, text)| {
            if c.left {
                format!("{text:<w$}", w = c.width)
            } else {
                format!("{text:>w$}", w = c.width)
            }
        })
        .collect();
    padded.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Pair(&'static str, f64);

    impl Table for Pair {
        const COLUMNS: &'static [Column] = &[column("name", 6, true), column("value", 7, false)];
        const FIELDS: &'static [&'static str] = &["name", "value"];
        fn cells(&self) -> Vec<String> {
            vec![self.0.to_string(), format!("{:.2}", self.1)]
        }
        fn values(&self) -> Vec<String> {
            vec![self.0.to_string(), format!("{:.3}", self.1)]
        }
    }

    #[test]
    fn columns_pad_names_left_and_numbers_right() {
        assert_eq!(header::<Pair>(), "name     value");
        assert_eq!(line(&Pair("a", 1.5)), "a         1.50");
        assert_eq!(line(&Pair("toolong", 12345.0)), "toolong 12345.00");
        assert_eq!(
            csv(&[Pair("a", 1.5), Pair("b", 2.0)]),
            "name,value\na,1.500\nb,2.000\n"
        );
        assert_eq!(csv::<Pair>(&[]), "name,value\n");
    }
}
