//! Wire encodings for multiplayer sync (docs/wire.md): what it would cost a server to keep
//! clients' dents equal.
//!
//! - [`events`]: the tick's input events, for clients that run the same rules.
//! - [`bones`]: the bones whose quantised value changed, for clients that do not simulate
//!   (or to repair a desync): quantised absolute values, indices by chunk and delta-coded,
//!   the body zstd-compressed when that is smaller.
//! - [`se1`]: the baseline, Space Engineers 1's dense 3-byte boxes for the same changes.
//! - [`measure`]: a per-run measurer that keeps what clients have and encodes every tick.

pub mod bones;
pub mod codec;
pub mod events;
pub mod measure;
pub mod range;
pub mod se1;

pub use bones::{BoneMessage, ClientMirror, GridBones, decode_bones, encode_bones};
pub use codec::WireError;
pub use events::{EventMessage, decode_events, encode_events};
pub use measure::{TickWire, WireMeasurer, WireTotals};
