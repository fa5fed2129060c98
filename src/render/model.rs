//! Block models: OBJ files (through tobj) named per block type and size by a model map, fitted
//! to the block's box. Models change pictures only: nothing here reaches the simulation.
//!
//! A model is read once, fitted into the unit box `[0, 1]³` (z up), and kept as a triangle
//! list with a normal, texture coordinates and a colour per corner; [`super::model_split`]
//! cuts it at the bone lattice per block size and alignment.

use dentlab_components::BlockSize;
use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};

use super::assets::AssetError;

/// Most triangles a model may have once its polygons are triangulated (a documented limit:
/// every block drawn with the model draws its triangles).
pub const MAX_MODEL_TRIANGLES: usize = 65_536;
/// Largest OBJ file read (checked before reading).
pub const MAX_MODEL_FILE_BYTES: u64 = 64 << 20;

/// Where a triangle's texture comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelTexture {
    /// The block type's own texture (`textures/NAME.png`): a model without materials.
    BlockType,
    /// No texture: the material's diffuse colour alone.
    Plain,
    /// [`BlockModel::images`]`[i]`, times the material's diffuse colour.
    Image(usize),
}

/// One corner of a model triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelVertex {
    /// In the unit box `[0, 1]³`, z up (after the fit).
    pub position: Vec3,
    /// Unit normal (read, or computed where the file has none).
    pub normal: Vec3,
    /// Texture coordinates, v down the image (read, or a box projection where missing).
    pub uv: Vec2,
    /// Linear RGB diffuse colour of the material (white without one).
    pub colour: Vec3,
}

/// A model triangle, counter-clockwise seen from outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelTriangle {
    /// Its corners.
    pub corners: [ModelVertex; 3],
    /// Its texture.
    pub texture: ModelTexture,
}

/// Which way is up in the file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
pub enum Up {
    /// z up, as dentlab (the default).
    #[default]
    Z,
    /// y up (most modelling tools' OBJ export): file (x, y, z) is dentlab (x, −z, y).
    Y,
}

/// An explicit placement: `unit = file · scale + translate` (after [`Up`]), instead of the fit.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelTransform {
    /// Units of the file per unit box edge (e.g. 0.004 for a 2.5 m block modelled in cm).
    pub scale: f32,
    /// Added after scaling, in unit-box units.
    #[serde(default)]
    pub translate: [f32; 3],
}

/// A model read from an OBJ file.
#[derive(Clone, Debug)]
pub struct BlockModel {
    /// The OBJ file.
    pub path: PathBuf,
    /// Its triangles, fitted to the unit box.
    pub triangles: Vec<ModelTriangle>,
    /// Texture image files its materials name, resolved against the OBJ's folder.
    pub images: Vec<PathBuf>,
    /// What was filled in: "normals computed", "texture coordinates projected", the fit.
    pub notes: Vec<String>,
}

/// A model map: which model draws which block type, optionally per size.
#[derive(Clone, Debug)]
pub struct ModelSet {
    /// The map file.
    pub path: PathBuf,
    /// The models, in the map's order (one per distinct entry).
    pub models: Vec<BlockModel>,
    /// `(type name, size or any, model index)`, in the map's order.
    pub entries: Vec<(String, Option<BlockSize>, usize)>,
}

impl ModelSet {
    /// The model of a block type at a size: an entry for that size, else one for any size.
    pub fn model_of(&self, name: &str, size: BlockSize) -> Option<usize> {
        let exact = self.entries.iter().find(|(n, s, _)| n == name && *s == Some(size));
        let any = || self.entries.iter().find(|(n, s, _)| n == name && s.is_none());
        exact.or_else(any).map(|(_, _, m)| *m)
    }
}

/// Placeholder until the loader lands.
pub fn load_model(
    path: &Path,
    _up: Up,
    _transform: Option<ModelTransform>,
) -> Result<BlockModel, AssetError> {
    Err(AssetError::Load { path: path.to_path_buf(), why: "not yet".into() })
}
