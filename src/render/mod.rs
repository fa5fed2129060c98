//! The wgpu renderer: block grids skinned by their bone lattice in the vertex shader, drawn
//! offscreen (PNG pictures, tests, benchmarks; in the sandbox window on eframe's own device,
//! into a texture egui samples).
//!
//! - [`mesh`]: visible block faces cut at the lattice lines, built on the CPU when blocks
//!   change.
//! - [`bones`]: the lattice on the GPU, uploaded by dirty chunks (the boxes each tick wrote,
//!   read after the tick).
//! - [`assets`]: the armour mesh (OBJ) and textures (PNG).
//! - [`renderer`]: the renderer, one file per part (pipelines, textures, following a world,
//!   models, drawing and read-back, gizmos, the world's bounds); [`camera`], [`legend`].
//! - [`gpu`]: the device (its own, or one shared with the window).
//! - [`headless`]: `dentlab run SCENARIO --png FILE`.
//!
//! The renderer reads the simulation and never writes it.

pub mod assets;
pub mod bones;
pub mod camera;
pub mod gpu;
pub mod headless;
pub mod legend;
pub mod mesh;
pub mod model;
pub mod model_split;
pub mod renderer;

pub use assets::{AssetError, RenderAssets};
pub use camera::Camera;
pub use gpu::{Gpu, GpuError, gpu_or_skip};
pub use renderer::{Renderer, UploadStats};

/// How faces are coloured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum View {
    /// Textured, lit by one light and a sky.
    #[default]
    Shaded,
    /// Colour by offset length (blue at rest, red at the largest), with a legend.
    Heatmap,
    /// Faded faces, bone points and offset arrows.
    Gizmos,
    /// The face quads' edges: how faces are cut at the lattice.
    Wireframe,
    /// Colour by the trigger that moved the nearby bones last.
    Cause,
}

impl View {
    /// The shader's code for the view.
    pub fn code(self) -> u32 {
        self as u32
    }
}
