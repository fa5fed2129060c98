//! Fuzzes the wire decoders (docs/wire.md): any bytes decode or are refused with an error —
//! never a panic, never unbounded memory. The first byte picks the decoder (the rest is the
//! message, its tag put back), so both reach past the tag; a bone message that decodes is
//! applied to a client mirror and encoded again, which must give the same message back.
#![no_main]

use dentlab::wire::bones::BONE_MESSAGE_TAG;
use dentlab::wire::events::EVENT_MESSAGE_TAG;
use dentlab::wire::{ClientMirror, decode_bones, decode_events, encode_bones, encode_events};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else { return };
    let mut msg = Vec::with_capacity(rest.len() + 1);
    if pick & 1 == 0 {
        msg.push(BONE_MESSAGE_TAG);
        msg.extend_from_slice(rest);
        if let Ok(m) = decode_bones(&msg) {
            let mut client = ClientMirror::default();
            let _ = client.apply(&m);
            assert_eq!(decode_bones(&encode_bones(&m)).as_ref(), Ok(&m));
        }
    } else {
        msg.push(EVENT_MESSAGE_TAG);
        msg.extend_from_slice(rest);
        if let Ok(m) = decode_events(&msg) {
            let again = decode_events(&encode_events(&m));
            assert!(again.is_ok(), "a decoded events message encodes to one that decodes");
        }
    }
});
