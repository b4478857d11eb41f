//! CSV text to named numeric columns: the conversion layer between files and gpc-core.
//!
//! The accepted format: UTF-8 text (a leading byte-order mark is skipped), comma-separated,
//! `\n` or `\r\n` line ends, a header row naming the columns, then one row per sample with
//! as many fields as the header. Fields may be quoted and are trimmed of surrounding
//! spaces. Only the selected columns must hold numbers; others may hold anything.

use crate::error::CliError;

/// A parsed CSV file: the header and the raw rows, with the line each row came from.
#[derive(Debug)]
pub struct Table {
    /// How the source is named in messages (the path as given).
    pub source: String,
    /// Column names from the header row, trimmed.
    pub headers: Vec<String>,
    records: Vec<csv::StringRecord>,
    lines: Vec<u64>,
}

/// Line number (1-based) of byte `offset` in `bytes`.
fn line_of(bytes: &[u8], offset: usize) -> usize {
    1 + bytes[..offset.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// The line (1-based) on which a record starts. csv's own line counter is off with
/// `\r\n` line ends, and its byte offset can point at the line end before the record
/// (or at skipped blank lines), so skip line-end bytes first, then count `\n`s.
fn record_line(bytes: &[u8], newlines: &[usize], pos: Option<&csv::Position>) -> u64 {
    let Some(pos) = pos else { return 0 };
    let mut at = usize::try_from(pos.byte())
        .unwrap_or(usize::MAX)
        .min(bytes.len());
    while at < bytes.len() && matches!(bytes[at], b'\r' | b'\n') {
        at += 1;
    }
    1 + newlines.partition_point(|&n| n < at) as u64
}

impl Table {
    /// Parses CSV bytes; `source` names them in messages.
    ///
    /// # Errors
    /// Non-UTF-8 text, an empty file, a malformed or ragged row, or a header without rows.
    pub fn parse(source: &str, bytes: &[u8]) -> Result<Self, CliError> {
        let path = || source.to_owned();
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let text = std::str::from_utf8(bytes).map_err(|e| CliError::NotUtf8 {
            path: path(),
            line: line_of(bytes, e.valid_up_to()),
        })?;
        if text.trim().is_empty() {
            return Err(CliError::EmptyFile { path: path() });
        }
        let newlines: Vec<usize> = (0..text.len())
            .filter(|&i| text.as_bytes()[i] == b'\n')
            .collect();
        let line_at = |pos: Option<&csv::Position>| record_line(text.as_bytes(), &newlines, pos);
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let malformed = |e: &csv::Error| CliError::Malformed {
            path: path(),
            line: line_at(e.position()).max(1),
            reason: e.to_string(),
        };
        let headers: Vec<String> = reader
            .headers()
            .map_err(|e| malformed(&e))?
            .iter()
            .map(str::to_owned)
            .collect();
        let mut records = Vec::new();
        let mut lines = Vec::new();
        for result in reader.records() {
            let record = result.map_err(|e| malformed(&e))?;
            let line = line_at(record.position());
            if record.len() != headers.len() {
                return Err(CliError::RaggedRow {
                    path: path(),
                    line,
                    found: record.len(),
                    expected: headers.len(),
                });
            }
            records.push(record);
            lines.push(line);
        }
        if records.is_empty() {
            return Err(CliError::NoDataRows { path: path() });
        }
        Ok(Self {
            source: source.to_owned(),
            headers,
            records,
            lines,
        })
    }

    /// Number of data rows.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.records.len()
    }

    /// The line (1-based) of data row `row`.
    #[must_use]
    pub fn line(&self, row: usize) -> u64 {
        self.lines[row]
    }

    /// The index of the column called `name`, which `option` selected.
    ///
    /// # Errors
    /// [`CliError::UnknownColumn`] listing the available names, or
    /// [`CliError::AmbiguousColumn`] when the header holds the name twice.
    pub fn column(&self, name: &str, option: &'static str) -> Result<usize, CliError> {
        let found: Vec<usize> = (0..self.headers.len())
            .filter(|&i| self.headers[i] == name)
            .collect();
        match found.as_slice() {
            [index] => Ok(*index),
            [] => Err(CliError::UnknownColumn {
                path: self.source.clone(),
                name: name.to_owned(),
                option,
                available: self.headers.join(", "),
            }),
            many => Err(CliError::AmbiguousColumn {
                path: self.source.clone(),
                name: name.to_owned(),
                fields: many
                    .iter()
                    .map(|i| (i + 1).to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        }
    }

    /// The raw text of the cell at `row`, column `col`.
    #[must_use]
    pub fn text(&self, row: usize, col: usize) -> &str {
        &self.records[row][col]
    }

    /// The values of column `col` as finite numbers.
    ///
    /// # Errors
    /// An empty cell, text that is not a number, or a non-finite number, naming the file,
    /// line, field and column.
    pub fn numeric(&self, col: usize) -> Result<Vec<f64>, CliError> {
        let column = || self.headers[col].clone();
        let path = || self.source.clone();
        let field = col + 1;
        (0..self.rows())
            .map(|row| {
                let text = self.text(row, col);
                let line = self.line(row);
                if text.is_empty() {
                    return Err(CliError::EmptyCell {
                        path: path(),
                        line,
                        field,
                        column: column(),
                    });
                }
                match text.parse::<f64>() {
                    Ok(value) if value.is_finite() => Ok(value),
                    Ok(_) => Err(CliError::NonFinite {
                        path: path(),
                        line,
                        field,
                        column: column(),
                        text: text.to_owned(),
                    }),
                    Err(_) => Err(CliError::NotANumber {
                        path: path(),
                        line,
                        field,
                        column: column(),
                        text: text.to_owned(),
                    }),
                }
            })
            .collect()
    }

    /// Splits the rows into experiments where the text of column `col` changes from one
    /// row to the next: `(first row, number of rows)` of each.
    #[must_use]
    pub fn segments_by(&self, col: usize) -> Vec<(usize, usize)> {
        let mut segments = Vec::new();
        let mut start = 0;
        for row in 1..self.rows() {
            if self.text(row, col) != self.text(row - 1, col) {
                segments.push((start, row - start));
                start = row;
            }
        }
        segments.push((start, self.rows() - start));
        segments
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bom_crlf_quotes_and_spaces_are_accepted() {
        let t = Table::parse("t.csv", b"\xEF\xBB\xBFa,\"b\"\r\n1, 2\r\n 3 ,\"4\"\r\n").unwrap();
        assert_eq!(t.headers, ["a", "b"]);
        assert_eq!(t.numeric(0).unwrap(), [1.0, 3.0]);
        assert_eq!(t.numeric(1).unwrap(), [2.0, 4.0]);
        assert_eq!(t.line(1), 3);
    }

    #[test]
    fn line_numbers_survive_crlf_blank_lines_and_quoted_newlines() {
        let t = Table::parse("t.csv", b"a,b\r\n1,2\r\n\r\n3,4\r\n").unwrap();
        assert_eq!((t.line(0), t.line(1)), (2, 4));
        let t = Table::parse("t.csv", b"a,b\n\n1,\"x\ny\"\n\n\n3,4").unwrap();
        assert_eq!((t.line(0), t.line(1)), (3, 7));
    }

    #[test]
    fn line_numbers_count_from_the_header() {
        let t = Table::parse("t.csv", b"a\n1\n2\nx\n").unwrap();
        let err = t.numeric(0).unwrap_err().to_string();
        assert!(err.starts_with("t.csv:4:1:"), "{err}");
    }

    #[test]
    fn invalid_utf8_names_its_line() {
        let err = Table::parse("t.csv", b"a\n1\n\xFF\n")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("t.csv:3:"), "{err}");
    }

    #[test]
    fn segments_split_where_the_value_changes() {
        let t = Table::parse("t.csv", b"s,v\na,1\na,2\nb,3\na,4\n").unwrap();
        assert_eq!(t.segments_by(0), [(0, 2), (2, 1), (3, 1)]);
    }
}
