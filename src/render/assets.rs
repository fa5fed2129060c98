//! Render assets: the armour mesh (OBJ, through tobj) and one texture per block type (PNG,
//! through image). Every failure names the file.

use super::model::{ModelSet, ModelTexture};
use std::path::{Path, PathBuf};

/// Why an asset could not be used.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    /// The file could not be read or parsed.
    #[error("{path}: {why}")]
    Load {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        why: String,
    },
    /// The file parsed but is not what the renderer needs.
    #[error("{path}: {why}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
}

/// The UVs of the six faces of the armour mesh: face `axis·2 + positive`, corners in (u, v)
/// order (0,0) (1,0) (0,1) (1,1) of the face's tangent axes `(axis+1) % 3`, `(axis+2) % 3`.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmourMesh {
    /// Per face, per corner, `[u, v]`.
    pub face_uv: [[[f32; 2]; 4]; 6],
}

impl ArmourMesh {
    /// Loads and checks an OBJ: a unit cube `[0,1]³` made of six axis-aligned faces (quads or
    /// triangle pairs) with texture coordinates.
    pub fn load(path: &Path) -> Result<Self, AssetError> {
        let opts =
            tobj::LoadOptions { single_index: true, triangulate: true, ..Default::default() };
        let (models, _) = tobj::load_obj(path, &opts)
            .map_err(|e| AssetError::Load { path: path.to_path_buf(), why: e.to_string() })?;
        let invalid = |why: String| AssetError::Invalid { path: path.to_path_buf(), why };
        let mut face_uv = [[[f32::NAN; 2]; 4]; 6];
        let mut triangles = 0;
        for m in &models {
            let mesh = &m.mesh;
            if mesh.texcoords.is_empty() {
                return Err(invalid(format!("object {:?} has no texture coordinates", m.name)));
            }
            for tri in mesh.indices.chunks_exact(3) {
                triangles += 1;
                let p = |k: usize| {
                    let i = tri[k] as usize * 3;
                    glam::Vec3::from_slice(&mesh.positions[i..i + 3])
                };
                let (a, b, c) = (p(0), p(1), p(2));
                let normal = (b - a).cross(c - a);
                let axis = normal.abs().max_position();
                if normal.length() < 1e-6
                    || (normal.abs().max_element() - normal.length()).abs() > 1e-4
                {
                    return Err(invalid(
                        "a triangle is not on a face of an axis-aligned cube".into(),
                    ));
                }
                let positive = normal[axis] > 0.0;
                let face = axis * 2 + positive as usize;
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                for (k, &idx) in tri.iter().enumerate() {
                    let pos = [a, b, c][k];
                    let on_plane = if positive { 1.0 } else { 0.0 };
                    let corner_of = |x: f32| {
                        if x.abs() < 1e-4 {
                            Some(0)
                        } else if (x - 1.0).abs() < 1e-4 {
                            Some(1)
                        } else {
                            None
                        }
                    };
                    let (Some(cu), Some(cv)) = (corner_of(pos[u]), corner_of(pos[v])) else {
                        return Err(invalid(format!(
                            "vertex {pos} is not a corner of the unit cube"
                        )));
                    };
                    if (pos[axis] - on_plane).abs() > 1e-4 {
                        return Err(invalid(format!(
                            "vertex {pos} is not on the unit cube's face"
                        )));
                    }
                    let t = idx as usize * 2;
                    let Some(uv) = mesh.texcoords.get(t..t + 2) else {
                        return Err(invalid("a vertex has no texture coordinate".into()));
                    };
                    // OBJ's v runs up the image; textures are stored top row first.
                    face_uv[face][cu + 2 * cv] = [uv[0], 1.0 - uv[1]];
                }
            }
        }
        if triangles != 12 {
            return Err(invalid(format!("expected a cube of 12 triangles, found {triangles}")));
        }
        for (f, corners) in face_uv.iter().enumerate() {
            if corners.iter().flatten().any(|x| !x.is_finite()) {
                let name = ["-x", "+x", "-y", "+y", "-z", "+z"][f];
                return Err(invalid(format!("face {name} does not cover its four corners")));
            }
        }
        Ok(Self { face_uv })
    }
}

/// Edge of every armour texture layer (textures of other sizes are resized to it).
pub const TEXTURE_EDGE: u32 = 64;

/// One RGBA8 (sRGB) image per block type, all [`TEXTURE_EDGE`] square.
#[derive(Clone, Debug)]
pub struct TextureLayers {
    /// Type names, in layer order.
    pub names: Vec<String>,
    /// Pixels, layer after layer, rows top first.
    pub rgba: Vec<u8>,
}

/// Loads `dir/NAME.png` for every name, in order.
pub fn load_textures(dir: &Path, names: &[String]) -> Result<TextureLayers, AssetError> {
    let mut layers = TextureLayers { names: Vec::new(), rgba: Vec::new() };
    for name in names {
        layers.push_image(name, &dir.join(format!("{name}.png")))?;
    }
    Ok(layers)
}

/// Most texture layers: block types, one plain layer and the models' images (the array
/// layers every wgpu device offers).
pub const MAX_TEXTURE_LAYERS: usize = 256;

impl TextureLayers {
    /// Appends the image at `path` as a layer named `name`; returns its layer.
    pub fn push_image(&mut self, name: &str, path: &Path) -> Result<u32, AssetError> {
        if self.names.len() >= MAX_TEXTURE_LAYERS {
            return Err(AssetError::Invalid {
                path: path.to_path_buf(),
                why: format!("more than {MAX_TEXTURE_LAYERS} textures in all"),
            });
        }
        let img = image::open(path)
            .map_err(|e| AssetError::Load { path: path.to_path_buf(), why: e.to_string() })?
            .to_rgba8();
        let img = if img.dimensions() == (TEXTURE_EDGE, TEXTURE_EDGE) {
            img
        } else {
            image::imageops::resize(
                &img,
                TEXTURE_EDGE,
                TEXTURE_EDGE,
                image::imageops::FilterType::Triangle,
            )
        };
        self.rgba.extend_from_slice(img.as_raw());
        self.names.push(name.to_string());
        Ok(self.names.len() as u32 - 1)
    }

    /// Appends a white layer (textureless materials: their colour alone); returns its layer.
    pub fn push_white(&mut self) -> u32 {
        let edge = TEXTURE_EDGE as usize;
        self.rgba.extend(std::iter::repeat_n(255u8, edge * edge * 4));
        self.names.push("(plain)".into());
        self.names.len() as u32 - 1
    }
}

/// Where the shipped assets are: `DENTLAB_ASSETS` if set, else `assets/` of this source tree.
pub fn default_asset_dir() -> PathBuf {
    std::env::var_os("DENTLAB_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"))
}

/// Everything the renderer loads from disk.
#[derive(Clone, Debug)]
pub struct RenderAssets {
    /// The armour mesh's face UVs.
    pub mesh: ArmourMesh,
    /// One texture per block type, then (with models) a plain layer and the models' images.
    pub textures: TextureLayers,
    /// The block models, if a model map was given.
    pub models: Option<Models>,
}

/// A model set with its textures placed in the texture layers.
#[derive(Clone, Debug)]
pub struct Models {
    /// The models and the map.
    pub set: ModelSet,
    /// Per model, the layer of each of its images.
    pub image_layers: Vec<Vec<u32>>,
    /// The plain (white) layer.
    pub plain_layer: u32,
}

impl Models {
    /// The texture layer of a model's triangle texture
    /// ([`super::model_split::BLOCK_TYPE_LAYER`] for the block type's own).
    pub fn layer_of(&self, model: usize, t: ModelTexture) -> u32 {
        match t {
            ModelTexture::BlockType => super::model_split::BLOCK_TYPE_LAYER,
            ModelTexture::Plain => self.plain_layer,
            ModelTexture::Image(i) => self.image_layers[model][i],
        }
    }
}

impl RenderAssets {
    /// Loads `meshes/armour_cube.obj` and `textures/NAME.png` for each type name from `dir`.
    pub fn load(dir: &Path, type_names: &[String]) -> Result<Self, AssetError> {
        let mesh = ArmourMesh::load(&dir.join("meshes").join("armour_cube.obj"))?;
        let textures = load_textures(&dir.join("textures"), type_names)?;
        Ok(Self { mesh, textures, models: None })
    }

    /// The same assets drawing blocks with `set`'s models: their images become texture
    /// layers. Fails (naming the image) where an image cannot be read.
    pub fn with_models(mut self, set: ModelSet) -> Result<Self, AssetError> {
        let plain_layer = self.textures.push_white();
        let mut image_layers = Vec::with_capacity(set.models.len());
        for m in &set.models {
            let mut layers = Vec::with_capacity(m.images.len());
            for img in &m.images {
                let name = img.display().to_string();
                let layer = self.textures.push_image(&name, img).map_err(|e| match e {
                    AssetError::Load { path, why } => AssetError::Load {
                        path,
                        why: format!("{why} (a texture of {})", m.path.display()),
                    },
                    other => other,
                })?;
                layers.push(layer);
            }
            image_layers.push(layers);
        }
        self.models = Some(Models { set, image_layers, plain_layer });
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_cube_maps_every_face_onto_the_whole_texture() {
        let m = ArmourMesh::load(&default_asset_dir().join("meshes/armour_cube.obj")).unwrap();
        for corners in m.face_uv {
            assert_eq!(corners, [[0.0, 1.0], [1.0, 1.0], [0.0, 0.0], [1.0, 0.0]]);
        }
    }

    #[test]
    fn shipped_textures_load_for_both_armour_types() {
        let names = vec!["light_armor".to_string(), "heavy_armor".to_string()];
        let t = load_textures(&default_asset_dir().join("textures"), &names).unwrap();
        assert_eq!(t.rgba.len(), 2 * 64 * 64 * 4);
        assert_ne!(t.rgba[..64 * 64 * 4], t.rgba[64 * 64 * 4..]);
    }
}
