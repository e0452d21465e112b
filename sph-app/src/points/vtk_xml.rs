//! Points from a VTK XML file (`.vtp` PolyData, `.vtu` UnstructuredGrid): the `<Points>`
//! array of every `<Piece>`, in any of the encodings VTK writes (VTK's "File Formats"
//! reference, §"XML File Formats"):
//! - `format="ascii"`: numbers in the element's text;
//! - `format="binary"`: base64 in the element's text;
//! - `format="appended"`: at `offset` in `<AppendedData>`, raw bytes or base64.
//!
//! Binary data is a header of `header_type` words (UInt32 unless the file says UInt64) then
//! the bytes. Uncompressed, the header is one word, the byte count. With
//! `compressor="vtkZLibDataCompressor"` it is `[blocks, block size, last block size,
//! compressed size of each block]` followed by one zlib stream per block; in base64 the
//! header is then encoded on its own, ahead of the data.
//!
//! quick-xml parses the element tree; raw appended data is not XML, so the file is split at
//! `<AppendedData` first. base64 and flate2 decode the rest.

use super::{Scalar, decode_reals, line_of, triples};
use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;
use quick_xml::events::{BytesStart, Event};
use std::io::Read as _;

/// How an array's values are stored.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Ascii,
    Binary,
    Appended,
}

/// The `<Points>` `<DataArray>` of one piece.
struct PointsArray {
    scalar: Scalar,
    format: Format,
    offset: usize,
    text: Vec<u8>,
    line: usize,
}

/// How the file encodes binary data (the `<VTKFile>` attributes).
struct Encoding {
    little_endian: bool,
    word: usize,
    zlib: bool,
}

/// The encoded bytes an array starts at: raw, or base64 characters.
#[derive(Clone, Copy)]
enum Stream<'a> {
    Raw(&'a [u8]),
    Base64(&'a [u8]),
}

fn attr(e: &BytesStart, key: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == key.as_bytes())
        .map(|a| String::from_utf8_lossy(&a.value).into_owned())
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// Reads the points of the VTK XML file `file`, all pieces in order.
pub(super) fn read(file: &str) -> Result<Vec<[f64; 3]>, String> {
    let bytes = super::read_bounded(file)?;
    let at_line = |pos: u64, msg: String| format!("{file}:{}: {msg}", line_of(&bytes, pos as usize));
    let appended_at = find(&bytes, b"<AppendedData");
    let mut reader = quick_xml::Reader::from_reader(&bytes[..appended_at.unwrap_or(bytes.len())]);
    let mut encoding: Option<Encoding> = None;
    let mut pieces: Vec<(usize, Option<PointsArray>)> = Vec::new();
    let mut in_points = false;
    let mut current: Option<PointsArray> = None;
    let mut depth_in_array = 0usize;
    loop {
        let pos = reader.buffer_position();
        let event = reader.read_event().map_err(|e| at_line(reader.error_position(), e.to_string()))?;
        let empty = matches!(event, Event::Empty(_));
        match event {
            Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                _ if current.is_some() => depth_in_array += usize::from(!empty),
                b"VTKFile" => encoding = Some(file_encoding(&e).map_err(|m| at_line(pos, m))?),
                b"Piece" => {
                    let n = attr(&e, "NumberOfPoints").and_then(|n| n.trim().parse().ok());
                    let n = n.ok_or_else(|| at_line(pos, "<Piece> needs NumberOfPoints".into()))?;
                    pieces.push((n, None));
                }
                b"Points" => in_points = !empty,
                b"DataArray" if in_points => {
                    let array = points_array(&e, line_of(&bytes, pos as usize)).map_err(|m| at_line(pos, m))?;
                    if empty {
                        attach(&mut pieces, array).map_err(|m| at_line(pos, m))?;
                    } else {
                        current = Some(array);
                    }
                }
                _ => {}
            },
            Event::Text(t) if depth_in_array == 0 => {
                if let Some(a) = current.as_mut() {
                    a.text.extend_from_slice(&t);
                }
            }
            Event::End(e) => match e.name().as_ref() {
                _ if depth_in_array > 0 => depth_in_array -= 1,
                b"DataArray" if current.is_some() => {
                    attach(&mut pieces, current.take().expect("checked")).map_err(|m| at_line(pos, m))?;
                }
                b"Points" => in_points = false,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    let encoding =
        encoding.ok_or_else(|| format!("{file}: not a VTK XML file: no <VTKFile> element before any data"))?;
    let appended = match appended_at {
        Some(at) => Some(appended_stream(&bytes, at).map_err(|m| at_line(at as u64, m))?),
        None => None,
    };
    let mut points = Vec::new();
    for (k, (n, array)) in pieces.into_iter().enumerate() {
        let Some(array) = array else {
            if n == 0 {
                continue;
            }
            return Err(format!("{file}: piece {k} has {n} points but no <Points> array"));
        };
        let values = n.checked_mul(3).ok_or_else(|| format!("{file}: piece {k} claims {n} points"))?;
        let flat = array_values(&array, &encoding, appended, values)
            .map_err(|m| format!("{file}:{}: the <Points> array of piece {k}: {m}", array.line))?;
        points.extend(triples(&flat));
    }
    if points.is_empty() {
        return Err(format!("{file}: no points (no <Piece> with a <Points> array)"));
    }
    Ok(points)
}

fn file_encoding(e: &BytesStart) -> Result<Encoding, String> {
    let little_endian = match attr(e, "byte_order").as_deref() {
        None | Some("LittleEndian") => true,
        Some("BigEndian") => false,
        Some(o) => return Err(format!("byte_order `{o}`: valid are LittleEndian and BigEndian")),
    };
    let word = match attr(e, "header_type").as_deref() {
        None | Some("UInt32") => 4,
        Some("UInt64") => 8,
        Some(t) => return Err(format!("header_type `{t}`: valid are UInt32 and UInt64")),
    };
    let zlib = match attr(e, "compressor").as_deref() {
        None | Some("") => false,
        Some("vtkZLibDataCompressor") => true,
        Some(c) => {
            return Err(format!(
                "compressor `{c}` is not supported: write the file uncompressed or with vtkZLibDataCompressor"
            ));
        }
    };
    Ok(Encoding { little_endian, word, zlib })
}

fn points_array(e: &BytesStart, line: usize) -> Result<PointsArray, String> {
    let scalar = match attr(e, "type").as_deref() {
        Some("Float32") => Scalar::F32,
        Some("Float64") => Scalar::F64,
        t => return Err(format!("the <Points> DataArray has type {t:?}; valid are Float32 and Float64")),
    };
    let components = attr(e, "NumberOfComponents").unwrap_or_else(|| "1".into());
    if components.trim() != "3" {
        return Err(format!("the <Points> DataArray has NumberOfComponents = {components}; points need 3"));
    }
    let format = match attr(e, "format").as_deref() {
        Some("ascii") => Format::Ascii,
        Some("binary") => Format::Binary,
        Some("appended") => Format::Appended,
        f => return Err(format!("the <Points> DataArray has format {f:?}; valid are ascii, binary and appended")),
    };
    let offset = match format {
        Format::Appended => attr(e, "offset")
            .and_then(|o| o.trim().parse().ok())
            .ok_or("an appended <Points> DataArray needs an offset")?,
        _ => 0,
    };
    Ok(PointsArray { scalar, format, offset, text: Vec::new(), line })
}

fn attach(pieces: &mut [(usize, Option<PointsArray>)], array: PointsArray) -> Result<(), String> {
    match pieces.last_mut() {
        Some((_, slot @ None)) => {
            *slot = Some(array);
            Ok(())
        }
        Some(_) => Err("a <Piece> with two <Points> arrays".into()),
        None => Err("a <Points> array outside any <Piece>".into()),
    }
}

/// The data of `<AppendedData encoding="raw|base64">`, which starts after the `_` marker.
fn appended_stream(bytes: &[u8], at: usize) -> Result<Stream<'_>, String> {
    let close = find(&bytes[at..], b">").ok_or("<AppendedData> is not closed")? + at;
    let tag = String::from_utf8_lossy(&bytes[at..close]);
    let base64 = if tag.contains("encoding=\"base64\"") {
        true
    } else if tag.contains("encoding=\"raw\"") {
        false
    } else {
        return Err(format!("`{tag}>` needs encoding=\"raw\" or \"base64\""));
    };
    let start = find(&bytes[close..], b"_").ok_or("<AppendedData> has no `_` marker before its data")? + close + 1;
    let data = &bytes[start..];
    Ok(if base64 { Stream::Base64(data) } else { Stream::Raw(data) })
}

fn array_values(a: &PointsArray, enc: &Encoding, appended: Option<Stream>, n: usize) -> Result<Vec<f64>, String> {
    let text: Vec<u8>;
    let stream = match a.format {
        Format::Ascii => {
            let text = String::from_utf8_lossy(&a.text);
            let flat = text
                .split_whitespace()
                .map(|w| w.parse::<f64>().map_err(|_| format!("`{w}` is not a number")))
                .collect::<Result<Vec<f64>, String>>()?;
            if flat.len() != n {
                return Err(format!("holds {} numbers; NumberOfPoints needs {n}", flat.len()));
            }
            return Ok(flat);
        }
        Format::Binary => {
            text = a.text.iter().copied().filter(|b| !b.is_ascii_whitespace()).collect();
            Stream::Base64(&text)
        }
        Format::Appended => match appended.ok_or("the file has no <AppendedData>")? {
            Stream::Raw(d) => Stream::Raw(d.get(a.offset..).ok_or("offset past the end of the data")?),
            Stream::Base64(d) => Stream::Base64(d.get(a.offset..).ok_or("offset past the end of the data")?),
        },
    };
    let bytes = if enc.zlib { compressed_bytes(stream, enc)? } else { uncompressed_bytes(stream, enc)? };
    decode_reals(&bytes, a.scalar, enc.little_endian, n)
}

fn word(bytes: &[u8], k: usize, enc: &Encoding) -> usize {
    let mut b = [0u8; 8];
    b[..enc.word].copy_from_slice(&bytes[k * enc.word..(k + 1) * enc.word]);
    if !enc.little_endian {
        b[..enc.word].reverse();
    }
    u64::from_le_bytes(b) as usize
}

/// Decodes the first `bytes` bytes of base64 text that starts at a quantum boundary.
fn base64_prefix(chars: &[u8], bytes: usize) -> Result<Vec<u8>, String> {
    let len = bytes.checked_add(2).ok_or("the base64 data is truncated")? / 3 * 4;
    let chunk = chars.get(..len).ok_or("the base64 data is truncated")?;
    let mut out = BASE64.decode(chunk).map_err(|e| format!("bad base64: {e}"))?;
    out.truncate(bytes);
    Ok(out)
}

fn take(raw: &[u8], from: usize, len: usize) -> Result<&[u8], String> {
    from.checked_add(len).and_then(|end| raw.get(from..end)).ok_or_else(|| "the binary data is truncated".into())
}

/// The total compressed size the header lists for its `nb` blocks.
fn block_bytes(header: &[u8], nb: usize, enc: &Encoding) -> Result<usize, String> {
    (0..nb)
        .try_fold(0usize, |sum, k| sum.checked_add(word(header, 3 + k, enc)))
        .ok_or_else(|| "the compression header's block sizes overflow".into())
}

/// `[byte count][bytes]`; in base64 encoded as one stream.
fn uncompressed_bytes(stream: Stream, enc: &Encoding) -> Result<Vec<u8>, String> {
    match stream {
        Stream::Raw(raw) => {
            let n = word(take(raw, 0, enc.word)?, 0, enc);
            Ok(take(raw, enc.word, n)?.to_vec())
        }
        Stream::Base64(chars) => {
            let head = base64_prefix(chars, enc.word)?;
            let n = word(&head, 0, enc);
            Ok(base64_prefix(chars, enc.word + n)?.split_off(enc.word))
        }
    }
}

/// `[blocks, block size, last size, sizes…][zlib blocks]`; in base64 the header is encoded
/// on its own, then the blocks as one stream.
fn compressed_bytes(stream: Stream, enc: &Encoding) -> Result<Vec<u8>, String> {
    let (header, blocks): (Vec<u8>, Vec<u8>) = match stream {
        Stream::Raw(raw) => {
            let nb = word(take(raw, 0, enc.word)?, 0, enc);
            if nb > raw.len() {
                return Err(format!("the compression header claims {nb} blocks"));
            }
            let header = take(raw, 0, (3 + nb) * enc.word)?.to_vec();
            let blocks = take(raw, header.len(), block_bytes(&header, nb, enc)?)?.to_vec();
            (header, blocks)
        }
        Stream::Base64(chars) => {
            let nb = word(&base64_prefix(chars, 3 * enc.word)?, 0, enc);
            if nb > chars.len() {
                return Err(format!("the compression header claims {nb} blocks"));
            }
            let header = base64_prefix(chars, (3 + nb) * enc.word)?;
            let rest = &chars[((3 + nb) * enc.word).div_ceil(3) * 4..];
            let blocks = base64_prefix(rest, block_bytes(&header, nb, enc)?)?;
            (header, blocks)
        }
    };
    let nb = word(&header, 0, enc);
    let (block, last) = (word(&header, 1, enc), word(&header, 2, enc));
    let mut out = Vec::new();
    let mut at = 0;
    for k in 0..nb {
        let size = word(&header, 3 + k, enc);
        let expected = if k + 1 == nb && last != 0 { last } else { block };
        let before = out.len();
        flate2::read::ZlibDecoder::new(&blocks[at..at + size])
            .read_to_end(&mut out)
            .map_err(|e| format!("zlib block {k}: {e}"))?;
        if out.len() - before != expected {
            return Err(format!("zlib block {k} inflates to {} bytes, the header says {expected}", out.len() - before));
        }
        at += size;
    }
    Ok(out)
}
