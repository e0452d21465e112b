//! Points from a CSV file, one point per line.
//!
//! Lines starting with `#` and blank lines are skipped. The first other line may be a
//! header naming the columns; the coordinates are then the columns `x`, `y` (and `z` in 3D),
//! wherever they are, and other columns are ignored. Without a header the first `d` columns
//! are the coordinates. Each point becomes one particle of volume `dx^d` (the scene's
//! spacing), so the points should lie on a lattice of that spacing, or close to one.

/// Reads the points of the CSV file `file` for a `d`-dimensional scene. The error names the
/// file and the line, and says what was expected.
pub fn read_csv(file: &str, d: usize) -> Result<Vec<Vec<f64>>, String> {
    let text = String::from_utf8(super::read_bounded(file)?).map_err(|e| format!("{file}: not UTF-8 text: {e}"))?;
    let axes = ["x", "y", "z"];
    let mut columns: Option<Vec<usize>> = None;
    let mut points = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if columns.is_none() && points.is_empty() && cells.iter().any(|c| c.parse::<f64>().is_err()) {
            // a header: find x, y[, z]
            let found: Option<Vec<usize>> =
                axes[..d].iter().map(|a| cells.iter().position(|c| c.eq_ignore_ascii_case(a))).collect();
            match found {
                Some(cols) => {
                    columns = Some(cols);
                    continue;
                }
                None => {
                    return Err(format!(
                        "{file}:{}: the header `{line}` must name the columns {}",
                        k + 1,
                        axes[..d].join(", ")
                    ));
                }
            }
        }
        let cols = columns.clone().unwrap_or_else(|| (0..d).collect());
        let mut x = Vec::with_capacity(d);
        for &c in &cols {
            let cell = cells
                .get(c)
                .ok_or_else(|| format!("{file}:{}: needs at least {} columns, got {}", k + 1, c + 1, cells.len()))?;
            let v: f64 = cell.parse().map_err(|_| format!("{file}:{}: `{cell}` is not a number", k + 1))?;
            if !v.is_finite() {
                return Err(format!("{file}:{}: coordinate `{cell}` is not finite", k + 1));
            }
            x.push(v);
        }
        points.push(x);
    }
    if points.is_empty() {
        return Err(format!("{file}: no points"));
    }
    Ok(points)
}
