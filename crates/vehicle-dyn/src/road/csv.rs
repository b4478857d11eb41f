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
    /// The n − 1 segments, what a lookup reads of each in one cache line.
    segments: Vec<Segment>,
    /// `(x0, 1 / dx)` when the spacing is uniform (to 1e-9 relative), for O(1) lookup.
    uniform: Option<(f64, f64)>,
}

/// Segment i of a [`TabulatedRoad`], x[i] … x[i+1], tracks `[left, right]`. The slopes are
/// computed once at load and every lookup interpolates through a segment, so single-track,
/// two-track and batched lookups give the same bits.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(64))]
struct Segment {
    /// x[i], x[i+1], m.
    x: [f64; 2],
    /// Heights at x[i], m.
    z: [f64; 2],
    /// Slopes dz / (x[i+1] − x[i]).
    slope: [f64; 2],
}

impl Segment {
    /// Height of track `k` at `x` (m) in the segment, m: z[i] + (x − x[i]) · slope. The
    /// precomputed slope takes the division out of the lookup (its latency was the largest
    /// single cost of a road lookup in the passive full-car step); the result differs from
    /// z[i] + (x − x[i]) / dx · dz by rounding only.
    #[inline]
    fn height(&self, k: usize, x: f64) -> f64 {
        self.z[k] + (x - self.x[0]) * self.slope[k]
    }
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
        let segments = (0..n - 1)
            .map(|i| {
                let dx = x[i + 1] - x[i];
                let dz = [left[i + 1] - left[i], right[i + 1] - right[i]];
                Segment {
                    x: [x[i], x[i + 1]],
                    z: [left[i], right[i]],
                    slope: [dz[0] / dx, dz[1] / dx],
                }
            })
            .collect();
        Ok(Self {
            x,
            left,
            right,
            segments,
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
        // A record's byte offset can point at blank lines before it: skip those first. The
        // count goes on from the previous record (offsets only grow), so the whole file is
        // scanned once: counting from the start for every record made a 1 MB file take 6.5 s.
        let bytes = text.as_bytes();
        let counted = std::cell::Cell::new((0usize, 0u64));
        let line_at = |byte: u64| {
            let mut b = (byte as usize).min(bytes.len());
            while b < bytes.len() && (bytes[b] == b'\n' || bytes[b] == b'\r') {
                b += 1;
            }
            let (mut from, mut lines) = counted.get();
            if b < from {
                (from, lines) = (0, 0);
            }
            lines += bytes[from..b].iter().filter(|&&c| c == b'\n').count() as u64;
            counted.set((b, lines));
            lines + 1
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

    /// `profile` sampled every `dx_m` from 0 to `length_m` (both m): the
    /// `round(length_m / dx_m) + 1` points `i · dx_m` and both tracks' heights there.
    ///
    /// ```
    /// use vehicle_dyn::road::{RoadProfile, SineRoad, TabulatedRoad, Track};
    /// let t = TabulatedRoad::sampled(&SineRoad::report(), 50.0, 0.05).unwrap();
    /// assert_eq!(t.distances_m().len(), 1001);
    /// assert_eq!(t.height_m(Track::Left, 32.5), SineRoad::report().height_m(Track::Left, 32.5));
    /// ```
    ///
    /// # Errors
    /// [`RoadError::Sampling`] unless both are finite and > 0 and give at most 10⁷ points.
    pub fn sampled<R: RoadProfile + ?Sized>(
        profile: &R,
        length_m: f64,
        dx_m: f64,
    ) -> Result<Self, RoadError> {
        let length = length_m;
        if !(length.is_finite() && length > 0.0 && dx_m.is_finite() && dx_m > 0.0)
            || length / dx_m > 1e7
        {
            return Err(RoadError::Sampling { length_m, dx_m });
        }
        let n = (length / dx_m).round() as usize + 1;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * dx_m).collect();
        let l = x
            .iter()
            .map(|&x| profile.height_m(Track::Left, x))
            .collect();
        let r = x
            .iter()
            .map(|&x| profile.height_m(Track::Right, x))
            .collect();
        TabulatedRoad::new(x, l, r)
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

    /// The segment with x[i] ≤ x < x[i+1]; `None` outside the range (and for NaN).
    #[inline]
    fn segment(&self, x: f64) -> Option<&Segment> {
        let segs = &self.segments;
        let (first, last) = (segs.first()?, segs.last()?);
        if !(x >= first.x[0] && x < last.x[1]) {
            return None;
        }
        let n = segs.len();
        // The uniform estimate may be one off through rounding (and the reciprocal); the
        // two loops below make the segment exact either way. It is in 0 … n here; the
        // saturating conversion to u32 is a few instructions cheaper than to usize (a
        // table of 2³² segments, 256 GiB, would only make the loops walk).
        let mut i = match self.uniform {
            Some((x0, inv_dx)) => ((x - x0) * inv_dx) as u32 as usize,
            None => segs.partition_point(|g| g.x[1] <= x),
        }
        .min(n - 1);
        while i > 0 && segs[i].x[0] > x {
            i -= 1;
        }
        while i + 1 < n && segs[i].x[1] <= x {
            i += 1;
        }
        segs.get(i)
    }

    /// The end height held outside the table (the first one for NaN).
    fn held_height_m(&self, track: Track, x_m: f64) -> f64 {
        let z = self.heights_m(track);
        let end = if self.x.last().is_some_and(|&e| x_m >= e) {
            z.last()
        } else {
            z.first()
        };
        end.copied().unwrap_or(0.0)
    }
}

impl RoadProfile for TabulatedRoad {
    #[inline]
    fn height_m(&self, track: Track, x_m: f64) -> f64 {
        let k = track_index(track);
        match self.segment(x_m) {
            Some(g) => g.height(k, x_m),
            None => self.held_height_m(track, x_m),
        }
    }
    #[inline]
    fn slope(&self, track: Track, x_m: f64) -> f64 {
        self.segment(x_m)
            .map_or(0.0, |g| g.slope[track_index(track)])
    }
    #[inline]
    fn height_and_slope(&self, track: Track, x_m: f64) -> (f64, f64) {
        let k = track_index(track);
        match self.segment(x_m) {
            Some(g) => (g.height(k, x_m), g.slope[k]),
            None => (self.held_height_m(track, x_m), 0.0),
        }
    }
    /// Both tracks share the distance grid: one segment search and one interpolation
    /// weight serve both (bit for bit what two `height_and_slope` calls give).
    #[inline]
    fn both_tracks(&self, x_m: f64) -> ([f64; 2], [f64; 2]) {
        match self.segment(x_m) {
            Some(g) => ([g.height(0, x_m), g.height(1, x_m)], g.slope),
            None => (
                [
                    self.held_height_m(Track::Left, x_m),
                    self.held_height_m(Track::Right, x_m),
                ],
                [0.0; 2],
            ),
        }
    }
    /// Keeps the last segment and searches again only when a distance leaves it: at
    /// vehicle speeds the stage distances of a control step fall in one or two segments.
    /// The same bits as [`Self::both_tracks`] at each distance.
    #[inline]
    fn both_tracks_at(&self, x_m: &[f64], height_m: &mut [[f64; 2]], slope: &mut [[f64; 2]]) {
        let mut last: Option<&Segment> = None;
        for ((&x, h), s) in x_m.iter().zip(height_m).zip(slope) {
            last = last
                .filter(|g| x >= g.x[0] && x < g.x[1])
                .or_else(|| self.segment(x));
            let Some(g) = last else {
                // Outside the table (or NaN): the held end heights.
                (*h, *s) = self.both_tracks(x);
                continue;
            };
            *h = [g.height(0, x), g.height(1, x)];
            *s = g.slope;
        }
    }
}

/// Index of a track in a segment's `[left, right]` pairs.
#[inline]
fn track_index(track: Track) -> usize {
    match track {
        Track::Left => 0,
        Track::Right => 1,
    }
}
