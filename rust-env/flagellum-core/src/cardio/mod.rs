//! The electrical cardiovascular model of the thesis (MODEL.md section 8;
//! thesis Sections 2.4.4, 5.3 and Appendix B): left ventricle with a
//! time-varying elastance, mitral and aortic valves, ascending and descending
//! aorta, and the left common carotid branch; its settled beat and the
//! hemodynamic indices of Tables 6.7 and 6.8; the hydraulic piston-pump
//! platform and its controllers.
//!
//! Units: mmHg, ml, s (the thesis's clinical units).

pub mod beat;
pub mod elastance;
pub mod indices;
pub mod model;
pub mod params;
pub mod platform;

pub use beat::{FlowSite, SettledBeat, settled_beat};
pub use elastance::{Elastance, ElastanceKind, ElastanceShapes, MittagLefflerShape};
pub use indices::{BeatSamples, HemoIndices, espvr_fit};
pub use model::CvsModel;
pub use params::{CvsNumerics, CvsParams, InitialState, Method};
pub use platform::{Controller, PlatformBeat, PlatformConfig, Reference, platform_beat};
