//! Mutations of a real file into a hostile one: byte-level ones that any file gets, and
//! ones that know the file's structure, so that a mutated file passes the first checks and
//! reaches the code behind them — numbers set to extremes in text, counts and indices
//! bent in a `.glb`'s JSON with its chunks kept whole, a PNG's header made to claim another
//! size with its checksum put right, lines or sections repeated, nesting made deep.

use fastrand::Rng;

/// How a file is laid out, for the mutations that know it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Lines of words and numbers (BVH, YAML, RON, glTF's JSON).
    Text,
    /// A `.glb`: a JSON chunk and a binary one (glTF 2.0 §4.4).
    Glb,
    /// A PNG: chunks with checksums (PNG §5.3).
    Png,
}

/// Values that break readers: the limits of the number types, not-numbers, and the sizes
/// around them.
const EXTREME_NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "2147483647",
    "2147483648",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "99999999999999999999999",
    "65535",
    "65536",
    "1000000000",
    "-2147483648",
    "0.0000001",
];

/// The most a repetition makes a case grow by: a few times the largest real file.
const MAX_CASE: usize = 16 << 20;

/// Byte values and 32-bit words (little-endian, as glTF and most formats store them) that
/// sit at the edges of what a field holds.
const EXTREME_BYTES: &[u8] = &[0, 1, 0x7f, 0x80, 0xff];
const EXTREME_WORDS: &[u32] = &[0, 1, 0x7fff_ffff, 0x8000_0000, 0xffff_ffff, 0x0001_0000];

/// One mutation of `seed`, of the kind its layout allows, as `rng` picks it. `other` is
/// another seed of the same format, to splice with.
pub fn mutate(seed: &[u8], other: &[u8], layout: Layout, rng: &mut Rng) -> Vec<u8> {
    let mut bytes = match (layout, rng.u8(0..4)) {
        (Layout::Text, 0..=2) => mutate_text(seed, rng),
        (Layout::Glb, 0..=2) => mutate_glb(seed, rng).unwrap_or_else(|| seed.to_vec()),
        (Layout::Png, 0..=1) => mutate_png(seed, rng).unwrap_or_else(|| seed.to_vec()),
        _ => seed.to_vec(),
    };
    // Most cases get a byte mutation or two as well; a structure-aware one alone keeps
    // the file well formed, which is where the deeper faults hide.
    for _ in 0..rng.usize(0..3) {
        mutate_bytes(&mut bytes, other, rng);
    }
    bytes
}

/// A byte-level mutation, in place: a bit flipped, a byte or word set to an extreme, a
/// range deleted, duplicated or filled with noise, the file cut short, or a piece of
/// `other` spliced in.
pub fn mutate_bytes(bytes: &mut Vec<u8>, other: &[u8], rng: &mut Rng) {
    if bytes.is_empty() {
        bytes.extend((0..rng.usize(1..64)).map(|_| rng.u8(..)));
        return;
    }
    let at = rng.usize(..bytes.len());
    let span = rng.usize(1..=(bytes.len() - at).min(256));
    match rng.u8(0..8) {
        0 => bytes[at] ^= 1 << rng.u8(0..8),
        1 => bytes[at] = EXTREME_BYTES[rng.usize(..EXTREME_BYTES.len())],
        2 if at + 4 <= bytes.len() => {
            let word = EXTREME_WORDS[rng.usize(..EXTREME_WORDS.len())];
            bytes[at..at + 4].copy_from_slice(&word.to_le_bytes());
        }
        3 => {
            bytes.drain(at..at + span);
        }
        4 => {
            let copy = bytes[at..at + span].to_vec();
            let to = rng.usize(..=bytes.len());
            bytes.splice(to..to, copy);
        }
        5 => bytes.truncate(at),
        6 if !other.is_empty() => {
            let from = rng.usize(..other.len());
            let piece = &other[from..(from + span).min(other.len())];
            bytes.splice(at..at + span.min(piece.len()), piece.iter().copied());
        }
        _ => bytes[at..at + span]
            .iter_mut()
            .for_each(|b| *b = rng.u8(..)),
    }
}

/// A text mutation: a number set to an extreme, a line repeated many times or removed, or
/// brackets opened deep (the nesting that recursive readers overflow their stacks on).
pub fn mutate_text(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let text = String::from_utf8_lossy(seed);
    match rng.u8(0..5) {
        0 | 1 => with_number_replaced(&text, rng).into_bytes(),
        2 => {
            let lines: Vec<&str> = text.lines().collect();
            if lines.is_empty() {
                return seed.to_vec();
            }
            let at = rng.usize(..lines.len());
            // As many times as keeps the case within a few times the largest real file.
            let times =
                [2, 10, 1000, 100_000][rng.usize(..4)].min(MAX_CASE / (lines[at].len() + 1));
            let mut out = lines[..at].join("\n");
            for _ in 0..times {
                out.push('\n');
                out.push_str(lines[at]);
            }
            out.push('\n');
            out.push_str(&lines[at..].join("\n"));
            out.into_bytes()
        }
        3 => {
            let lines: Vec<&str> = text.lines().collect();
            let at = rng.usize(..=lines.len());
            let end = (at + rng.usize(1..8)).min(lines.len());
            [&lines[..at], &lines[end..]]
                .concat()
                .join("\n")
                .into_bytes()
        }
        _ => {
            let opening = ["[", "{", "(", "- ", "[{"][rng.usize(..5)];
            let depth = [64, 1000, 100_000][rng.usize(..3)];
            let at = char_boundary(&text, rng.usize(..=text.len()));
            let mut out = text[..at].to_owned();
            out.push_str(&opening.repeat(depth));
            out.push_str(&text[at..]);
            out.into_bytes()
        }
    }
}

/// `text` with one of its numbers (a run of digits, with what signs, points and exponents
/// make it one) replaced by an extreme value.
fn with_number_replaced(text: &str, rng: &mut Rng) -> String {
    let numbers = number_spans(text);
    if numbers.is_empty() {
        return text.to_owned();
    }
    let (start, end) = numbers[rng.usize(..numbers.len())];
    let value = EXTREME_NUMBERS[rng.usize(..EXTREME_NUMBERS.len())];
    format!("{}{value}{}", &text[..start], &text[end..])
}

/// Where the numbers in `text` are: runs of digits with the signs, points and exponents
/// around them.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() {
            let mut start = i;
            if start > 0 && bytes[start - 1] == b'-' {
                start -= 1;
            }
            while i < bytes.len() && (bytes[i].is_ascii_digit() || b".eE+-".contains(&bytes[i])) {
                i += 1;
            }
            spans.push((start, i));
        } else {
            i += 1;
        }
    }
    spans
}

fn char_boundary(text: &str, mut at: usize) -> usize {
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

/// A `.glb` with its JSON chunk mutated as text (counts, offsets, indices and values set to
/// extremes) or its binary chunk mutated as bytes, put back together with lengths that
/// agree, so the reader gets past the container; `None` for a file that is not a `.glb`.
fn mutate_glb(seed: &[u8], rng: &mut Rng) -> Option<Vec<u8>> {
    let (json, bin) = glb_chunks(seed)?;
    let (mut json, mut bin) = (json.to_vec(), bin.to_vec());
    if rng.bool() || bin.is_empty() {
        json = mutate_text(&json, rng);
    } else {
        mutate_bytes(&mut bin, &[], rng);
    }
    Some(glb_from_chunks(&json, &bin))
}

/// The JSON and binary chunks of a `.glb` (the binary one empty where there is none).
pub fn glb_chunks(bytes: &[u8]) -> Option<(&[u8], &[u8])> {
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|w| u32::from_le_bytes(w.try_into().unwrap()) as usize)
    };
    if bytes.get(..4) != Some(b"glTF") {
        return None;
    }
    let json_length = word(12)?;
    let json = bytes.get(20..20 + json_length)?;
    let bin_start = 20 + json_length;
    let bin = match word(bin_start) {
        Some(length) => bytes.get(bin_start + 8..bin_start + 8 + length)?,
        None => &[],
    };
    Some((json, bin))
}

/// A `.glb` of these chunks, each padded to four bytes as the format asks (JSON with
/// spaces, binary with zeros).
pub fn glb_from_chunks(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let padded = |chunk: &[u8], pad: u8| {
        let mut chunk = chunk.to_vec();
        chunk.resize(chunk.len().next_multiple_of(4), pad);
        chunk
    };
    let (json, bin) = (padded(json, b' '), padded(bin, 0));
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    for (chunk, kind) in [(&json, b"JSON"), (&bin, b"BIN\0")] {
        if kind == b"BIN\0" && chunk.is_empty() {
            continue;
        }
        out.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
        out.extend_from_slice(kind);
        out.extend_from_slice(chunk);
    }
    out
}

/// A PNG whose header claims another size, depth or colour type, or one of whose chunks'
/// data is changed, its checksum made right again (so the decoder believes it); `None` for
/// a file that is not a PNG.
fn mutate_png(seed: &[u8], rng: &mut Rng) -> Option<Vec<u8>> {
    const SIGNATURE: usize = 8;
    if seed.get(..SIGNATURE) != Some(b"\x89PNG\r\n\x1a\n") {
        return None;
    }
    let mut chunks = Vec::new();
    let mut at = SIGNATURE;
    while let Some(length) = seed.get(at..at + 4) {
        let length = u32::from_be_bytes(length.try_into().unwrap()) as usize;
        let end = at.checked_add(12 + length).filter(|&e| e <= seed.len())?;
        chunks.push(at..end);
        at = end;
    }
    let mut out = seed.to_vec();
    let chunk = if rng.bool() {
        chunks.first()?.clone()
    } else {
        chunks.get(rng.usize(..chunks.len()))?.clone()
    };
    let data = chunk.start + 8..chunk.end - 4;
    if &out[chunk.start + 4..chunk.start + 8] == b"IHDR" && data.len() >= 13 {
        // Width, height (big-endian words), bit depth, colour type.
        let field = rng.usize(..4);
        match field {
            0 | 1 => {
                let claimed = [0u32, 1, 40_000, 65_535, 0x7fff_ffff, 0xffff_ffff][rng.usize(..6)];
                let at = data.start + field * 4;
                out[at..at + 4].copy_from_slice(&claimed.to_be_bytes());
            }
            2 => out[data.start + 8] = [1, 2, 4, 8, 16, 0, 3][rng.usize(..7)],
            _ => out[data.start + 9] = [0, 2, 3, 4, 6, 1, 7][rng.usize(..7)],
        }
    } else if !data.is_empty() {
        let at = rng.usize(data.clone());
        out[at] = rng.u8(..);
    }
    let checksum = crc32fast::hash(&out[chunk.start + 4..chunk.end - 4]);
    out[chunk.end - 4..chunk.end].copy_from_slice(&checksum.to_be_bytes());
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_found_with_their_signs_and_exponents() {
        let text = "OFFSET -1.5e-3 2 x7";
        let spans: Vec<&str> = number_spans(text)
            .iter()
            .map(|&(s, e)| &text[s..e])
            .collect();
        assert_eq!(spans, ["-1.5e-3", "2", "7"]);
    }

    #[test]
    fn a_glb_taken_apart_and_put_together_is_the_same_file() {
        let json = br#"{"asset":{"version":"2.0"}}"#;
        let bin = [1u8, 2, 3, 4, 5];
        let glb = glb_from_chunks(json, &bin);
        let (back_json, back_bin) = glb_chunks(&glb).unwrap();
        assert_eq!(back_json.trim_ascii_end(), json);
        assert_eq!(&back_bin[..5], &bin);
        assert_eq!(glb.len() % 4, 0);
        assert_eq!(
            u32::from_le_bytes(glb[8..12].try_into().unwrap()) as usize,
            glb.len()
        );
    }
}
