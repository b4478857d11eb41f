//! The one table of run metrics: each column of a summary row with its unit, what it is and
//! how it is read from (and written back into) a [`SummaryRow`]. It drives the
//! `summary.csv` header, cells and parser ([`crate::summary`]), the MCAP `/metrics`
//! schema ([`crate::mcap_log`]), the plots against speed ([`crate::plots::Metric`]) and the
//! Python module's summary dict (`ridectl.sweep`, through [`CSV_COLUMNS`] and
//! [`SummaryRow::csv_cells`]). `summary.json` is the serde form of [`SummaryRow`]; a test
//! checks that its keys are this table's names plus the JSON-only fields.
//!
//! The metrics themselves are computed in [`crate::metrics::run_metrics`] (the report's
//! eqs 27–32, ISO 2631-1 and the absorbed power, `docs/design.md` §13) and normalised
//! by the open loop in [`SummaryRow::new`].

use super::SummaryRow;

/// What a column holds, and so how its cell is written and parsed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Text (road and controller names).
    Text,
    /// A whole number.
    Count,
    /// A number (always present).
    Number,
    /// A number that may be absent (an empty cell).
    Optional,
}

/// One cell's value.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Text.
    Text(String),
    /// A whole number.
    Count(usize),
    /// A number.
    Number(f64),
    /// A number that may be absent.
    Optional(Option<f64>),
}

impl Cell {
    /// The cell as `summary.csv` writes it: floats in Rust's shortest round-trip form, so a
    /// value read back is bit-identical; an absent number is empty.
    #[must_use]
    pub fn to_csv(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Count(n) => n.to_string(),
            Cell::Number(v) => format!("{v:?}"),
            Cell::Optional(v) => v.map_or_else(String::new, |v| format!("{v:?}")),
        }
    }

    fn text(self) -> String {
        match self {
            Cell::Text(s) => s,
            _ => String::new(),
        }
    }

    fn count(&self) -> usize {
        match self {
            Cell::Count(n) => *n,
            _ => 0,
        }
    }

    fn number(&self) -> f64 {
        match self {
            Cell::Number(v) => *v,
            Cell::Optional(v) => v.unwrap_or(f64::NAN),
            _ => f64::NAN,
        }
    }

    fn optional(&self) -> Option<f64> {
        match self {
            Cell::Optional(v) => *v,
            Cell::Number(v) => Some(*v),
            _ => None,
        }
    }
}

/// One column of the summary.
#[derive(Debug, Clone, Copy)]
pub struct Column {
    /// The column's name (the `summary.csv` header, the JSON key, the Python dict key).
    pub name: &'static str,
    /// Its unit (SI, or km/h for the speed; empty where it has none).
    pub unit: &'static str,
    /// What it is and how it is computed.
    pub description: &'static str,
    /// What it holds.
    pub kind: Kind,
    /// Its value in a row.
    pub get: fn(&SummaryRow) -> Cell,
    /// Writes a parsed cell back into a row (`None`: not read back from `summary.csv`).
    pub set: Option<fn(&mut SummaryRow, Cell)>,
}

impl Column {
    /// Parses a `summary.csv` cell of this column.
    ///
    /// # Errors
    /// The text is not a number (or a whole number) where the column wants one.
    pub fn parse(&self, text: &str) -> Result<Cell, String> {
        let number = || {
            text.parse::<f64>()
                .map_err(|_| format!("column {}: `{text}` is not a number", self.name))
        };
        Ok(match self.kind {
            Kind::Text => Cell::Text(text.to_owned()),
            Kind::Count => Cell::Count(
                text.parse()
                    .map_err(|_| format!("column {}: `{text}`", self.name))?,
            ),
            Kind::Number => Cell::Number(number()?),
            Kind::Optional if text.is_empty() => Cell::Optional(None),
            Kind::Optional => Cell::Optional(Some(number()?)),
        })
    }

    /// The description with its unit, as the MCAP schema and plots show it.
    #[must_use]
    pub fn described(&self) -> String {
        if self.unit.is_empty() {
            self.description.to_owned()
        } else {
            format!("{}, {}", self.description, self.unit)
        }
    }
}

/// Declares the columns once: [`CSV_COLUMNS`] (their names, in order) and [`COLUMNS`].
macro_rules! columns {
    ($($name:ident: $kind:ident, $unit:literal, $desc:literal;)*) => {
        /// The column names of `summary.csv`, in order.
        pub const CSV_COLUMNS: [&str; [$(stringify!($name)),*].len()] =
            [$(stringify!($name)),*];

        /// The columns, in [`CSV_COLUMNS`] order.
        pub static COLUMNS: [Column; CSV_COLUMNS.len()] = [$(Column {
            name: stringify!($name),
            unit: $unit,
            description: $desc,
            kind: Kind::$kind,
            get: |r| columns!(@get $kind, r, $name),
            set: columns!(@set $kind, $name),
        }),*];
    };
    (@get Text, $r:ident, $name:ident) => { Cell::Text($r.$name.clone()) };
    (@get Count, $r:ident, $name:ident) => { Cell::Count($r.$name) };
    (@get Number, $r:ident, $name:ident) => { Cell::Number($r.$name) };
    (@get Optional, $r:ident, r1_matched) => { Cell::Optional($r.response_match.map(|m| m.r1)) };
    (@get Optional, $r:ident, match_j_y_ratio) => {
        Cell::Optional($r.response_match.map(|m| m.ratio()))
    };
    (@get Optional, $r:ident, $name:ident) => { Cell::Optional($r.$name) };
    (@set Text, $name:ident) => { Some(|r, c| r.$name = c.text()) };
    (@set Count, $name:ident) => { Some(|r, c| r.$name = c.count()) };
    (@set Number, $name:ident) => { Some(|r, c| r.$name = c.number()) };
    // The response match is not read back from the CSV (summary.json holds all of it).
    (@set Optional, r1_matched) => { None };
    (@set Optional, match_j_y_ratio) => { None };
    (@set Optional, $name:ident) => { Some(|r, c| r.$name = c.optional()) };
}

columns! {
    road: Text, "", "road name";
    speed_kmh: Number, "km/h", "vehicle speed";
    controller: Text, "", "controller name";
    steps: Count, "", "control steps simulated";
    j_y: Number, "sensor units²", "response objective J_y = mean(LPF(yᵀQ₁y)) (report eq 27)";
    j_y_hat: Number, "", "normalised response Ĵ_y = J_y / J_y of the open loop (eq 30)";
    j_f_n2: Number, "N²", "force objective J_F = mean(LPF(ΣF²)) (eq 28)";
    j_p_w2: Number, "W²", "power objective J_P = mean(LPF(Σ(F·v)²)) (eq 29)";
    rms_force_n: Number, "N", "RMS actuator force √J_F";
    rms_power_w: Number, "W", "RMS actuator power √J_P";
    e_force_per_n: Optional, "1/N", "force-normalised effectiveness (1 − Ĵ_y)/√J_F (eq 31), none for the open loop";
    e_power_per_w: Optional, "1/W", "power-normalised effectiveness (1 − Ĵ_y)/√J_P (eq 32), none for the open loop";
    peak_force_n: Number, "N", "peak |actuator force| over the corners";
    rms_body_accel_mps2: Number, "m/s²", "RMS body vertical acceleration at the CG";
    peak_body_accel_mps2: Number, "m/s²", "peak |body vertical acceleration| at the CG";
    rms_travel_m: Number, "m", "RMS suspension travel over the corners";
    peak_travel_m: Number, "m", "peak |suspension travel| over the corners";
    rms_dynamic_tire_load_ratio: Number, "", "RMS dynamic tire load / static load";
    peak_dynamic_tire_load_ratio: Number, "", "peak |dynamic tire load| / static load";
    iso_aw_mps2: Number, "m/s²", "ISO 2631-1 Wk-weighted RMS vertical acceleration a_w at the driver";
    vdv_mps175: Number, "m/s^1.75", "ISO 2631-1 vibration dose value at the driver";
    absorbed_power_w: Number, "W", "vertical absorbed power at the driver (6 W limit)";
    absorbed_power_cg_w: Number, "W", "vertical absorbed power at the CG";
    iso_aw_cg_mps2: Number, "m/s²", "ISO 2631-1 a_w at the CG";
    vdv_cg_mps175: Number, "m/s^1.75", "ISO 2631-1 vibration dose value at the CG";
    peak_driver_accel_mps2: Number, "m/s²", "peak |vertical acceleration| at the driver (NRMM 2.5 g obstacle limit)";
    stop_contact_fraction: Number, "", "fraction of the run on a bump or rebound stop, the largest over the corners";
    peak_stop_force_n: Number, "N", "peak |stop force|, the largest over the corners";
    lift_off_fraction: Number, "", "fraction of the run with a tire lifted off, the largest over the corners";
    rms_driver_accel_mps2: Number, "m/s²", "RMS vertical acceleration at the driver";
    r1_matched: Optional, "", "the control weight R1 the response match chose (summary.json holds the whole match)";
    match_j_y_ratio: Optional, "", "J_y of the matched run over the target's";
}

/// The column named `name`.
#[must_use]
pub fn column(name: &str) -> Option<&'static Column> {
    COLUMNS.iter().find(|c| c.name == name)
}

/// The number in column `name` of `row` (NaN where it is absent or not a number).
#[must_use]
pub fn number(row: &SummaryRow, name: &str) -> f64 {
    column(name).map_or(f64::NAN, |c| (c.get)(row).number())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// summary.json's keys are the table's names (those read back) plus the JSON-only
    /// fields; so the two cannot drift apart.
    #[test]
    fn json_keys_are_the_table_s_columns() {
        let row = SummaryRow {
            response_match: None,
            ..SummaryRow::default()
        };
        let json = serde_json::to_value(&row).unwrap();
        let mut keys: Vec<&str> = json
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        keys.sort_unstable();
        let mut expected: Vec<&str> = COLUMNS
            .iter()
            .filter(|c| c.set.is_some())
            .map(|c| c.name)
            .chain(["corners"])
            .collect();
        expected.sort_unstable();
        assert_eq!(keys, expected);
    }

    /// Every column a row has written back equals the row's (the set and get agree).
    #[test]
    fn cells_round_trip_through_their_columns() {
        let mut row = SummaryRow::default();
        for (k, c) in COLUMNS.iter().enumerate() {
            let cell = match c.kind {
                Kind::Text => Cell::Text(format!("t{k}")),
                Kind::Count => Cell::Count(k),
                Kind::Number => Cell::Number(k as f64 + 0.25),
                Kind::Optional => Cell::Optional(Some(k as f64 + 0.5)),
            };
            if let Some(set) = c.set {
                set(&mut row, cell.clone());
                assert_eq!((c.get)(&row), cell, "{}", c.name);
            }
        }
        assert_eq!(row.j_y, 4.25);
        assert_eq!(row.e_power_per_w, Some(11.5));
        assert_eq!(number(&row, "rms_force_n"), 8.25);
        assert!(number(&row, "r1_matched").is_nan());
    }
}
