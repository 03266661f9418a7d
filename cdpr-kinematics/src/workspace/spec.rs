//! What to ask of a pose: the criteria of membership and the metrics to compute.

use std::vec::Vec;

use nalgebra::SVector;

use super::analysis::Metric;
use super::error::{Result, WorkspaceError, check_finite, check_finite_at};
use super::interference::InterferenceSettings;

/// The external wrench (or set of wrenches) the cables must balance, `W tau + w_e = 0`.
///
/// Wrenches are external wrenches on the platform in the motion pattern's layout
/// (`[f; m]` for spatial robots, `[fx, fy, mz]` for planar ones, `f` for translational
/// ones), in N and N m, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RequiredWrench<const N: usize> {
    /// The platform's weight `g(x)` at the pose (static equilibrium).
    Gravity,
    /// One given external wrench (gravity not added).
    Wrench(SVector<f64, N>),
    /// Every vertex of the box `lo <= w_e <= hi` (gravity not added). Because the set of
    /// balanceable wrenches is convex, balancing the `2^n` vertices balances the box.
    Box {
        /// Lower corner.
        lo: SVector<f64, N>,
        /// Upper corner.
        hi: SVector<f64, N>,
    },
    /// The platform's weight plus every vertex of the box `lo <= w_e <= hi`.
    GravityPlusBox {
        /// Lower corner of the extra wrench.
        lo: SVector<f64, N>,
        /// Upper corner of the extra wrench.
        hi: SVector<f64, N>,
    },
}

impl<const N: usize> RequiredWrench<N> {
    /// Checks that the numbers are finite and boxes are not crossed.
    pub fn validate(&self) -> Result<()> {
        match self {
            RequiredWrench::Gravity => Ok(()),
            RequiredWrench::Wrench(w) => {
                for (k, v) in w.iter().enumerate() {
                    check_finite_at("wrench", k, *v)?;
                }
                Ok(())
            }
            RequiredWrench::Box { lo, hi } | RequiredWrench::GravityPlusBox { lo, hi } => {
                for k in 0..N {
                    check_finite_at("wrench_box.lo", k, lo[k])?;
                    check_finite_at("wrench_box.hi", k, hi[k])?;
                    if lo[k] > hi[k] {
                        return Err(WorkspaceError::OutOfRange {
                            field: "wrench_box.lo",
                            index: Some(k),
                            value: lo[k],
                            reason: "exceeds wrench_box.hi",
                        });
                    }
                }
                Ok(())
            }
        }
    }

    /// The external wrenches to balance at a pose whose gravity wrench is `gravity`:
    /// one wrench, or the `2^n` box vertices (duplicates of a flat box axis removed).
    pub fn vertices(&self, gravity: &SVector<f64, N>, out: &mut Vec<SVector<f64, N>>) {
        out.clear();
        let (base, lo, hi) = match self {
            RequiredWrench::Gravity => {
                out.push(*gravity);
                return;
            }
            RequiredWrench::Wrench(w) => {
                out.push(*w);
                return;
            }
            RequiredWrench::Box { lo, hi } => (SVector::zeros(), lo, hi),
            RequiredWrench::GravityPlusBox { lo, hi } => (*gravity, lo, hi),
        };
        let free: Vec<usize> = (0..N).filter(|&k| lo[k] != hi[k]).collect();
        for mask in 0u64..(1u64 << free.len()) {
            let mut w = base + lo;
            for (bit, &k) in free.iter().enumerate() {
                if mask >> bit & 1 == 1 {
                    w[k] = base[k] + hi[k];
                }
            }
            out.push(w);
        }
    }
}

/// Cable length limits `[l_min, l_max]` (m), the same for every cable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthLimits {
    /// Shortest allowed length (m).
    pub min: f64,
    /// Longest allowed length (m), e.g. what the drum holds.
    pub max: f64,
}

impl LengthLimits {
    /// Checks `0 <= min <= max`, both finite.
    pub fn validate(&self) -> Result<()> {
        check_finite("cable_length.min", self.min)?;
        check_finite("cable_length.max", self.max)?;
        if self.min < 0.0 {
            return Err(WorkspaceError::OutOfRange {
                field: "cable_length.min",
                index: None,
                value: self.min,
                reason: "must be >= 0",
            });
        }
        if self.min > self.max {
            return Err(WorkspaceError::OutOfRange {
                field: "cable_length.max",
                index: None,
                value: self.max,
                reason: "must be >= cable_length.min",
            });
        }
        Ok(())
    }
}

/// The criteria a pose must meet to be in the workspace. A pose is inside when every
/// criterion that is set holds; with none set, every pose is inside.
#[derive(Debug, Clone, PartialEq)]
pub struct Criteria<const N: usize> {
    /// Wrench feasibility: the required wrench(es) can be balanced with tensions within
    /// the robot's limits. [`RequiredWrench::Gravity`] is the static-equilibrium
    /// workspace.
    pub wrench_feasible: Option<RequiredWrench<N>>,
    /// Wrench closure (fully constrained robots): `W` has rank n and a strictly positive
    /// tension vector lies in its null space.
    pub wrench_closure: bool,
    /// Interference checks (cable-cable, cable-platform, cable/platform-obstacle).
    pub interference: Option<InterferenceSettings>,
    /// Cable lengths within limits.
    pub cable_length: Option<LengthLimits>,
}

impl<const N: usize> Default for Criteria<N> {
    /// No criterion.
    fn default() -> Self {
        Criteria {
            wrench_feasible: None,
            wrench_closure: false,
            interference: None,
            cable_length: None,
        }
    }
}

impl<const N: usize> Criteria<N> {
    /// The static-equilibrium workspace: gravity balanced within the tension limits.
    pub fn static_equilibrium() -> Self {
        Criteria { wrench_feasible: Some(RequiredWrench::Gravity), ..Criteria::default() }
    }

    /// The wrench-feasible workspace of `wrench`.
    pub fn wrench_feasible(wrench: RequiredWrench<N>) -> Self {
        Criteria { wrench_feasible: Some(wrench), ..Criteria::default() }
    }

    /// The wrench-closure workspace.
    pub fn wrench_closure() -> Self {
        Criteria { wrench_closure: true, ..Criteria::default() }
    }

    /// The interference-free workspace.
    pub fn interference_free(settings: InterferenceSettings) -> Self {
        Criteria { interference: Some(settings), ..Criteria::default() }
    }
}

/// Whether `given` spells `canonical`, with `-` and `_` taken as the same letter (the
/// command line's names have dashes, Python's identifiers underscores).
pub(super) fn same_name(canonical: &str, given: &str) -> bool {
    let unify = |b: u8| if b == b'-' { b'_' } else { b };
    canonical.len() == given.len()
        && canonical.bytes().zip(given.bytes()).all(|(a, b)| unify(a) == unify(b))
}

/// The workspaces named on the command line (`cdpr workspace --criterion`) and in the
/// Python package (`Robot.workspace(criterion=...)`), each a preset of [`Criteria`].
///
/// ```
/// use cdpr_kinematics::workspace::{Criteria, CriterionKind};
/// let kind = CriterionKind::from_name("wrench-closure").unwrap();
/// assert_eq!(kind.criteria::<6>(), Criteria::wrench_closure());
/// assert_eq!(CriterionKind::from_name("wrench_feasible"), Some(CriterionKind::WrenchFeasible));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CriterionKind {
    /// The platform's weight is balanced within the tension limits
    /// ([`Criteria::static_equilibrium`]).
    WrenchFeasible,
    /// Wrench closure ([`Criteria::wrench_closure`]).
    WrenchClosure,
    /// No cable-cable or cable-platform contact ([`Criteria::interference_free`] with the
    /// default settings, obstacles aside).
    Interference,
}

impl CriterionKind {
    /// Every kind, in the order of the command line's help.
    pub const ALL: [CriterionKind; 3] =
        [CriterionKind::WrenchFeasible, CriterionKind::WrenchClosure, CriterionKind::Interference];

    /// `wrench-feasible`, `wrench-closure` or `interference`.
    pub const fn name(self) -> &'static str {
        match self {
            CriterionKind::WrenchFeasible => "wrench-feasible",
            CriterionKind::WrenchClosure => "wrench-closure",
            CriterionKind::Interference => "interference",
        }
    }

    /// The kind of a name, with `_` accepted for `-` (`wrench_feasible`).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| same_name(k.name(), name))
    }

    /// The criteria of the workspace.
    pub fn criteria<const N: usize>(self) -> Criteria<N> {
        match self {
            CriterionKind::WrenchFeasible => Criteria::static_equilibrium(),
            CriterionKind::WrenchClosure => Criteria::wrench_closure(),
            CriterionKind::Interference => Criteria::interference_free(
                InterferenceSettings::default().platform_obstacle(false),
            ),
        }
    }
}

/// Which per-pose metrics to compute (all off by default: the membership test alone is
/// the fast path).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MetricSelection {
    /// The capacity margin (see [`capacity_margin`](super::capacity_margin)).
    pub capacity_margin: bool,
    /// The minimum-tension margin (see [`StaticsSolver::tension_margin`](super::StaticsSolver::tension_margin)).
    pub tension_margin: bool,
    /// The condition number of `W`.
    pub condition_number: bool,
}

impl MetricSelection {
    /// Every metric.
    pub fn all() -> Self {
        MetricSelection { capacity_margin: true, tension_margin: true, condition_number: true }
    }

    /// The selection with `metric` switched on. [`Metric::MinCableDistance`] is not a
    /// selection: the interference criterion computes it.
    pub fn with(mut self, metric: Metric) -> Self {
        match metric {
            Metric::CapacityMargin => self.capacity_margin = true,
            Metric::TensionMargin => self.tension_margin = true,
            Metric::ConditionNumber => self.condition_number = true,
            Metric::MinCableDistance => {}
        }
        self
    }

    /// Whether any metric is selected.
    pub fn any(&self) -> bool {
        self.capacity_margin || self.tension_margin || self.condition_number
    }
}
