//! Range-and-bearing message formats of the knowledge exchange (sections 6 and 7).
//!
//! Two payloads, told apart by their first byte:
//!
//! - **Learned objects** (`exchange learned`): `b'L'`, then a bitset, least significant bit
//!   first: bit `i % 8` of byte `1 + i / 8` is set when observation column `i` is learned
//!   (`B(Target, i) = learned`). Trailing zero bytes are not sent, so the study's 16 objects
//!   take at most 3 bytes. At most [`MAX_LEARNED_OBJECTS`] (= 8 x 15 = 120) columns fit;
//!   columns beyond that are silently not sent (receivers can still learn them by labelling
//!   themselves); [`encode_learned`] reports how many were dropped.
//! - **Room estimate** (`exchange estimate`): `b'E'`, the estimated state as `u16`
//!   little-endian, the confidence as `f32` little-endian bits: 7 bytes.
//!
//! Anything else (another tag, a wrong length, a confidence outside `[0, 1]` or NaN) decodes
//! to `None` and is ignored by receivers.

use crate::sim::frame::{MAX_PAYLOAD, Payload};

/// First byte of a learned-objects message.
pub const TAG_LEARNED: u8 = b'L';
/// First byte of a room-estimate message.
pub const TAG_ESTIMATE: u8 = b'E';
/// Largest number of observation columns a learned-objects message can carry.
pub const MAX_LEARNED_OBJECTS: usize = (MAX_PAYLOAD - 1) * 8;

/// Bytes after the tag of a full payload.
const MAX_PAYLOAD_REST: usize = MAX_PAYLOAD - 1;

/// A set of learned observation columns as carried by a message (a copy, no allocation).
///
/// NOTE: held as the two words receivers merge (column `o` is bit `o % 64` of word
/// `o / 64`), read from the payload in one load: a byte array copied by its runtime length
/// and then into words made decoding 41% of a learning robot's knowledge step in the
/// learning-swarm bench (most inboxes hold relays every tick).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LearnedSet {
    /// The payload's bytes after the tag, little-endian; zero beyond them.
    words: [u64; 2],
    /// Their number.
    len: u8,
}

impl LearnedSet {
    /// Whether column `observation` is in the set.
    pub fn contains(&self, observation: usize) -> bool {
        observation / 8 < self.len as usize
            && self.words[observation / 64] & (1 << (observation % 64)) != 0
    }
    /// The columns in the set, ascending.
    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.len as usize * 8).filter(|&o| self.contains(o))
    }
    /// The set as a bitset of two words: column `o` is bit `o % 64` of word `o / 64`.
    pub fn words(&self) -> [u64; 2] {
        self.words
    }
    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.words == [0, 0]
    }
}

/// A decoded knowledge message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Message {
    Learned(LearnedSet),
    Estimate { state: u16, confidence: f32 },
}

/// Encodes the learned columns yielded by `learned` (any order, duplicates allowed). Returns
/// the payload and the number of columns that did not fit (index >= [`MAX_LEARNED_OBJECTS`]).
pub fn encode_learned(learned: impl IntoIterator<Item = usize>) -> (Payload, usize) {
    let mut bytes = [0u8; MAX_PAYLOAD];
    bytes[0] = TAG_LEARNED;
    let mut used = 1;
    let mut dropped = 0;
    for o in learned {
        if o >= MAX_LEARNED_OBJECTS {
            dropped += 1;
            continue;
        }
        bytes[1 + o / 8] |= 1 << (o % 8);
        used = used.max(2 + o / 8);
    }
    (
        Payload {
            len: used as u8,
            bytes,
        },
        dropped,
    )
}

/// Encodes a room estimate.
pub fn encode_estimate(state: u16, confidence: f32) -> Payload {
    let mut bytes = [0u8; MAX_PAYLOAD];
    bytes[0] = TAG_ESTIMATE;
    bytes[1..3].copy_from_slice(&state.to_le_bytes());
    bytes[3..7].copy_from_slice(&confidence.to_le_bytes());
    Payload { len: 7, bytes }
}

/// Decodes a payload; `None` for anything that is not a well-formed knowledge message.
pub fn decode(payload: &Payload) -> Option<Message> {
    let data = payload.bytes.get(..payload.len as usize)?;
    match *data.first()? {
        TAG_LEARNED => {
            // The bytes after the tag, then only the payload's (the rest of the array may
            // hold anything).
            let len = data.len() - 1;
            let rest = u128::from_le_bytes(payload.bytes) >> 8;
            let rest = match len {
                0..MAX_PAYLOAD_REST => rest & ((1u128 << (8 * len)) - 1),
                _ => rest,
            };
            Some(Message::Learned(LearnedSet {
                words: [rest as u64, (rest >> 64) as u64],
                len: len as u8,
            }))
        }
        TAG_ESTIMATE if data.len() == 7 => {
            let state = u16::from_le_bytes([data[1], data[2]]);
            let confidence = f32::from_le_bytes([data[3], data[4], data[5], data[6]]);
            (0.0..=1.0)
                .contains(&confidence)
                .then_some(Message::Estimate { state, confidence })
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_hold_the_same_columns_as_iter() {
        let sets: [&[usize]; 5] = [&[], &[0], &[3, 7, 8, 63, 64, 65], &[119], &[1, 50, 100]];
        for cols in sets {
            let (payload, dropped) = encode_learned(cols.iter().copied());
            assert_eq!(dropped, 0);
            let Some(Message::Learned(set)) = decode(&payload) else {
                panic!("a learned message");
            };
            let w = set.words();
            let from_words: Vec<usize> = (0..128)
                .filter(|&o| w[o / 64] >> (o % 64) & 1 == 1)
                .collect();
            assert_eq!(from_words, set.iter().collect::<Vec<_>>(), "{cols:?}");
            assert_eq!(from_words, cols, "{cols:?}");
        }
    }

    #[test]
    fn bytes_beyond_the_length_are_not_read() {
        for len in 1..=MAX_PAYLOAD as u8 {
            let mut bytes = [0xA5u8; MAX_PAYLOAD];
            bytes[0] = TAG_LEARNED;
            let Some(Message::Learned(set)) = decode(&Payload { len, bytes }) else {
                panic!("a learned message");
            };
            let cols: Vec<usize> = (0..(len as usize - 1) * 8)
                .filter(|&o| 0xA5u8 >> (o % 8) & 1 == 1)
                .collect();
            assert_eq!(set.iter().collect::<Vec<_>>(), cols, "len {len}");
            let w = set.words();
            let from_words: Vec<usize> = (0..128)
                .filter(|&o| w[o / 64] >> (o % 64) & 1 == 1)
                .collect();
            assert_eq!(from_words, cols, "len {len}");
            assert_eq!(set.is_empty(), len == 1);
        }
    }
}
