//! Shapes built from parameters rather than files: test subjects whose right answer is known.

mod cylinder;

pub use cylinder::Cylinder;
