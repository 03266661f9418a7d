//! Every SVG figure of the project, in one place (feature `plot`, plotters with its SVG
//! backend): workspace cross-sections ([`section_svg`], [`write_svg`]) and the time
//! series and path views of simulation runs ([`figures`]).
//!
//! Text is written as SVG `<text>` (sans-serif), so no font files are needed.
//!
//! ```
//! use cdpr::kinematics::workspace::{
//!     Criteria, MetricSelection, OrientationSet, PoseGrid, PositionGrid, WorkspaceAnalyzer,
//! };
//! use cdpr::model::{Robot, presets};
//! use cdpr::plot::{SectionPlot, section_svg};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let robot = Robot::<6, 8>::new(presets::hrpcable())?;
//! let analyzer =
//!     WorkspaceAnalyzer::new(robot, Criteria::static_equilibrium(), MetricSelection::default())?;
//! // A vertical xz section through y = 0: 9 x 1 x 7 positions, R = I.
//! let positions = PositionGrid::new([9, 1, 7], [-2.0, 2.0, 0.0, 0.0, 0.4, 2.2])?;
//! let map = analyzer.evaluate_grid(&PoseGrid::new(positions, OrientationSet::identity()), None)?;
//! let svg = section_svg(&map, &SectionPlot::default())?;
//! assert!(svg.contains("x (m)") && svg.contains("z (m)"));
//! # Ok(())
//! # }
//! ```

use std::path::PathBuf;

pub mod figures;
mod workspace;

pub use workspace::{Plane, SectionPlot, section_svg, write_svg};

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The map has no such section: planar robots have only the xy plane.
    #[error("planar robots have only the xy section, not {plane:?}")]
    Plane {
        /// The plane asked for.
        plane: Plane,
    },
    /// The drawing backend failed on an in-memory SVG.
    #[error("SVG drawing failed: {message}")]
    Drawing {
        /// The backend's message (its error types are not `Send`).
        message: String,
    },
    /// A figure file could not be drawn or written.
    #[error("figure {}: {message}", .path.display())]
    Figure {
        /// The file.
        path: PathBuf,
        /// The backend's message (its error types are not `Send`).
        message: String,
    },
    /// The SVG file could not be written.
    #[error("{}: cannot be written", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}
