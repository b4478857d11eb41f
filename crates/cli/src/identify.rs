//! `ridectl identify`: CSV columns to `gpc_core::identify`, then the fit report and the
//! model file. All numerics are gpc-core's; this module only converts.

use crate::args::IdentifyArgs;
use crate::error::CliError;
use crate::output::write_atomically;
use crate::report::{self, Summary};
use crate::table::Table;
use faer::Mat;
use gpc_core::{ArxModel, ArxSpec, Channel, DataArray, IdentificationError, Segment, identify};
use std::io::Write;
use std::path::Path;

/// The sample data set embedded in the binary (see `data/README.md`).
pub const SAMPLE_CSV: &str = include_str!("../../../data/quarter_car_id.csv");
/// How the embedded sample is named in reports and messages.
pub const SAMPLE_NAME: &str = "embedded sample data set (data/quarter_car_id.csv)";
/// Default output columns of the embedded sample.
pub const SAMPLE_OUTPUTS: &[&str] = &["body_accel_mps2", "susp_travel_m"];
/// Default input (control) columns of the embedded sample.
pub const SAMPLE_INPUTS: &[&str] = &["force_N"];
/// Default disturbance columns of the embedded sample.
pub const SAMPLE_DISTURBANCES: &[&str] = &["road_m"];

/// The columns chosen for each role, by name.
#[derive(Debug)]
struct Selection {
    outputs: Vec<String>,
    inputs: Vec<String>,
    disturbances: Vec<String>,
    segment: Option<String>,
}

fn owned(names: &[&str]) -> Vec<String> {
    names.iter().map(|&s| s.to_owned()).collect()
}

impl Selection {
    /// The selection from the options; without `--data` every column option defaults to
    /// the embedded sample's columns.
    fn from_args(args: &IdentifyArgs) -> Result<Self, CliError> {
        let sample = args.data.is_none();
        let pick = |given: &Option<Vec<String>>, default: &[&str]| {
            given.clone().or_else(|| sample.then(|| owned(default)))
        };
        let outputs = pick(&args.outputs, SAMPLE_OUTPUTS).ok_or(CliError::MissingSelection {
            option: "--outputs",
            what: "output",
        })?;
        let inputs = pick(&args.inputs, SAMPLE_INPUTS).ok_or(CliError::MissingSelection {
            option: "--inputs",
            what: "input",
        })?;
        let disturbances = pick(&args.disturbances, SAMPLE_DISTURBANCES).unwrap_or_default();
        let selection = Self {
            outputs,
            inputs,
            disturbances,
            segment: args.segment_column.clone(),
        };
        selection.check()?;
        Ok(selection)
    }

    fn roles(&self) -> Vec<(&'static str, &[String])> {
        vec![
            ("--outputs", self.outputs.as_slice()),
            ("--inputs", self.inputs.as_slice()),
            ("--disturbances", self.disturbances.as_slice()),
            ("--segment-column", self.segment.as_slice()),
        ]
    }

    /// No empty names, at least one output and input, no column in two roles.
    fn check(&self) -> Result<(), CliError> {
        let mut seen: Vec<(&str, &'static str)> = Vec::new();
        for (option, names) in self.roles() {
            if names.iter().any(String::is_empty)
                || (names.is_empty() && matches!(option, "--outputs" | "--inputs"))
            {
                return Err(CliError::EmptySelection { option });
            }
            for name in names {
                if let Some(&(_, first)) = seen.iter().find(|(n, _)| n == name) {
                    return Err(CliError::DuplicateSelection {
                        name: name.clone(),
                        first,
                        second: option,
                    });
                }
                seen.push((name, option));
            }
        }
        Ok(())
    }
}

/// The selected columns as matrices (samples × channels) and the experiment bounds.
struct Data {
    y: Mat<f64>,
    u: Mat<f64>,
    d: Option<Mat<f64>>,
    segments: Vec<(usize, usize)>,
}

fn matrix(table: &Table, names: &[String], option: &'static str) -> Result<Mat<f64>, CliError> {
    let columns = names
        .iter()
        .map(|name| table.numeric(table.column(name, option)?))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Mat::from_fn(table.rows(), columns.len(), |k, j| {
        columns[j][k]
    }))
}

impl Data {
    fn from_table(table: &Table, sel: &Selection) -> Result<Self, CliError> {
        // Resolve every name first, so an unknown column is reported before a bad cell.
        for (option, names) in sel.roles() {
            for name in names {
                table.column(name, option)?;
            }
        }
        let segments = match &sel.segment {
            Some(name) => table.segments_by(table.column(name, "--segment-column")?),
            None => vec![(0, table.rows())],
        };
        Ok(Self {
            y: matrix(table, &sel.outputs, "--outputs")?,
            u: matrix(table, &sel.inputs, "--inputs")?,
            d: if sel.disturbances.is_empty() {
                None
            } else {
                Some(matrix(table, &sel.disturbances, "--disturbances")?)
            },
            segments,
        })
    }

    fn experiments(&self) -> Vec<Segment<'_>> {
        self.segments
            .iter()
            .map(|&(start, len)| {
                let exp = Segment::new(
                    self.u.as_ref().subrows(start, len),
                    self.y.as_ref().subrows(start, len),
                );
                match &self.d {
                    Some(d) => exp.with_disturbances(d.as_ref().subrows(start, len)),
                    None => exp,
                }
            })
            .collect()
    }
}

/// The CSV column name of a gpc-core channel.
fn channel_name(sel: &Selection, channel: Channel) -> String {
    let name =
        |list: &[String], i: usize| list.get(i).cloned().unwrap_or_else(|| channel.to_string());
    match channel {
        Channel::Control(i) => name(&sel.inputs, i),
        Channel::Disturbance(i) => name(&sel.disturbances, i),
        Channel::Output(i) => name(&sel.outputs, i),
        Channel::Bilinear { control, output } => {
            format!(
                "{}*{}",
                name(&sel.inputs, control),
                name(&sel.outputs, output)
            )
        }
    }
}

/// Turns an identification error into a message in the file's terms.
fn map_error(err: IdentificationError, table: &Table, sel: &Selection, data: &Data) -> CliError {
    let path = table.source.clone();
    match err {
        IdentificationError::TooFewSamples {
            samples,
            experiments,
            windows,
            needed,
            needed_samples,
            order,
        } => CliError::TooFewSamples {
            path,
            rows: samples,
            experiments,
            windows,
            needed,
            needed_rows: needed_samples,
            order,
        },
        IdentificationError::InsufficientExcitation {
            channels,
            rank,
            needed,
        } => {
            let mut names: Vec<String> = Vec::new();
            for c in channels {
                let n = channel_name(sel, c);
                if !names.contains(&n) {
                    names.push(n);
                }
            }
            CliError::InsufficientExcitation {
                path,
                columns: names.join(", "),
                rank,
                needed,
            }
        }
        IdentificationError::NonFinite {
            array,
            experiment,
            row,
            column,
            value,
        } => {
            // The CLI rejects non-finite cells while parsing; this maps gpc-core's own check.
            let list = match array {
                DataArray::U => &sel.inputs,
                DataArray::Y => &sel.outputs,
                DataArray::D => &sel.disturbances,
            };
            let name = list.get(column).cloned().unwrap_or_default();
            let data_row = data
                .segments
                .get(experiment)
                .map_or(row, |&(start, _)| start + row);
            let field = table
                .headers
                .iter()
                .position(|h| *h == name)
                .map_or(0, |i| i + 1);
            let line = if data_row < table.rows() {
                table.line(data_row)
            } else {
                0
            };
            CliError::NonFinite {
                path,
                line,
                field,
                column: name,
                text: value.to_string(),
            }
        }
        e
        @ (IdentificationError::InvalidOrder { .. } | IdentificationError::InvalidSpec { .. }) => {
            CliError::InvalidOption(e.to_string())
        }
        e => CliError::Internal(e.to_string()),
    }
}

/// Runs `ridectl identify` with its report going to `stdout`.
///
/// # Errors
/// Any [`CliError`]; on error no output file is created or changed.
pub fn run(args: &IdentifyArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let (source, bytes) = match &args.data {
        Some(path) => {
            let source = path.display().to_string();
            let bytes = std::fs::read(path).map_err(|e| CliError::ReadInput {
                path: source.clone(),
                source: e,
            })?;
            (source, bytes)
        }
        None => (SAMPLE_NAME.to_owned(), SAMPLE_CSV.as_bytes().to_vec()),
    };
    let sel = Selection::from_args(args)?;
    let table = Table::parse(&source, &bytes)?;
    let data = Data::from_table(&table, &sel)?;

    let order = args.order as usize;
    let spec = ArxSpec::new(order, sel.outputs.len(), sel.inputs.len())
        .disturbances(sel.disturbances.len())
        .direct_control(!args.no_direct_feedthrough)
        .direct_disturbance(!args.no_direct_disturbance)
        .ridge(args.ridge)
        .remove_mean(args.remove_mean)
        .method(args.method.into());
    let model =
        identify(&spec, &data.experiments()).map_err(|e| map_error(e, &table, &sel, &data))?;
    let model = model
        .with_metadata(gpc_core::ModelMetadata {
            output_names: sel.outputs.clone(),
            control_names: sel.inputs.clone(),
            disturbance_names: sel.disturbances.clone(),
            sample_time_s: None,
        })
        .map_err(|e| map_error(e, &table, &sel, &data))?;
    let fit = model
        .fit_report()
        .ok_or_else(|| CliError::Internal("the identified model has no fit report".into()))?;

    let summary = Summary {
        source: &table.source,
        rows: table.rows(),
        experiments: data.segments.len(),
        spec: &spec,
        outputs: &sel.outputs,
        inputs: &sel.inputs,
        disturbances: &sel.disturbances,
        fit,
        written_to: args.out.as_deref(),
    };
    if let Some(out) = &args.out {
        save_model(&model, out)?;
    }
    let text = if args.json {
        report::json(&summary)?
    } else {
        report::human(&summary)
    };
    stdout.write_all(text.as_bytes()).map_err(CliError::Print)?;
    stdout.flush().map_err(CliError::Print)
}

/// Serialises the model (versioned format of gpc-core), checks that it reads back, and
/// writes it atomically.
fn save_model(model: &ArxModel, out: &Path) -> Result<(), CliError> {
    let mut json = serde_json::to_string_pretty(model)
        .map_err(|e| CliError::Internal(format!("cannot serialise the model: {e}")))?;
    json.push('\n');
    // A model file that does not load is worse than none (e.g. a non-finite number would
    // be written as null).
    serde_json::from_str::<ArxModel>(&json)
        .map_err(|e| CliError::Internal(format!("the serialised model does not read back: {e}")))?;
    write_atomically(out, json.as_bytes()).map_err(|e| CliError::WriteOutput {
        path: out.display().to_string(),
        source: e,
    })
}
