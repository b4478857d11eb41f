//! The errors of the command-line tool and their exit codes.

use std::io;

/// Exit code for errors in what the user gave: files, columns, options, data.
pub const EXIT_USER: u8 = 2;
/// Exit code for internal failures and failures to write output.
pub const EXIT_INTERNAL: u8 = 1;

/// Everything that can go wrong in a `ridectl` command. The message of each variant names
/// the file and, where there is one, the line, field and column.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The input file cannot be opened or read.
    #[error("cannot read {path}: {source}")]
    ReadInput {
        /// The file as given.
        path: String,
        /// The reason from the operating system.
        #[source]
        source: io::Error,
    },
    /// The input file is not UTF-8 text.
    #[error("{path}:{line}: the file is not valid UTF-8 text")]
    NotUtf8 {
        /// The file.
        path: String,
        /// The line holding the first invalid byte (1-based).
        line: usize,
    },
    /// The input file holds nothing, not even a header row.
    #[error(
        "{path}: the file is empty; expected a header row naming the columns, then one row per sample"
    )]
    EmptyFile {
        /// The file.
        path: String,
    },
    /// The input file has a header row but no data rows.
    #[error("{path}: the file has a header row but no data rows")]
    NoDataRows {
        /// The file.
        path: String,
    },
    /// The CSV reader could not make sense of a line.
    #[error("{path}:{line}: malformed CSV: {reason}")]
    Malformed {
        /// The file.
        path: String,
        /// The line (1-based).
        line: u64,
        /// What the CSV reader reported.
        reason: String,
    },
    /// A data row has a different number of fields than the header.
    #[error("{path}:{line}: this row has {found} fields, but the header has {expected}")]
    RaggedRow {
        /// The file.
        path: String,
        /// The line (1-based).
        line: u64,
        /// Fields in the row.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A column selected by an option is not in the header.
    #[error("{path}: no column named {name:?} (given in {option}); the columns are: {available}")]
    UnknownColumn {
        /// The file.
        path: String,
        /// The name asked for.
        name: String,
        /// The option that named it, e.g. `--outputs`.
        option: &'static str,
        /// The header's column names, comma-separated.
        available: String,
    },
    /// A selected column name occurs more than once in the header.
    #[error(
        "{path}:1: column {name:?} appears more than once in the header (fields {fields}); rename the copies"
    )]
    AmbiguousColumn {
        /// The file.
        path: String,
        /// The repeated name.
        name: String,
        /// The 1-based fields holding it, comma-separated.
        fields: String,
    },
    /// The same column was given two roles, or one role twice.
    #[error(
        "column {name:?} is selected twice (in {first} and in {second}); each column can have only one role"
    )]
    DuplicateSelection {
        /// The column name.
        name: String,
        /// The first option that named it.
        first: &'static str,
        /// The second option that named it.
        second: &'static str,
    },
    /// A column option lists an empty name (e.g. `--inputs a,,b`).
    #[error("{option} lists an empty column name")]
    EmptySelection {
        /// The option.
        option: &'static str,
    },
    /// A required column option is missing.
    #[error("{option} is required: name the {what} columns (comma-separated)")]
    MissingSelection {
        /// The option.
        option: &'static str,
        /// What the columns are, e.g. "output".
        what: &'static str,
    },
    /// A selected cell is empty.
    #[error(
        "{path}:{line}:{field}: empty cell in column {column:?}; every selected column needs a number in every row"
    )]
    EmptyCell {
        /// The file.
        path: String,
        /// The line (1-based).
        line: u64,
        /// The field (1-based).
        field: usize,
        /// The column name.
        column: String,
    },
    /// A selected cell is not a number.
    #[error("{path}:{line}:{field}: cannot read {text:?} in column {column:?} as a number")]
    NotANumber {
        /// The file.
        path: String,
        /// The line (1-based).
        line: u64,
        /// The field (1-based).
        field: usize,
        /// The column name.
        column: String,
        /// The cell's text.
        text: String,
    },
    /// A selected cell holds NaN or an infinity (or a number too large for `f64`).
    #[error(
        "{path}:{line}:{field}: {text:?} in column {column:?} is not a finite number; identification needs finite data"
    )]
    NonFinite {
        /// The file.
        path: String,
        /// The line (1-based).
        line: u64,
        /// The field (1-based).
        field: usize,
        /// The column name.
        column: String,
        /// The cell's text.
        text: String,
    },
    /// Too few rows for the ARX order and the number of columns.
    #[error(
        "{path}: too few data rows for order {order}: {rows} rows in {experiments} experiment(s) give {windows} \
         regression windows, but the model has {needed} unknowns per output; one experiment needs at least \
         {needed_rows} rows (lower --order, select fewer columns or give more data)"
    )]
    TooFewSamples {
        /// The file.
        path: String,
        /// Data rows.
        rows: usize,
        /// Experiments (segments).
        experiments: usize,
        /// Regression windows they give.
        windows: usize,
        /// Unknowns per output.
        needed: usize,
        /// Rows one experiment would need.
        needed_rows: usize,
        /// The ARX order.
        order: usize,
    },
    /// The input columns are linearly dependent over their lags.
    #[error(
        "{path}: the input columns are not persistently exciting (the lagged inputs have rank {rank}, \
         {needed} are needed); dependent columns: {columns}"
    )]
    InsufficientExcitation {
        /// The file.
        path: String,
        /// The dependent columns, comma-separated.
        columns: String,
        /// Rank found.
        rank: usize,
        /// Rank needed.
        needed: usize,
    },
    /// An option value that the identification rejects.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// The model file could not be written.
    #[error("cannot write {path}: {source}")]
    WriteOutput {
        /// The output file as given.
        path: String,
        /// The reason from the operating system.
        #[source]
        source: io::Error,
    },
    /// Printing the report failed.
    #[error("cannot print the report: {0}")]
    Print(#[source] io::Error),
    /// A simulation command failed; its message names the file, field, line or run.
    #[error(transparent)]
    Sim(#[from] sim::SimError),
    /// A failure that is not the user's: a bug or a numerical breakdown.
    #[error("internal error: {0}")]
    Internal(String),
}

impl CliError {
    /// The process exit code: [`EXIT_USER`] (2) for errors in the user's input,
    /// [`EXIT_INTERNAL`] (1) for internal failures and failures to write output.
    #[must_use]
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::WriteOutput { source, .. } if source.kind() == io::ErrorKind::InvalidInput => {
                EXIT_USER
            }
            Self::WriteOutput { .. } | Self::Print(_) | Self::Internal(_) => EXIT_INTERNAL,
            Self::Sim(e) if !e.is_input_error() => EXIT_INTERNAL,
            _ => EXIT_USER,
        }
    }
}
