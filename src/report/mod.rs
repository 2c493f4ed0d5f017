//! What the command line shows of two images, kept out of the library's public API: the heat
//! map of an error and the compare sheet. (The bench's own reports, its table, CSV and plot,
//! are in crate::bench.)

mod heat;
mod sheet;

pub use heat::difference_image;
pub use sheet::comparison_sheet;
