//! Tabulated road profiles and their CSV files.
//!
//! Format: a header `distance_m,left_m` or `distance_m,left_m,right_m`, then one row per
//! point with strictly increasing distance; heights are linearly interpolated. One column of
//! heights means both tracks are the same. UTF-8, an optional byte-order mark, `\r\n` line
//! ends, quoted fields and blank lines are accepted. Outside the tabulated range the end
//! heights are held (slope 0).

use super::{RoadProfile, Track};
use crate::error::RoadError;
use std::path::Path;

/// A road given at points, linearly interpolated.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedRoad {
    x: Vec<f64>,
    left: Vec<f64>,
    right: Vec<f64>,
    /// Per segment i, the slopes `[left, right]` over x[i] … x[i+1], computed at load with
    /// the same expression a lookup would use, so the table changes no result bit.
    slopes: Vec<[f64; 2]>,
    /// `(x0, 1 / dx)` when the spacing is uniform (to 1e-9 relative), for O(1) lookup.
    uniform: Option<(f64, f64)>,
}

impl TabulatedRoad {
    /// Build from distances (m, strictly increasing, ≥ 2 points, finite) and heights (m).
    /// `file` labels errors (line numbers count the data rows from 2, as in a CSV file).
    pub fn new(x: Vec<f64>, left: Vec<f64>, right: Vec<f64>) -> Result<Self, RoadError> {
        Self::checked(x, left, right, "<memory>")
    }

    fn checked(
        x: Vec<f64>,
        left: Vec<f64>,
        right: Vec<f64>,
        file: &str,
    ) -> Result<Self, RoadError> {
        let err = |line: u64, message: String| RoadError::Csv {
            file: file.to_owned(),
            line,
            message,
        };
        if x.len() < 2 {
            return Err(err(
                0,
                format!("a road needs at least two rows, found {}", x.len()),
            ));
        }
        if left.len() != x.len() || right.len() != x.len() {
            return Err(err(
                0,
                "distance and height columns differ in length".into(),
            ));
        }
        for i in 0..x.len() {
            for (v, name) in [
                (x[i], "distance_m"),
                (left[i], "left_m"),
                (right[i], "right_m"),
            ] {
                if !v.is_finite() {
                    return Err(err(i as u64 + 2, format!("{name} is not finite ({v})")));
                }
            }
            if i > 0 && x[i] <= x[i - 1] {
                return Err(err(
                    i as u64 + 2,
                    format!(
                        "distance {} is not greater than the previous {}",
                        x[i],
                        x[i - 1]
                    ),
                ));
            }
        }
        let n = x.len();
        let dx = (x[n - 1] - x[0]) / (n - 1) as f64;
        let uniform = x
            .iter()
            .enumerate()
            .all(|(i, &xi)| (xi - (x[0] + i as f64 * dx)).abs() <= 1e-9 * dx.max(x[n - 1].abs()))
            .then_some((x[0], 1.0 / dx));
        let slopes = (0..n - 1)
            .map(|i| {
                let dx = x[i + 1] - x[i];
                [(left[i + 1] - left[i]) / dx, (right[i + 1] - right[i]) / dx]
            })
            .collect();
        Ok(Self {
            x,
            left,
            right,
            slopes,
            uniform,
        })
    }

    /// Parse CSV text; `file` names the source in errors.
    ///
    /// ```
    /// use vehicle_dyn::road::{RoadProfile, TabulatedRoad, Track};
    /// let r = TabulatedRoad::from_csv_str("distance_m,left_m\n0,0\n10,0.1\n", "r.csv").unwrap();
    /// assert!((r.height_m(Track::Right, 5.0) - 0.05).abs() < 1e-15);
    /// let e = TabulatedRoad::from_csv_str("distance_m,left_m\n0,0\n0,0.1\n", "r.csv").unwrap_err();
    /// assert!(e.to_string().starts_with("r.csv:3:"));
    /// ```
    pub fn from_csv_str(text: &str, file: &str) -> Result<Self, RoadError> {
        let err = |line: u64, message: String| RoadError::Csv {
            file: file.to_owned(),
            line,
            message,
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut rdr = ::csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(::csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = rdr.headers().map_err(|e| err(1, e.to_string()))?.clone();
        if header.is_empty() || (header.len() == 1 && header[0].is_empty()) {
            return Err(err(0, "empty file (no header row)".into()));
        }
        let names: Vec<&str> = header.iter().collect();
        let two = ["distance_m", "left_m"];
        let three = ["distance_m", "left_m", "right_m"];
        if names != two && names != three {
            return Err(err(
                1,
                format!(
                    "header must be distance_m,left_m[,right_m], found {}",
                    names.join(",")
                ),
            ));
        }
        let ncol = names.len();
        let (mut x, mut l, mut r) = (Vec::new(), Vec::new(), Vec::new());
        // The csv crate's line counter skips blank lines; count from the byte offset instead.
        // A record's byte offset can point at blank lines before it: skip those first.
        let bytes = text.as_bytes();
        let line_at = |byte: u64| {
            let mut b = (byte as usize).min(bytes.len());
            while b < bytes.len() && (bytes[b] == b'\n' || bytes[b] == b'\r') {
                b += 1;
            }
            bytes[..b].iter().filter(|&&c| c == b'\n').count() as u64 + 1
        };
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| line_at(p.byte()));
                err(line, e.to_string())
            })?;
            let line = rec.position().map_or(0, |p| line_at(p.byte()));
            if rec.len() != ncol {
                return Err(err(
                    line,
                    format!("expected {ncol} columns, found {}", rec.len()),
                ));
            }
            let mut vals = [0.0; 3];
            for c in 0..ncol {
                let v: f64 = rec[c].parse().map_err(|_| {
                    err(
                        line,
                        format!(
                            "cannot read {:?} in column {} as a number",
                            &rec[c], names[c]
                        ),
                    )
                })?;
                if !v.is_finite() {
                    return Err(err(
                        line,
                        format!("{} is not finite ({:?})", names[c], &rec[c]),
                    ));
                }
                vals[c] = v;
            }
            if let Some(&prev) = x.last()
                && vals[0] <= prev
            {
                return Err(err(
                    line,
                    format!(
                        "distance {} is not greater than the previous {prev}",
                        vals[0]
                    ),
                ));
            }
            x.push(vals[0]);
            l.push(vals[1]);
            r.push(if ncol == 3 { vals[2] } else { vals[1] });
        }
        if x.len() < 2 {
            return Err(err(
                0,
                format!("a road needs at least two data rows, found {}", x.len()),
            ));
        }
        Self::checked(x, l, r, file)
    }

    /// Read a CSV file (errors name the file and line).
    pub fn from_csv_path(path: &Path) -> Result<Self, RoadError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| RoadError::Io {
            file: name.clone(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| RoadError::Io {
            file: name.clone(),
            message: format!("not UTF-8 text: {e}"),
        })?;
        Self::from_csv_str(&text, &name)
    }

    /// The CSV text `distance_m,left_m,right_m` (distance to 1 µm, heights to 0.1 µm).
    pub fn to_csv_string(&self) -> String {
        let mut s = String::with_capacity(40 * self.x.len() + 32);
        s.push_str("distance_m,left_m,right_m\n");
        for i in 0..self.x.len() {
            s.push_str(&format!(
                "{:.6},{:.7},{:.7}\n",
                self.x[i], self.left[i], self.right[i]
            ));
        }
        s
    }

    /// Distances, m.
    pub fn distances_m(&self) -> &[f64] {
        &self.x
    }
    /// Heights of a track, m.
    pub fn heights_m(&self, track: Track) -> &[f64] {
        match track {
            Track::Left => &self.left,
            Track::Right => &self.right,
        }
    }

    /// Index i with x[i] ≤ x < x[i+1] (clamped to 0 … n−2); `None` outside the range.
    #[inline]
    fn segment(&self, x: f64) -> Option<usize> {
        let n = self.x.len();
        if !(x >= self.x[0] && x < self.x[n - 1]) {
            return None;
        }
        // The uniform estimate may be one off through rounding (and the reciprocal); the
        // two loops below make the segment exact either way.
        let mut i = match self.uniform {
            Some((x0, inv_dx)) => (((x - x0) * inv_dx) as usize).min(n - 2),
            None => self
                .x
                .partition_point(|&v| v <= x)
                .saturating_sub(1)
                .min(n - 2),
        };
        while i > 0 && self.x[i] > x {
            i -= 1;
        }
        while i + 2 < n && self.x[i + 1] <= x {
            i += 1;
        }
        Some(i)
    }
}

impl RoadProfile for TabulatedRoad {
    #[inline]
    fn height_m(&self, track: Track, x_m: f64) -> f64 {
        let z = self.heights_m(track);
        match self.segment(x_m) {
            Some(i) => {
                let w = (x_m - self.x[i]) / (self.x[i + 1] - self.x[i]);
                z[i] + w * (z[i + 1] - z[i])
            }
            None if x_m >= self.x[self.x.len() - 1] => z[z.len() - 1],
            None => z[0],
        }
    }
    #[inline]
    fn slope(&self, track: Track, x_m: f64) -> f64 {
        match self.segment(x_m) {
            Some(i) => self.slopes[i][track_index(track)],
            None => 0.0,
        }
    }
    #[inline]
    fn height_and_slope(&self, track: Track, x_m: f64) -> (f64, f64) {
        let z = self.heights_m(track);
        match self.segment(x_m) {
            Some(i) => {
                let dx = self.x[i + 1] - self.x[i];
                (
                    z[i] + (x_m - self.x[i]) / dx * (z[i + 1] - z[i]),
                    self.slopes[i][track_index(track)],
                )
            }
            None => (self.height_m(track, x_m), 0.0),
        }
    }
    /// Both tracks share the distance grid: one segment search and one interpolation
    /// weight serve both (bit for bit what two `height_and_slope` calls give).
    #[inline]
    fn both_tracks(&self, x_m: f64) -> ([f64; 2], [f64; 2]) {
        match self.segment(x_m) {
            Some(i) => {
                let w = (x_m - self.x[i]) / (self.x[i + 1] - self.x[i]);
                let (l, r) = (&self.left, &self.right);
                (
                    [l[i] + w * (l[i + 1] - l[i]), r[i] + w * (r[i + 1] - r[i])],
                    self.slopes[i],
                )
            }
            None => (
                [
                    self.height_m(Track::Left, x_m),
                    self.height_m(Track::Right, x_m),
                ],
                [0.0; 2],
            ),
        }
    }
}

/// Column of a track in the per-segment slope table.
#[inline]
fn track_index(track: Track) -> usize {
    match track {
        Track::Left => 0,
        Track::Right => 1,
    }
}
