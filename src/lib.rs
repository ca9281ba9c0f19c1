#![doc = include_str!("crate_doc.md")]

pub mod analysis;
pub mod classify;
pub mod cli;
pub mod gpu;
pub mod integrate;
pub mod model;
pub mod output;
pub mod plot;
pub mod progress;
pub mod sweep;
