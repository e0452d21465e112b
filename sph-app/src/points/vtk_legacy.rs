//! Points from a legacy VTK file (`.vtk`): the `POINTS n float|double` section, ASCII or
//! BINARY (big-endian), as in VTK's "File Formats" reference, §"Simple Legacy Formats".

use super::{Scalar, decode_reals, triples};

/// Reads the `POINTS` of the legacy VTK file `file`.
pub(super) fn read(file: &str) -> Result<Vec<[f64; 3]>, String> {
    let bytes = super::read_bounded(file)?;
    let head: Vec<String> =
        bytes.split(|&b| b == b'\n').take(3).map(|l| String::from_utf8_lossy(l).trim().to_string()).collect();
    let line = |i: usize| head.get(i).map(String::as_str).unwrap_or("");
    if !line(0).starts_with("# vtk DataFile") {
        return Err(format!("{file}:1: not a legacy VTK file: it must start with `# vtk DataFile Version`"));
    }
    let binary = match line(2).to_ascii_uppercase().as_str() {
        "ASCII" => false,
        "BINARY" => true,
        other => return Err(format!("{file}:3: found `{other}`, expected ASCII or BINARY")),
    };
    // the header lines up to POINTS are text in both forms
    let mut consumed = 0usize;
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        consumed += line.len() + 1;
        let text = String::from_utf8_lossy(line);
        let words: Vec<&str> = text.split_whitespace().collect();
        if i < 3 || words.first() != Some(&"POINTS") {
            continue;
        }
        let bad = || format!("{file}:{}: `{}` must read `POINTS n float|double`", i + 1, text.trim());
        let n: usize = words.get(1).and_then(|w| w.parse().ok()).ok_or_else(bad)?;
        let scalar = match words.get(2).map(|w| w.to_ascii_lowercase()).as_deref() {
            Some("float") => Scalar::F32,
            Some("double") => Scalar::F64,
            _ => return Err(bad()),
        };
        let rest = &bytes[consumed.min(bytes.len())..];
        let values = n.checked_mul(3).ok_or_else(bad)?;
        let flat = if binary {
            decode_reals(rest, scalar, false, values).map_err(|e| format!("{file}: POINTS {e}"))?
        } else {
            let text = String::from_utf8_lossy(rest);
            let mut flat = Vec::new();
            for word in text.split_whitespace().take(values) {
                flat.push(word.parse::<f64>().map_err(|_| format!("{file}: POINTS: `{word}` is not a number"))?);
            }
            if flat.len() < values {
                return Err(format!("{file}: POINTS {n} needs {values} coordinates, found {}", flat.len()));
            }
            flat
        };
        return Ok(triples(&flat));
    }
    Err(format!("{file}: no `POINTS` section (a legacy VTK point file needs `POINTS n float|double`)"))
}
