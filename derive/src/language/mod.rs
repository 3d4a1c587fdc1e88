//! Stage 1, the model language: what a model file says ([`model`]), its expressions
//! ([`expr`]), reading and validating it with positions for every error ([`loader`]), how its
//! free text is escaped on the way into outputs ([`escape`]), generated model families
//! ([`family`]) and robots described in URDF ([`urdf`]).

pub mod escape;
pub mod expr;
pub mod family;
pub mod loader;
pub mod model;
pub mod urdf;
