//! Readers of structural section properties from OpenFAST input files, and their conversion to
//! [`crate::beam::BeamStation`]s.
//!
//! - [`elastodyn`]: ElastoDyn blade (`BlFract, [PitchAxis,] StrcTwst, BMassDen, FlpStff,
//!   EdgStff`) and tower (`HtFract, TMassDen, TwFAStif, TwSSStif`) files, with the adjustment
//!   factors applied as ElastoDyn does. ElastoDyn has no axial or torsional stiffness, no section
//!   inertias and no offsets: the conversions take them from a stated source
//!   ([`elastodyn::MissingBladeProperties`], [`elastodyn::TowerMaterial`]).
//! - [`beamdyn`]: BeamDyn primary file (key points with the initial twist) and blade file (6 x 6
//!   stiffness and mass matrices per station).
//!
//! Every error names the file, the line (1-based; 0 when the whole file is concerned) and the
//! field.

pub mod beamdyn;
pub mod elastodyn;

// The one OpenFAST keyword-file reader lives in fwt-core (the deck reader of fwt-sim uses it too).
pub use fwt_core::openfast_file::ReadError;
pub(crate) use fwt_core::openfast_file::TextFile;

/// Linear interpolation of `values` tabulated at increasing `xs`, clamped at the ends.
pub fn interpolate(xs: &[f64], values: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return values[0];
    }
    for k in 1..xs.len() {
        if x <= xs[k] {
            let t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
            return values[k - 1] + t * (values[k] - values[k - 1]);
        }
    }
    values[values.len() - 1]
}
