//! The events-only message: a tick's input events, for clients that run the same rules.
//!
//! Layout (version 1), after a 1-byte tag `0xE1`:
//!
//! ```text
//! varint tick · u8 flags (bit 0: a configuration follows the events)
//! varint events · each event in postcard (serde's field order, varint integers and enum
//!   tags, f32 as 4 little-endian bytes, strings length-prefixed)
//! if bit 0: varint text length · varint zstd frame length · zstd frame of the configuration
//!   now in force, as RON text (a `Configure` is rare and its sections vary)
//! ```

use super::codec::{Reader, WireError, Writer, zstd_compress, zstd_decompress};
use dentlab_components::config::SimulationConfiguration;
use dentlab_components::events::SimEvent;

/// First byte of an events message: kind `E`, format version 1.
pub const EVENT_MESSAGE_TAG: u8 = 0xE1;
/// Flag: the configuration in force from this tick follows the events.
pub const FLAG_CONFIG: u8 = 1;
/// The longest configuration text a decoder accepts (bytes).
pub const MAX_CONFIG_TEXT_BYTES: usize = 4 << 20;

/// A decoded events message.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct EventMessage {
    /// The tick the events are given at (0-based: applied before its systems run).
    pub tick: u64,
    /// The events, in the order given.
    pub events: Vec<SimEvent>,
    /// The configuration in force from this tick, when it changed.
    pub config: Option<SimulationConfiguration>,
}

/// Encodes a message.
pub fn encode_events(msg: &EventMessage) -> Vec<u8> {
    let mut w = Writer::default();
    w.u8(EVENT_MESSAGE_TAG);
    w.varint(msg.tick);
    w.u8(if msg.config.is_some() { FLAG_CONFIG } else { 0 });
    w.varint(msg.events.len() as u64);
    for e in &msg.events {
        // Serialising plain data to a Vec cannot fail.
        w.bytes(&postcard::to_stdvec(e).unwrap_or_default());
    }
    if let Some(c) = &msg.config {
        let text = ron::to_string(c).unwrap_or_default();
        let frame = zstd_compress(text.as_bytes(), 19);
        w.varint(text.len() as u64);
        w.varint(frame.len() as u64);
        w.bytes(&frame);
    }
    w.buf
}

/// Decodes a message; anything malformed is an error naming the byte and field. The events
/// are checked for shape only: a receiver checks their values with `SimEvent::check` under
/// its configuration, as for a replay line. A configuration must validate.
pub fn decode_events(bytes: &[u8]) -> Result<EventMessage, WireError> {
    let mut r = Reader::new(bytes, 0);
    let tag = r.u8("tag")?;
    if tag != EVENT_MESSAGE_TAG {
        return Err(WireError::Invalid {
            at: 0,
            field: "tag",
            expected: format!(
                "{EVENT_MESSAGE_TAG:#04x} (an events message, version 1), got {tag:#04x}"
            ),
        });
    }
    let tick = r.varint("tick")?;
    let at = r.at();
    let flags = r.u8("flags")?;
    if flags & !FLAG_CONFIG != 0 {
        return Err(WireError::Invalid {
            at,
            field: "flags",
            expected: format!("bit 0 only, got {flags:#04x}"),
        });
    }
    // Every event takes at least 2 bytes.
    let n = r.varint_max("events", (r.remaining() / 2) as u64)?;
    let mut events = Vec::with_capacity(n as usize);
    for _ in 0..n {
        let at = r.at();
        let rest = r.rest();
        let (e, left) = postcard::take_from_bytes::<SimEvent>(rest).map_err(|e| {
            WireError::Invalid { at, field: "event", expected: format!("an event ({e})") }
        })?;
        events.push(e);
        let used = rest.len() - left.len();
        r = Reader::new(left, at + used);
    }
    let mut config = None;
    if flags & FLAG_CONFIG != 0 {
        let len = r.varint_max("config.text_len", MAX_CONFIG_TEXT_BYTES as u64)? as usize;
        let flen = r.varint_max("config.frame_len", r.remaining() as u64)? as usize;
        let at = r.at();
        let frame = r.bytes(flen, "config")?;
        let text = zstd_decompress(frame, len, at, "config")?;
        let text = std::str::from_utf8(&text).map_err(|_| WireError::Invalid {
            at,
            field: "config",
            expected: "UTF-8 text".into(),
        })?;
        let c: SimulationConfiguration = ron::from_str(text).map_err(|e| WireError::Invalid {
            at,
            field: "config",
            expected: format!("a configuration ({e})"),
        })?;
        c.validate().map_err(|e| WireError::Invalid {
            at,
            field: "config",
            expected: format!("a valid configuration ({} problem(s))", e.0.len()),
        })?;
        config = Some(c);
    }
    r.finish("end")?;
    Ok(EventMessage { tick, events, config })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dentlab_components::events::{BlockAction, BlockEvent};
    use dentlab_components::grid::GridId;
    use glam::IVec3;

    #[test]
    fn a_destroy_event_takes_the_documented_bytes() {
        let msg = EventMessage {
            tick: 3,
            events: vec![SimEvent::Block(BlockEvent {
                grid: GridId(1),
                cell: IVec3::new(4, -1, 0),
                action: BlockAction::DestroyByDamage,
            })],
            config: None,
        };
        let bytes = encode_events(&msg);
        // tag, tick, flags, count; variant 0 (Block), grid 1, cell zigzag (8, 1, 0), action 0.
        assert_eq!(bytes, vec![0xE1, 3, 0, 1, 0, 1, 8, 1, 0, 0]);
        assert_eq!(decode_events(&bytes).unwrap(), msg);
    }

    #[test]
    fn a_configuration_change_round_trips_and_a_cut_message_is_an_error() {
        let msg = EventMessage {
            tick: 9,
            events: vec![],
            config: Some(SimulationConfiguration::standard()),
        };
        let bytes = encode_events(&msg);
        assert_eq!(decode_events(&bytes).unwrap(), msg);
        for n in 0..bytes.len() {
            assert!(decode_events(&bytes[..n]).is_err(), "cut at {n}");
        }
    }
}
