//! # flagellum-core
//!
//! The pure-Rust engine of flagellum: a planar N-link flagellum swimmer in a
//! low-Reynolds (resistive force theory) or medium-Reynolds (added mass and
//! inertia) fluid, beating waveforms and their discretization into joint
//! references, fluid velocity fields and ODE integrators.
//!
//! Symbols and equation numbers follow `shared/spec/MODEL.md` (thesis numbers in
//! brackets). Units are SI (m, s, kg, N, rad).
#![deny(missing_docs)]

pub mod actuator;
pub mod cardio;
pub mod config;
pub mod drive;
pub mod env;
pub mod error;
pub mod fluid;
pub mod follow;
pub mod fractional;
pub mod guidance;
pub mod integrate;
pub mod interrupt;
pub mod joint_control;
pub mod sim;
pub mod swimmer;
pub mod waveform;

mod shared_table;

pub use error::{Error, Result};
