//! Dynamics of the thesis' unicycle models, generated from `models/` (see the codegen crate).
#![no_std]
#![forbid(unsafe_code)]
