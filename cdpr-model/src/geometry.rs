//! Degenerate geometry: what a valid model can still get wrong.
//!
//! [`RobotModel::validate`] checks each number on its own (finite, positive, ordered
//! limits). A robot made of such numbers can still be unable to hold its platform: all
//! anchors at one point, or a cable that starts where it ends. [`RobotModel::geometry_issues`]
//! looks at the model at its **reference pose**, the zero pose (the platform frame on
//! the base frame, which is where the importers place the platform of a file), and
//! reports
//!
//! * cables of zero length there (errors: such a cable has no direction),
//! * a wrench matrix W of rank below n there (an error: some wrench cannot be produced at
//!   all, so the platform cannot be held),
//! * cables that share an anchor point (a warning: two winches cannot draw from one point,
//!   so this is most often a copy-paste slip), and a platform whose attachment points
//!   all coincide although it rotates (a warning, with the rank error it causes: many
//!   robots join two cables at one attachment point, but not all of them).
//!
//! ```
//! use cdpr_model::{geometry::GeometryIssue, presets};
//! assert!(presets::hrpcable().geometry_issues().is_empty());
//!
//! let mut model = presets::hrpcable();
//! for c in &mut model.cables {
//!     c.anchor = nalgebra::Vector3::new(0.0, 0.0, 3.0); // every cable from one point
//! }
//! let issues = model.geometry_issues();
//! assert!(issues.iter().any(|i| matches!(i, GeometryIssue::RankDeficient { rank: 3, dof: 6 })));
//! assert!(issues.iter().any(GeometryIssue::is_error));
//! assert!(issues.iter().any(|i| i.to_string().contains("cables 1, 2, 3, 4, 5, 6, 7, 8 share")));
//! ```

use alloc::string::String;
use alloc::vec::Vec;
use core::fmt;

use nalgebra::{DMatrix, Vector3};

use crate::model::RobotModel;
use crate::pattern::MotionPattern;
use crate::with_dyn_robot;

/// Points closer than this (m), relative to the robot's size when it is larger than 1 m,
/// are one point; a cable this short has zero length.
pub const POINT_TOLERANCE: f64 = 1e-9;

/// Singular values of W below this fraction of the largest count as zero.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// A problem of the model's geometry at its reference pose (the zero pose); see the
/// [module](self). Cable indices are 0-based; the messages count from 1.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum GeometryIssue {
    /// The cable vectors at the reference pose overflow (points near the largest `f64`).
    NonFinite {
        /// The cables whose vector `a_i - b_i` is not finite.
        cables: Vec<usize>,
    },
    /// Cables whose anchor is their attachment point at the reference pose.
    ZeroLength {
        /// The cables.
        cables: Vec<usize>,
    },
    /// The wrench matrix at the reference pose has rank below n.
    RankDeficient {
        /// The numerical rank of W.
        rank: usize,
        /// The number of degrees of freedom n.
        dof: usize,
    },
    /// Cables that share an anchor point: each group is one point.
    CoincidentAnchors {
        /// The groups of cables, each of two or more.
        groups: Vec<Vec<usize>>,
    },
    /// Every attachment point is the same, on a platform that rotates.
    CoincidentAttachments,
}

impl GeometryIssue {
    /// Whether the robot cannot work as modelled (an error), rather than looking suspect
    /// (a warning).
    pub fn is_error(&self) -> bool {
        matches!(
            self,
            GeometryIssue::NonFinite { .. }
                | GeometryIssue::ZeroLength { .. }
                | GeometryIssue::RankDeficient { .. }
        )
    }
}

/// `1, 2, 3` for 0-based indices.
fn cable_list(cables: &[usize]) -> String {
    let mut s = String::new();
    for (k, c) in cables.iter().enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        s.push_str(&alloc::format!("{}", c + 1));
    }
    s
}

fn cables_word(cables: &[usize]) -> &'static str {
    if cables.len() == 1 { "cable" } else { "cables" }
}

fn groups_text(f: &mut fmt::Formatter<'_>, groups: &[Vec<usize>], what: &str) -> fmt::Result {
    for (k, g) in groups.iter().enumerate() {
        if k > 0 {
            write!(f, "; ")?;
        }
        write!(f, "cables {} share one {what}", cable_list(g))?;
    }
    Ok(())
}

impl fmt::Display for GeometryIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GeometryIssue::NonFinite { cables } => write!(
                f,
                "{} {}: the cable vector a_i - b_i overflows; the coordinates are too large \
                 for f64 arithmetic",
                cables_word(cables),
                cable_list(cables)
            ),
            GeometryIssue::ZeroLength { cables } => write!(
                f,
                "{} {} {} zero length at the reference pose (the zero pose): the anchor is the \
                 attachment point, so the cable has no direction to pull in",
                cables_word(cables),
                cable_list(cables),
                if cables.len() == 1 { "has" } else { "have" }
            ),
            GeometryIssue::RankDeficient { rank, dof } => write!(
                f,
                "the wrench matrix W at the reference pose (the zero pose) has rank {rank}, \
                 below n = {dof}: the cables cannot produce every force and moment, so the \
                 platform cannot be held (look for anchors or attachment points that \
                 coincide or line up)"
            ),
            GeometryIssue::CoincidentAnchors { groups } => groups_text(f, groups, "anchor point"),
            GeometryIssue::CoincidentAttachments => f.write_str(
                "all cables share one attachment point: the platform is held at a single \
                 point, and no cable can exert a moment about it",
            ),
        }
    }
}

/// The groups (two or more) of indices whose points lie within `tolerance` of each
/// other, chained: sorted by x, then compared with the neighbours within `tolerance` in
/// x, so that large cable counts stay fast.
fn coincident(points: &[Vector3<f64>], tolerance: f64) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&i, &j| points[i].x.total_cmp(&points[j].x));
    // Union-find over the pairs found, smallest index as the root.
    let mut root: Vec<usize> = (0..points.len()).collect();
    fn find(root: &mut [usize], mut i: usize) -> usize {
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if points[j].x - points[i].x > tolerance {
                break;
            }
            if (points[j] - points[i]).norm() <= tolerance {
                let (a, b) = (find(&mut root, i), find(&mut root, j));
                root[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of: Vec<Option<usize>> = alloc::vec![None; points.len()];
    for i in 0..points.len() {
        let r = find(&mut root, i);
        match group_of[r] {
            Some(g) => groups[g].push(i),
            None => {
                group_of[r] = Some(groups.len());
                groups.push(alloc::vec![i]);
            }
        }
    }
    groups.retain(|g| g.len() > 1);
    groups
}

impl RobotModel {
    /// The problems of the geometry at the reference pose (the zero pose), errors first;
    /// empty for a sound robot. See the [`geometry`](crate::geometry) module. The model is
    /// assumed valid ([`RobotModel::validate`]); an invalid one reports nothing.
    pub fn geometry_issues(&self) -> Vec<GeometryIssue> {
        let anchors: Vec<Vector3<f64>> = self.cables.iter().map(|c| c.anchor).collect();
        let attachments: Vec<Vector3<f64>> = self.cables.iter().map(|c| c.attachment).collect();
        let extent = anchors.iter().chain(&attachments).map(|p| p.amax()).fold(1.0, f64::max);
        let tolerance = POINT_TOLERANCE * extent;
        let dof = self.dof();
        let Ok((lengths, w)) = with_dyn_robot!(self.clone(), robot => {
            let x = nalgebra::SVector::zeros();
            let w = robot.wrench_matrix(&x);
            (robot.lengths(&x), DMatrix::from_fn(w.nrows(), w.ncols(), |r, c| w[(r, c)]))
        }) else {
            return Vec::new();
        };
        let mut issues = Vec::new();
        let overflowing: Vec<usize> =
            (0..lengths.len()).filter(|&i| !lengths[i].is_finite()).collect();
        if !overflowing.is_empty() {
            // W is not finite either; its rank means nothing.
            issues.push(GeometryIssue::NonFinite { cables: overflowing });
        } else {
            let short: Vec<usize> =
                (0..lengths.len()).filter(|&i| lengths[i] <= tolerance).collect();
            if !short.is_empty() {
                issues.push(GeometryIssue::ZeroLength { cables: short });
            }
            let singular = w.singular_values();
            let largest = singular.max();
            let rank = singular.iter().filter(|&&s| s > RANK_TOLERANCE * largest).count();
            if rank < dof {
                issues.push(GeometryIssue::RankDeficient { rank, dof });
            }
        }
        let groups = coincident(&anchors, tolerance);
        if !groups.is_empty() {
            issues.push(GeometryIssue::CoincidentAnchors { groups });
        }
        // A platform that only translates is a point: its attachments may well coincide.
        if self.motion_pattern != MotionPattern::Translational
            && coincident(&attachments, tolerance)
                .first()
                .is_some_and(|g| g.len() == attachments.len())
        {
            issues.push(GeometryIssue::CoincidentAttachments);
        }
        issues
    }
}
