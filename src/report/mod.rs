//! SVG figures. They only read results; text uses the generic `sans-serif` family, so any
//! browser renders it without system fonts being installed.

pub mod calibration_svg;
pub mod cracks_svg;
pub mod curve_svg;
pub mod degradation_svg;
pub mod ensemble_svg;
pub mod error_svg;
pub mod sn_svg;

pub use cracks_svg::cracks_svg;
pub use curve_svg::stress_strain_svg;
pub use degradation_svg::degradation_svg;
pub use sn_svg::sn_svg;

use crate::error::Error;

/// Converts a plotters error to the library error (used by every figure writer).
pub fn plot_err<E: std::fmt::Debug>(e: E) -> Error {
    Error::Plot(format!("{e:?}"))
}
