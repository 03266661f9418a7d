//! Output: CSV tables (the SVG cross-sections are in the `cdpr` facade's `plot` module).

use std::fmt::Write as _;
use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use cdpr_model::MotionPattern;

use super::analysis::{Metric, PoseReport, WorkspaceMap};
use super::error::{Result, WorkspaceError};

fn flag(v: Option<bool>) -> String {
    v.map(|b| if b { "1" } else { "0" }.to_string()).unwrap_or_default()
}

fn number(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

/// The map as CSV, one row per pose (positions times orientations, in pose order).
///
/// Columns: the pose (`x,y,z,alpha,beta,gamma` for spatial robots, `x,y,z` for
/// translational ones, `x,y,theta` for planar ones; m and rad), `inside` (1/0), then the
/// criteria and metrics that were computed: `wrench_feasible`, `wrench_closure`,
/// `interference_free`, `cable_length_ok` (1/0), `capacity_margin`, `tension_margin`,
/// `condition_number`, `min_cable_distance`. An empty field is a value that does not
/// exist at that pose (a tension margin where the wrench cannot be balanced).
pub fn csv_string(map: &WorkspaceMap) -> String {
    let mut out = String::new();
    csv_rows(map, |row| {
        out.push_str(row);
        Ok::<(), core::convert::Infallible>(())
    })
    .unwrap_or_else(|never| match never {});
    out
}

/// The CSV of [`csv_string`], handed to `sink` one line (with its newline) at a time, so
/// that a file can be written without holding the whole text.
fn csv_rows<E>(
    map: &WorkspaceMap,
    mut sink: impl FnMut(&str) -> core::result::Result<(), E>,
) -> core::result::Result<(), E> {
    let any = |f: fn(&PoseReport) -> bool| map.reports.iter().any(f);
    type Column = (&'static str, fn(&PoseReport) -> String);
    let mut columns: Vec<Column> = Vec::new();
    if any(|r| r.wrench_feasible.is_some()) {
        columns.push(("wrench_feasible", |r| flag(r.wrench_feasible)));
    }
    if any(|r| r.wrench_closure.is_some()) {
        columns.push(("wrench_closure", |r| flag(r.wrench_closure)));
    }
    if any(|r| r.interference.is_some()) {
        columns.push(("interference_free", |r| flag(r.interference.map(|i| i.is_free()))));
    }
    if any(|r| r.cable_length_ok.is_some()) {
        columns.push(("cable_length_ok", |r| flag(r.cable_length_ok)));
    }
    if map.metrics.capacity_margin {
        columns.push((Metric::CapacityMargin.name(), |r| number(r.capacity_margin)));
    }
    if map.metrics.tension_margin {
        columns.push((Metric::TensionMargin.name(), |r| number(r.tension_margin)));
    }
    if map.metrics.condition_number {
        columns.push((Metric::ConditionNumber.name(), |r| number(r.condition_number)));
    }
    if any(|r| r.interference.is_some()) {
        columns.push((Metric::MinCableDistance.name(), |r| number(Metric::MinCableDistance.of(r))));
    }
    let mut out = String::new();
    out.push_str(match map.pattern {
        MotionPattern::Spatial => "x,y,z,alpha,beta,gamma,inside",
        MotionPattern::Translational => "x,y,z,inside",
        MotionPattern::Planar => "x,y,theta,inside",
    });
    for (name, _) in &columns {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    sink(&out)?;
    for (k, r) in map.reports.iter().enumerate() {
        out.clear();
        let (p, o) = map.grid.pose_parts(k);
        let _ = match map.pattern {
            MotionPattern::Spatial => {
                write!(out, "{},{},{},{},{},{}", p.x, p.y, p.z, o.x, o.y, o.z)
            }
            MotionPattern::Translational => write!(out, "{},{},{}", p.x, p.y, p.z),
            MotionPattern::Planar => write!(out, "{},{},{}", p.x, p.y, o.z),
        };
        out.push_str(if r.inside { ",1" } else { ",0" });
        for (_, get) in &columns {
            out.push(',');
            out.push_str(&get(r));
        }
        out.push('\n');
        sink(&out)?;
    }
    Ok(())
}

/// Writes [`csv_string`] to `path`, one row at a time (the text is never held whole:
/// a grid's CSV can be larger than its map).
///
/// # Errors
/// [`WorkspaceError::Io`] when the file cannot be written.
pub fn write_csv(map: &WorkspaceMap, path: &std::path::Path) -> Result<()> {
    use std::io::Write as _;
    let io = |source| WorkspaceError::Io { path: path.to_path_buf(), source };
    let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    csv_rows(map, |row| file.write_all(row.as_bytes())).map_err(io)?;
    file.flush().map_err(io)
}
