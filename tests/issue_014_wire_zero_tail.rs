//! A bone-state message whose coded body is almost all zero bits (eleven grids, one bone that
//! moved and one at rest) was re-encoded with every trailing zero byte dropped, but the
//! decoder reads at most `MAX_PADDING` (8) zeros past the end: the encoder's own message did
//! not decode ("cut short: coded body"). Found by the `wire_decoder` fuzz target.

use dentlab::wire::{decode_bones, encode_bones};

#[test]
fn a_coded_body_of_zero_bits_decodes_after_encoding() {
    // Tag 0xB1, tick 0, flags 2 (range-coded body), body 3a 00: the fuzzer's input.
    let found =
        decode_bones(&[0xB1, 0x00, 0x02, 0x3a, 0x00]).expect("the fuzzer's message decodes");
    assert_eq!(found.grids.len(), 11, "grids 0..=10");
    let again = encode_bones(&found);
    assert_eq!(decode_bones(&again).as_ref(), Ok(&found), "its encoding decodes to it");
}
