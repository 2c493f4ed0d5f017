//! What the command line shows of images and measurements, kept out of the library's public
//! API: the heat map of an error and the compare sheet, and the bench's rows as a text table,
//! as CSV and as the error-against-time plot.

#[cfg(feature = "gpu")]
pub(crate) mod bench;
mod heat;
#[cfg(feature = "gpu")]
mod plot;
mod sheet;
#[cfg(feature = "gpu")]
mod table;

pub use heat::difference_image;
pub use sheet::comparison_sheet;
