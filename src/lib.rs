#![doc = include_str!("crate_doc.md")]
#![warn(missing_docs)]

pub mod analysis;
pub mod atlas;
pub mod bench;
pub mod classify;
pub mod engine;
pub mod gpu;
pub mod integrate;
pub mod model;
pub mod output;
pub mod paper;
pub mod plot;
pub mod run;
pub mod stability;
pub mod sweep;
