//! File formats fspa writes, as pure functions from artifacts to bytes (the CLI writes them to
//! disk atomically): the lossless pattern container, the PNG previews, and the layered drawings
//! (laser DXF/SVG, heat-press layout) behind one writer trait, and the operator's job sheet
//! ([`jobsheet`]) that gathers them on one page.

pub mod csv;
pub mod drawing;
pub mod inp;
pub mod jobsheet;
pub mod outputs;
pub mod pattern_file;
pub mod plot;
pub mod png;
pub mod shape;
pub mod stitches;
