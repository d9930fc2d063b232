//! Writing what the project makes into files other tools read.

pub mod glb;
