//! dentlab, the application: the headless demo, the calibration report, the scenario
//! runner, the wgpu renderer and the interactive sandbox. The rules live in `dentlab_systems`, the data in
//! `dentlab_components`; nothing here feeds back into them except through events.

pub mod batch;
pub mod calibrate;
pub mod demo;
pub mod formats;
pub mod import;
pub mod output;
pub mod render;
pub mod replay;
pub mod runner;
pub mod sandbox;
pub mod scenario;
pub mod seek;
pub mod snapshot;
pub mod wire;
pub mod world;
