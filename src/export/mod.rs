//! Writing what the project makes into files other tools read.

pub mod character;
pub mod glb;
