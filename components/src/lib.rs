#![doc = include_str!("../README.md")]

pub mod block;
pub mod bones;
pub mod canonical;
pub mod changes;
pub mod chunked;
pub mod config;
pub mod delta;
pub mod events;
pub mod falloff;
pub mod grid;
pub mod hash;
pub mod limits;
pub mod placement;
pub mod world;

pub use block::*;
pub use bones::*;
pub use config::*;
pub use delta::*;
pub use events::*;
pub use falloff::Falloff;
pub use grid::*;
pub use hash::{
    StateHashVersion, StateHasher, state_digest, state_digest_v, state_hash, state_hash_v,
};
pub use placement::{AxisRotation, Direction, GridPlacement};
pub use world::*;

/// Everything a system or app usually needs.
pub mod prelude {
    pub use crate::block::*;
    pub use crate::bones::*;
    pub use crate::config::*;
    pub use crate::delta::*;
    pub use crate::events::*;
    pub use crate::falloff::Falloff;
    pub use crate::grid::*;
    pub use crate::hash::{
        StateHashVersion, StateHasher, state_digest, state_digest_v, state_hash, state_hash_v,
    };
    pub use crate::world::*;
}
