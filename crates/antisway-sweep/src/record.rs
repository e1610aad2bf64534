//! One row of `samples.csv`: a run's parameters and metrics, in the units shown to people
//! (mm, degrees), and the file's reading and writing.
//!
//! Floats are written with Rust's shortest round-trip formatting (`{}`), so reading a file
//! back gives the very same bits; that is what makes a merged sweep identical to an unsharded one.

use std::io::Write;
use std::path::Path;

use crate::error::SweepError;
use crate::evaluate::Metrics;
use crate::sample::Sample;
use crate::spec::{Safety, Value};

/// The metric columns of `samples.csv`, after the parameter columns.
pub const METRIC_COLUMNS: [&str; 7] = [
    "peak_offset_mm",
    "std_offset_mm",
    "max_swing_angle_deg",
    "slip_events",
    "peak_joint_speed_deg_s",
    "limit_crossed",
    "unresolved_events",
];

/// One run: one sample under one controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub sample: u64,
    pub controller: String,
    pub simulation_seed: u64,
    /// Parameter values as written (numbers in SI units, or words), in header order.
    pub parameters: Vec<String>,
    pub peak_offset_mm: f64,
    pub std_offset_mm: f64,
    pub max_swing_angle_deg: f64,
    pub slip_events: u64,
    pub peak_joint_speed_deg_s: f64,
    pub limit_crossed: bool,
    pub unresolved_events: u64,
}

/// Formats a parameter value for the CSV.
pub fn format_value(v: &Value) -> String {
    match v {
        Value::Number(x) => format!("{x}"),
        Value::Text(t) => t.clone(),
    }
}

impl Record {
    /// Builds the record of a run, deciding whether it crossed a safety limit.
    pub fn new(sample: &Sample, controller: &str, m: &Metrics, safety: &Safety) -> Record {
        let peak_offset_mm = m.peak_offset * 1000.0;
        let max_swing_angle_deg = m.max_swing_angle.to_degrees();
        let limit_crossed = peak_offset_mm > safety.max_peak_offset_mm
            || safety
                .max_swing_angle_deg
                .is_some_and(|a| max_swing_angle_deg > a);
        Record {
            sample: sample.index,
            controller: controller.to_string(),
            simulation_seed: sample.simulation_seed,
            parameters: sample.values.iter().map(|(_, v)| format_value(v)).collect(),
            peak_offset_mm,
            std_offset_mm: m.std_offset * 1000.0,
            max_swing_angle_deg,
            slip_events: m.slip_events,
            peak_joint_speed_deg_s: m.peak_joint_speed.to_degrees(),
            limit_crossed,
            unresolved_events: m.unresolved_events,
        }
    }

    /// The value of a numeric parameter column, if present and numeric.
    pub fn parameter(&self, header: &Header, name: &str) -> Option<f64> {
        let i = header.parameters.iter().position(|p| p == name)?;
        self.parameters.get(i)?.parse().ok()
    }
}

/// The header of `samples.csv`: fixed columns, the parameter names, the metric columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    pub parameters: Vec<String>,
}

impl Header {
    fn columns(&self) -> Vec<String> {
        let mut c = vec![
            "sample".to_string(),
            "controller".into(),
            "simulation_seed".into(),
        ];
        c.extend(self.parameters.iter().cloned());
        c.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
        c
    }
}

/// Writes `samples.csv` (header and rows).
pub fn write_csv(path: &Path, header: &Header, records: &[Record]) -> Result<(), SweepError> {
    let file = std::fs::File::create(path).map_err(|e| SweepError::io(path, e))?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
    let err = |e: csv::Error| SweepError::data(path, e.to_string());
    w.write_record(header.columns()).map_err(err)?;
    for r in records {
        let mut row = vec![
            r.sample.to_string(),
            r.controller.clone(),
            r.simulation_seed.to_string(),
        ];
        row.extend(r.parameters.iter().cloned());
        row.push(format!("{}", r.peak_offset_mm));
        row.push(format!("{}", r.std_offset_mm));
        row.push(format!("{}", r.max_swing_angle_deg));
        row.push(r.slip_events.to_string());
        row.push(format!("{}", r.peak_joint_speed_deg_s));
        row.push(if r.limit_crossed { "1" } else { "0" }.to_string());
        row.push(r.unresolved_events.to_string());
        w.write_record(&row).map_err(err)?;
    }
    let inner = w
        .into_inner()
        .map_err(|e| SweepError::data(path, e.to_string()))?;
    let mut inner = inner;
    inner.flush().map_err(|e| SweepError::io(path, e))
}

/// Reads `samples.csv` back.
pub fn read_csv(path: &Path) -> Result<(Header, Vec<Record>), SweepError> {
    let file = std::fs::File::open(path).map_err(|e| SweepError::io(path, e))?;
    let mut rd = csv::Reader::from_reader(std::io::BufReader::new(file));
    let cols: Vec<String> = rd
        .headers()
        .map_err(|e| SweepError::data(path, e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let fixed = 3;
    if cols.len() < fixed + METRIC_COLUMNS.len()
        || cols[..fixed] != ["sample", "controller", "simulation_seed"]
        || cols[cols.len() - METRIC_COLUMNS.len()..] != METRIC_COLUMNS
    {
        return Err(SweepError::data(
            path,
            "not a samples.csv written by `antisway sweep` (unexpected header)",
        ));
    }
    let header = Header {
        parameters: cols[fixed..cols.len() - METRIC_COLUMNS.len()].to_vec(),
    };
    let np = header.parameters.len();
    let mut records = Vec::new();
    for (line, row) in rd.records().enumerate() {
        let row = row.map_err(|e| SweepError::data(path, e.to_string()))?;
        let bad = |col: &str| {
            SweepError::data(
                path,
                format!("row {}: column `{col}` is not a valid number", line + 2),
            )
        };
        let f = |i: usize, col: &str| -> Result<f64, SweepError> {
            row[i].parse::<f64>().map_err(|_| bad(col))
        };
        let u = |i: usize, col: &str| -> Result<u64, SweepError> {
            row[i].parse::<u64>().map_err(|_| bad(col))
        };
        let m = fixed + np;
        records.push(Record {
            sample: u(0, "sample")?,
            controller: row[1].to_string(),
            simulation_seed: u(2, "simulation_seed")?,
            parameters: (fixed..m).map(|i| row[i].to_string()).collect(),
            peak_offset_mm: f(m, METRIC_COLUMNS[0])?,
            std_offset_mm: f(m + 1, METRIC_COLUMNS[1])?,
            max_swing_angle_deg: f(m + 2, METRIC_COLUMNS[2])?,
            slip_events: u(m + 3, METRIC_COLUMNS[3])?,
            peak_joint_speed_deg_s: f(m + 4, METRIC_COLUMNS[4])?,
            limit_crossed: match &row[m + 5] {
                "1" => true,
                "0" => false,
                _ => return Err(bad(METRIC_COLUMNS[5])),
            },
            unresolved_events: u(m + 6, METRIC_COLUMNS[6])?,
        });
    }
    Ok((header, records))
}
