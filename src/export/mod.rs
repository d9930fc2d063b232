//! Writing what the project makes into files other tools read: [`glb`] lays a model out as
//! glTF binary; [`character`] makes a fitted character, its texture and its motions such a
//! model.

pub mod character;
pub mod glb;
