//! The serialized FMU state: a versioned, portable byte format (not a memory image).
//!
//! Layout, all integers little-endian:
//!
//! | offset | size | content |
//! |---|---|---|
//! | 0 | 8 | magic `b"RSFMUST\0"` |
//! | 8 | 4 | format version (u32) = [`FORMAT_VERSION`] |
//! | 12 | 4 | model state version (u32, [`super::model::Model::STATE_VERSION`]) |
//! | 16 | 4 | length L of the model's instantiation token (u32) |
//! | 20 | L | the instantiation token (ASCII) |
//! | 20+L | 8 | number N of payload words (u64) |
//! | 28+L | 8N | payload: N words of 8 bytes (f64 as IEEE-754 bits, i64, bool as 0/1) |
//! | 28+L+8N | 8 | FNV-1a-64 checksum of every byte before it |
//!
//! A buffer is accepted only if every field checks out and its length is exactly the one the
//! header implies; a truncated, extended or corrupted buffer (any single changed byte changes
//! the checksum) is refused with a message.
#![forbid(unsafe_code)]

use super::status::Failure;

pub const MAGIC: [u8; 8] = *b"RSFMUST\0";
pub const FORMAT_VERSION: u32 = 1;

/// Appends payload words.
#[derive(Debug, Default, Clone)]
pub struct StateWriter {
    words: Vec<u64>,
}

impl StateWriter {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn u64(&mut self, x: u64) {
        self.words.push(x);
    }
    pub fn f64(&mut self, x: f64) {
        self.words.push(x.to_bits());
    }
    pub fn i64(&mut self, x: i64) {
        self.words.push(x as u64);
    }
    pub fn bool(&mut self, x: bool) {
        self.words.push(u64::from(x));
    }
    pub fn f64s(&mut self, xs: &[f64]) {
        self.words.extend(xs.iter().map(|x| x.to_bits()));
    }
    pub fn words(&self) -> &[u64] {
        &self.words
    }
}

/// Reads payload words in order; every read past the end is an error.
#[derive(Debug)]
pub struct StateReader<'a> {
    words: &'a [u64],
    at: usize,
}

impl<'a> StateReader<'a> {
    pub fn new(words: &'a [u64]) -> Self {
        Self { words, at: 0 }
    }
    pub fn u64(&mut self) -> Result<u64, Failure> {
        let w = self
            .words
            .get(self.at)
            .copied()
            .ok_or_else(|| Failure::error("serialized FMU state: payload is too short"))?;
        self.at += 1;
        Ok(w)
    }
    pub fn f64(&mut self) -> Result<f64, Failure> {
        self.u64().map(f64::from_bits)
    }
    pub fn i64(&mut self) -> Result<i64, Failure> {
        self.u64().map(|w| w as i64)
    }
    pub fn bool(&mut self) -> Result<bool, Failure> {
        match self.u64()? {
            0 => Ok(false),
            1 => Ok(true),
            w => Err(Failure::error(format!(
                "serialized FMU state: word {} should be a flag (0 or 1), is {w}",
                self.at - 1
            ))),
        }
    }
    pub fn f64s<const N: usize>(&mut self) -> Result<[f64; N], Failure> {
        let mut out = [0.0; N];
        for x in &mut out {
            *x = self.f64()?;
        }
        Ok(out)
    }
    /// Every word was read.
    pub fn finish(&self) -> Result<(), Failure> {
        if self.at == self.words.len() {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "serialized FMU state: {} payload words left over",
                self.words.len() - self.at
            )))
        }
    }
}

/// FNV-1a, 64 bit.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Size in bytes of the encoding of `n_words` words for `token`.
pub fn encoded_len(token: &str, n_words: usize) -> usize {
    8 + 4 + 4 + 4 + token.len() + 8 + 8 * n_words + 8
}

/// Encode payload words.
pub fn encode(token: &str, model_version: u32, words: &[u64]) -> Vec<u8> {
    let mut out = Vec::with_capacity(encoded_len(token, words.len()));
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&model_version.to_le_bytes());
    out.extend_from_slice(&(token.len() as u32).to_le_bytes());
    out.extend_from_slice(token.as_bytes());
    out.extend_from_slice(&(words.len() as u64).to_le_bytes());
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
    let sum = fnv1a64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

fn take<'a>(bytes: &'a [u8], at: &mut usize, n: usize, what: &str) -> Result<&'a [u8], Failure> {
    let end = at
        .checked_add(n)
        .filter(|&e| e <= bytes.len())
        .ok_or_else(|| {
            Failure::error(format!(
                "serialized FMU state is truncated: {} bytes end inside the {what}",
                bytes.len()
            ))
        })?;
    let s = &bytes[*at..end];
    *at = end;
    Ok(s)
}

fn u32_at(bytes: &[u8], at: &mut usize, what: &str) -> Result<u32, Failure> {
    let s = take(bytes, at, 4, what)?;
    Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

fn u64_of(s: &[u8]) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(s);
    u64::from_le_bytes(b)
}

/// Decode and check a buffer written by [`encode`] for this `token` and `model_version`.
pub fn decode(bytes: &[u8], token: &str, model_version: u32) -> Result<Vec<u64>, Failure> {
    let mut at = 0;
    if take(bytes, &mut at, 8, "magic number")? != MAGIC {
        return Err(Failure::error(
            "serialized FMU state: wrong magic number (not an FMU state of this FMU)",
        ));
    }
    let version = u32_at(bytes, &mut at, "format version")?;
    if version != FORMAT_VERSION {
        return Err(Failure::error(format!(
            "serialized FMU state: format version {version}, this FMU reads version {FORMAT_VERSION}"
        )));
    }
    let mversion = u32_at(bytes, &mut at, "model state version")?;
    let token_len = u32_at(bytes, &mut at, "token length")? as usize;
    let their_token = take(bytes, &mut at, token_len, "instantiation token")?;
    if their_token != token.as_bytes() {
        return Err(Failure::error(format!(
            "serialized FMU state belongs to another model (token `{}`, expected `{token}`)",
            String::from_utf8_lossy(their_token)
        )));
    }
    if mversion != model_version {
        return Err(Failure::error(format!(
            "serialized FMU state: model state version {mversion}, expected {model_version}"
        )));
    }
    let n = u64_of(take(bytes, &mut at, 8, "word count")?);
    let expected = usize::try_from(n)
        .ok()
        .and_then(|n| n.checked_mul(8))
        .and_then(|p| p.checked_add(at + 8));
    if expected != Some(bytes.len()) {
        return Err(Failure::error(format!(
            "serialized FMU state has {} bytes, its header says {}",
            bytes.len(),
            expected.map_or_else(|| "an impossible size".to_string(), |e| e.to_string())
        )));
    }
    let payload = take(bytes, &mut at, n as usize * 8, "payload")?;
    let body_len = at;
    let sum = u64_of(take(bytes, &mut at, 8, "checksum")?);
    if sum != fnv1a64(&bytes[..body_len]) {
        return Err(Failure::error(
            "serialized FMU state is corrupted (checksum mismatch)",
        ));
    }
    Ok(payload.chunks_exact(8).map(u64_of).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOKEN: &str = "{token}";

    #[test]
    fn round_trip_keeps_every_word_bit_for_bit() {
        let words = [0, 1, u64::MAX, (-0.0f64).to_bits(), f64::NAN.to_bits()];
        let bytes = encode(TOKEN, 7, &words);
        assert_eq!(bytes.len(), encoded_len(TOKEN, words.len()));
        assert_eq!(decode(&bytes, TOKEN, 7).unwrap(), words);
    }

    #[test]
    fn layout_is_little_endian_with_magic_version_and_token() {
        let bytes = encode(TOKEN, 2, &[0x0102_0304_0506_0708]);
        assert_eq!(&bytes[..8], b"RSFMUST\0");
        assert_eq!(&bytes[8..12], &[1, 0, 0, 0]);
        assert_eq!(&bytes[12..16], &[2, 0, 0, 0]);
        assert_eq!(&bytes[16..20], &[7, 0, 0, 0]);
        assert_eq!(&bytes[20..27], TOKEN.as_bytes());
        assert_eq!(&bytes[27..35], &[1, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(&bytes[35..43], &[8, 7, 6, 5, 4, 3, 2, 1]);
    }

    #[test]
    fn every_truncation_is_refused() {
        let bytes = encode(TOKEN, 1, &[1, 2, 3]);
        for n in 0..bytes.len() {
            assert!(
                decode(&bytes[..n], TOKEN, 1).is_err(),
                "length {n} accepted"
            );
        }
    }

    #[test]
    fn every_single_byte_corruption_is_refused() {
        let bytes = encode(TOKEN, 1, &[1, 2, 3]);
        for i in 0..bytes.len() {
            let mut bad = bytes.clone();
            bad[i] ^= 0x10;
            assert!(decode(&bad, TOKEN, 1).is_err(), "flip at byte {i} accepted");
        }
    }

    #[test]
    fn trailing_bytes_another_token_or_version_are_refused() {
        let mut bytes = encode(TOKEN, 1, &[1]);
        assert!(decode(&bytes, "{other!}", 1).is_err());
        assert!(decode(&bytes, TOKEN, 2).is_err());
        bytes.push(0);
        assert!(decode(&bytes, TOKEN, 1).is_err());
    }

    #[test]
    fn a_huge_word_count_is_refused_without_allocating() {
        let mut bytes = encode(TOKEN, 1, &[]);
        let at = 20 + TOKEN.len();
        bytes[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(decode(&bytes, TOKEN, 1).is_err());
    }

    #[test]
    fn reader_refuses_reading_past_the_end_and_bad_flags() {
        let mut r = StateReader::new(&[2]);
        assert!(r.bool().is_err());
        assert!(r.u64().is_err());
    }
}
