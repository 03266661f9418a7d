//! Running code on a robot whose sizes are only known when its file is read.
//!
//! Two ways, for two kinds of code:
//!
//! * **The dynamic path**, for analysis tools (IK, FK, tension distribution, workspace
//!   maps): [`with_dyn_robot!`](crate::with_dyn_robot) builds a
//!   [`DynRobot<3>`](crate::DynRobot) or [`DynRobot<6>`](crate::DynRobot) from the model's
//!   number of degrees of freedom and runs the same generic code on it. Any cable count
//!   works, and the code is compiled twice, once per n.
//! * **Fixed sizes**, for real-time code that must not allocate (the controllers, the
//!   simulator, the hardware runner): a [`FixedSizes`] list names the `(n, m)` pairs to
//!   compile, and [`FixedSizes::dispatch`] hands the model's [`Robot<N, M>`] to a
//!   [`FixedSizeVisitor`]. The [`fixed_sizes!`](crate::fixed_sizes) macro generates the
//!   list and the dispatch from the same tokens, so they cannot disagree;
//!   [`StandardSizes`] is the default list, and a tuple `(A, B)` of lists tries `A`, then
//!   `B`, so that a crate can add its own sizes:
//!
//! ```
//! use cdpr_model::{FixedSizeVisitor, FixedSizes, Robot, StandardSizes, fixed_sizes, presets};
//!
//! fixed_sizes!(
//!     /// The large robots of our lab.
//!     pub struct LabSizes = [(6, 20), (6, 24)];
//! );
//!
//! /// The cable count, computed on the fixed-size robot.
//! struct CableCount;
//!
//! impl FixedSizeVisitor for CableCount {
//!     type Output = usize;
//!     fn task(&self) -> &str {
//!         "counting cables"
//!     }
//!     fn visit<const N: usize, const M: usize>(self, robot: Robot<N, M>) -> usize {
//!         robot.tension_min().len()
//!     }
//! }
//!
//! type Sizes = (StandardSizes, LabSizes);
//! assert_eq!(Sizes::dispatch(presets::hrpcable(), CableCount)?, 8);
//! assert!(Sizes::sizes().contains(&(6, 24)));
//!
//! // A size in no list is an error naming the size, the lists and the task.
//! let mut big = presets::hrpcable();
//! big.cables.extend_from_within(..);
//! big.cables.extend_from_within(..);
//! let err = Sizes::dispatch(big, CableCount).unwrap_err().to_string();
//! assert!(err.contains("n = 6, m = 32") && err.contains("LabSizes") && err.contains("counting"));
//! # Ok::<(), cdpr_model::ModelError>(())
//! ```
//!
//! Each listed size instantiates the visitor's code once, so a list costs compile time in
//! proportion to its length and to what its visitors do: keep the dispatch of heavy code
//! (a simulator, a controller) to one call site per program.

use alloc::string::String;
use alloc::vec::Vec;

use crate::error::{ErrorKind, ModelError, Result};
use crate::model::RobotModel;
use crate::robot::Robot;

/// Code that runs on a robot of any fixed size `(N, M)`; see [`FixedSizes::dispatch`].
pub trait FixedSizeVisitor {
    /// What [`FixedSizeVisitor::visit`] returns.
    type Output;

    /// What the visitor does, for the error when the model's size is not listed (for
    /// example `cdpr simulate`).
    fn task(&self) -> &str;

    /// Runs on the model's robot, built with its sizes fixed.
    fn visit<const N: usize, const M: usize>(self, robot: Robot<N, M>) -> Self::Output;
}

/// What [`FixedSizes::try_visit`] did.
// The model travels by value from list to list once per dispatch; boxing it to even out
// the variants would only add an allocation per list tried.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Visit<V: FixedSizeVisitor> {
    /// The size is in the list: the robot was built and visited, or its validation failed.
    Visited(Result<V::Output>),
    /// The size is not in the list: the model and the visitor, for the next list to try.
    NotListed(RobotModel, V),
}

/// A list of `(n, m)` sizes compiled for fixed-size code. Define one with
/// [`fixed_sizes!`](crate::fixed_sizes); combine two with a tuple `(A, B)`.
pub trait FixedSizes {
    /// The name of the list, for error messages.
    fn name() -> String;

    /// The `(n, m)` pairs of the list, in order (a combination lists each pair once).
    fn sizes() -> Vec<(usize, usize)>;

    /// Whether `(n, m)` is in the list.
    fn contains(n: usize, m: usize) -> bool {
        Self::sizes().contains(&(n, m))
    }

    /// Builds the model's [`Robot<N, M>`] and runs `visitor` on it when the model's size
    /// is in the list (the robot's own validation may still fail); gives the model and
    /// the visitor back otherwise.
    fn try_visit<V: FixedSizeVisitor>(model: RobotModel, visitor: V) -> Visit<V>;

    /// Builds the model's [`Robot<N, M>`] and runs `visitor` on it.
    ///
    /// # Errors
    /// An invalid model; [`ErrorKind::Unsupported`] when its size is not in the list, with
    /// the size, the list's sizes and the visitor's task in the message.
    fn dispatch<V: FixedSizeVisitor>(model: RobotModel, visitor: V) -> Result<V::Output> {
        match Self::try_visit(model, visitor) {
            Visit::Visited(result) => result,
            Visit::NotListed(model, visitor) => Err(not_listed(
                model.dof(),
                model.cable_count(),
                visitor.task(),
                &Self::name(),
                &Self::sizes(),
            )),
        }
    }
}

/// The error for a size outside a list.
fn not_listed(n: usize, m: usize, task: &str, list: &str, sizes: &[(usize, usize)]) -> ModelError {
    let mut listed = String::new();
    for (k, (n, m)) in sizes.iter().enumerate() {
        if k > 0 {
            listed.push_str(", ");
        }
        listed.push_str(&alloc::format!("({n}, {m})"));
    }
    ModelError::new(ErrorKind::Unsupported).with_field("cables").with_value(m as f64).with_detail(
        alloc::format!(
            "{task} runs on robots whose size is fixed at compile time, and n = {n}, m = {m} \
             is not among the sizes of {list}: {listed}"
        ),
    )
}

impl<A: FixedSizes, B: FixedSizes> FixedSizes for (A, B) {
    fn name() -> String {
        alloc::format!("({}, {})", A::name(), B::name())
    }

    fn sizes() -> Vec<(usize, usize)> {
        let mut sizes = A::sizes();
        for size in B::sizes() {
            if !sizes.contains(&size) {
                sizes.push(size);
            }
        }
        sizes
    }

    fn contains(n: usize, m: usize) -> bool {
        A::contains(n, m) || B::contains(n, m)
    }

    fn try_visit<V: FixedSizeVisitor>(model: RobotModel, visitor: V) -> Visit<V> {
        match A::try_visit(model, visitor) {
            Visit::NotListed(model, visitor) => B::try_visit(model, visitor),
            visited => visited,
        }
    }
}

/// Defines a [`FixedSizes`] list: a unit struct whose sizes and dispatch come from the
/// same tokens.
///
/// ```
/// cdpr_model::fixed_sizes!(
///     /// Our two robots.
///     pub struct OurSizes = [(6, 8), (3, 4)];
/// );
/// use cdpr_model::FixedSizes;
/// assert_eq!(OurSizes::sizes(), vec![(6, 8), (3, 4)]);
/// ```
///
/// Every n must be a motion pattern's (3 or 6) and every m at least n; a listed size
/// that could never match is a compile error, and so is a duplicate (an unreachable
/// pattern under `#[deny(unreachable_patterns)]`).
#[macro_export]
macro_rules! fixed_sizes {
    ($(#[$meta:meta])* $vis:vis struct $name:ident = [$(($n:literal, $m:literal)),* $(,)?];) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
        $vis struct $name;

        const _: () = {
            $(::core::assert!(
                ($n == 3 || $n == 6) && $m >= $n,
                ::core::concat!(
                    "fixed_sizes!: (", ::core::stringify!($n), ", ", ::core::stringify!($m),
                    ") is not a robot size: n is 3 or 6 and m >= n"
                )
            );)*
        };

        impl $crate::FixedSizes for $name {
            fn name() -> $crate::__private::String {
                $crate::__private::String::from(::core::stringify!($name))
            }

            fn sizes() -> $crate::__private::Vec<(usize, usize)> {
                $crate::__private::Vec::from([$(($n, $m)),*])
            }

            #[deny(unreachable_patterns)]
            fn try_visit<V: $crate::FixedSizeVisitor>(
                model: $crate::RobotModel,
                visitor: V,
            ) -> $crate::dispatch::Visit<V> {
                match (model.dof(), model.cable_count()) {
                    $(($n, $m) => $crate::dispatch::Visit::Visited(
                        $crate::Robot::<$n, $m>::new(model).map(|robot| visitor.visit(robot)),
                    ),)*
                    _ => $crate::dispatch::Visit::NotListed(model, visitor),
                }
            }
        }
    };
}

fixed_sizes!(
    /// The default list: every motion pattern's n (3 and 6) with every m from n to 16,
    /// 25 sizes.
    pub struct StandardSizes = [
        (3, 3), (3, 4), (3, 5), (3, 6), (3, 7), (3, 8), (3, 9), (3, 10),
        (3, 11), (3, 12), (3, 13), (3, 14), (3, 15), (3, 16),
        (6, 6), (6, 7), (6, 8), (6, 9), (6, 10), (6, 11), (6, 12), (6, 13),
        (6, 14), (6, 15), (6, 16),
    ];
);

/// Runs generic code on the [`DynRobot`](crate::DynRobot) of a [`RobotModel`] of any
/// size: `with_dyn_robot!(model, robot => expr)` builds `DynRobot<3>` or `DynRobot<6>`
/// for the model's number of degrees of freedom and evaluates `expr` with `robot` bound
/// to it, so `expr` is compiled once per n. It evaluates to `Result<T, ModelError>`
/// where `expr: T` (an invalid model is the error).
///
/// ```
/// use cdpr_model::{presets, with_dyn_robot};
/// let lengths = with_dyn_robot!(presets::hrpcable(), robot => {
///     let x = nalgebra::SVector::zeros();
///     robot.lengths(&x).iter().copied().collect::<Vec<f64>>()
/// }).unwrap();
/// assert_eq!(lengths.len(), 8);
/// ```
#[macro_export]
macro_rules! with_dyn_robot {
    ($model:expr, $robot:ident => $body:expr) => {{
        let model: $crate::RobotModel = $model;
        match model.dof() {
            3 => match $crate::DynRobot::<3>::new(model) {
                ::core::result::Result::Ok($robot) => ::core::result::Result::Ok($body),
                ::core::result::Result::Err(e) => ::core::result::Result::Err(e),
            },
            _ => match $crate::DynRobot::<6>::new(model) {
                ::core::result::Result::Ok($robot) => ::core::result::Result::Ok($body),
                ::core::result::Result::Err(e) => ::core::result::Result::Err(e),
            },
        }
    }};
}
