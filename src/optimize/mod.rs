//! Orientation optimisation: the orientation field of each face that makes the pillow inflate
//! into the target shape (the seed paper's Theory section).

pub mod mma;
