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

/// The columns after the metric columns when the sweep crosses with both arms (the base
/// scenario has `[plan.forearm_crossing]`): peak |δ| of each arm's crossing.
pub const PHASE_COLUMNS: [&str; 2] = ["peak_offset_rear_phase_mm", "peak_offset_forearm_phase_mm"];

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
    /// Peak |δ| of the rear arm's and of the forearm's crossing (mm), for a whole crossing.
    pub phase_peaks_mm: Option<[f64; 2]>,
}

/// Formats a parameter value for the CSV.
pub fn format_value(v: &Value) -> String {
    match v {
        Value::Number(x) => format!("{x}"),
        Value::Text(t) => t.clone(),
    }
}

/// A value for a message: words in quotes, numbers readable (e-notation where plain would
/// print hundreds of digits, as 1e308 or 1e-320 would).
pub fn readable_value(v: &Value) -> String {
    match v {
        Value::Number(x) => antisway_model::Readable(*x, None).to_string(),
        Value::Text(t) => format!("\"{t}\""),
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
            phase_peaks_mm: m.phase_peaks.map(|p| p.map(|x| x * 1000.0)),
        }
    }

    /// The value of a numeric parameter column, if present and numeric.
    pub fn parameter(&self, header: &Header, name: &str) -> Option<f64> {
        let i = header.parameters.iter().position(|p| p == name)?;
        self.parameters.get(i)?.parse().ok()
    }
}

/// The header of `samples.csv`: fixed columns, the parameter names, the metric columns
/// (and the phase columns for a whole crossing).
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    pub parameters: Vec<String>,
    /// Whether the [`PHASE_COLUMNS`] follow the metric columns.
    pub phase_columns: bool,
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
        if self.phase_columns {
            c.extend(PHASE_COLUMNS.iter().map(|s| s.to_string()));
        }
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
        if header.phase_columns {
            match r.phase_peaks_mm {
                Some([rear, forearm]) => {
                    row.push(format!("{rear}"));
                    row.push(format!("{forearm}"));
                }
                None => row.extend([String::new(), String::new()]),
            }
        }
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
    let phase_columns = cols.len() >= fixed + METRIC_COLUMNS.len() + PHASE_COLUMNS.len()
        && cols[cols.len() - PHASE_COLUMNS.len()..] == PHASE_COLUMNS;
    let metrics_end = cols.len()
        - if phase_columns {
            PHASE_COLUMNS.len()
        } else {
            0
        };
    if metrics_end < fixed + METRIC_COLUMNS.len()
        || cols[..fixed] != ["sample", "controller", "simulation_seed"]
        || cols[metrics_end - METRIC_COLUMNS.len()..metrics_end] != METRIC_COLUMNS
    {
        return Err(SweepError::data(
            path,
            "not a samples.csv written by `antisway sweep` (unexpected header)",
        ));
    }
    let header = Header {
        parameters: cols[fixed..metrics_end - METRIC_COLUMNS.len()].to_vec(),
        phase_columns,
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
            phase_peaks_mm: match (phase_columns, row.get(m + 7), row.get(m + 8)) {
                (true, Some(""), Some("")) => None,
                (true, _, _) => Some([f(m + 7, PHASE_COLUMNS[0])?, f(m + 8, PHASE_COLUMNS[1])?]),
                (false, _, _) => None,
            },
        });
    }
    Ok((header, records))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(sample: u64, phases: Option<[f64; 2]>) -> Record {
        Record {
            sample,
            controller: "pid".into(),
            simulation_seed: 7 + sample,
            parameters: vec!["0.1".into(), "tail".into()],
            peak_offset_mm: 1.0 / 3.0,
            std_offset_mm: 0.1,
            max_swing_angle_deg: 0.2,
            slip_events: 3,
            peak_joint_speed_deg_s: 4.5,
            limit_crossed: false,
            unresolved_events: 0,
            phase_peaks_mm: phases,
        }
    }

    /// samples.csv read back gives the same records and header, with and without the
    /// phase columns of a whole crossing (a run without them written as empty cells).
    #[test]
    fn samples_csv_round_trips_with_and_without_phase_columns() {
        let dir = crate::tmp_path::TmpPath::dir("record", "round-trip");
        let path = dir.join("samples.csv");
        for (phase_columns, records) in [
            (false, vec![record(0, None), record(1, None)]),
            (
                true,
                vec![
                    record(0, Some([0.1 / 3.0, 2.0 / 7.0])),
                    record(1, None),
                    record(2, Some([5.0, 4.0])),
                ],
            ),
        ] {
            let header = Header {
                parameters: vec!["friction_variation".into(), "wind_side".into()],
                phase_columns,
            };
            write_csv(&path, &header, &records).unwrap();
            let text = std::fs::read_to_string(&path).unwrap();
            assert_eq!(
                text.lines()
                    .next()
                    .unwrap()
                    .ends_with("peak_offset_forearm_phase_mm"),
                phase_columns
            );
            let (h, r) = read_csv(&path).unwrap();
            assert_eq!(h, header);
            assert_eq!(r, records);
        }
    }
}
