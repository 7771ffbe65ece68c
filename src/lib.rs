#![doc = include_str!("../README.md")]
//!
//! The facade re-exports the workspace crates under short names.

pub use taraz_align as align;
pub use taraz_earth as earth;
pub use taraz_filter as filter;
pub use taraz_imu as imu;
pub use taraz_scenario as scenario;
pub use taraz_sins as sins;
