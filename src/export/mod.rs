//! File formats fspa writes, as pure functions from artifacts to bytes (the CLI writes them to
//! disk atomically): the lossless pattern container and the PNG previews.

pub mod pattern_file;
pub mod png;
