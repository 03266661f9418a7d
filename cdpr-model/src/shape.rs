//! Convex solids for the interference checks: the platform's shape and the obstacles of
//! the workspace analysis are one type, [`Shape`], given in a frame of its own (the
//! platform frame, an obstacle's frame), and checked by one function,
//! [`Shape::check`].
//!
//! The native model files write a platform shape as a table tagged by `type`
//! (`box`, `ball`, `convex_hull`) with 3-vectors as arrays, in SI units:
//!
//! ```toml
//! [platform.shape]
//! type = "box"
//! center = [0.0, 0.0, 0.0]
//! half_extents = [0.3, 0.25, 0.2]
//! ```

use alloc::vec::Vec;
use core::fmt;

use nalgebra::Vector3;

/// A convex solid in its own frame (m).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)
)]
pub enum Shape {
    /// A box centred at `center` with the given half extents, its axes those of the frame.
    Box {
        /// Centre of the box (m).
        #[cfg_attr(feature = "serde", serde(with = "xyz"))]
        center: Vector3<f64>,
        /// Half extents along x, y, z (m), all positive.
        #[cfg_attr(feature = "serde", serde(with = "xyz"))]
        half_extents: Vector3<f64>,
    },
    /// A ball.
    Ball {
        /// Centre of the ball (m).
        #[cfg_attr(feature = "serde", serde(with = "xyz"))]
        center: Vector3<f64>,
        /// Radius (m), positive.
        radius: f64,
    },
    /// The convex hull of these points (m): at least 4, not all in a plane.
    ConvexHull {
        /// The points (m).
        #[cfg_attr(feature = "serde", serde(with = "xyz_list"))]
        points: Vec<Vector3<f64>>,
    },
}

/// What is wrong with a [`Shape`]. Carries names and numbers only (`Copy`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ShapeProblem {
    /// A coordinate or the radius is NaN or infinite.
    NonFinite {
        /// `"center"`, `"half_extents"`, `"radius"` or `"points"`.
        field: &'static str,
        /// The axis (0 to 2) of `center` and `half_extents`, the point of `points`, 0 for
        /// `radius`.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A half extent or the radius is zero or negative.
    NonPositive {
        /// `"half_extents"` or `"radius"`.
        field: &'static str,
        /// The (smallest) value.
        value: f64,
    },
    /// A convex hull of fewer than 4 points.
    TooFewPoints {
        /// The number of points.
        count: usize,
    },
    /// The points of a convex hull lie in a plane (or on a line): the hull has no volume.
    /// [`Shape::check`] does not test this (a flat plate is a valid description); the
    /// interference checks, which need a solid, do.
    Flat,
}

impl fmt::Display for ShapeProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ShapeProblem::NonFinite { field, index, value } => {
                write!(f, "`{field}[{index}]` holds {value}, which is not finite")
            }
            ShapeProblem::NonPositive { field, value } => {
                write!(f, "`{field}` must be positive, got {value}")
            }
            ShapeProblem::TooFewPoints { count } => {
                write!(f, "a convex hull needs at least 4 points, got {count}")
            }
            ShapeProblem::Flat => f.write_str("the convex hull of the points is flat"),
        }
    }
}

impl Shape {
    /// A box centred at the frame's origin.
    pub fn cuboid(half_extents: Vector3<f64>) -> Self {
        Shape::Box { center: Vector3::zeros(), half_extents }
    }

    /// A ball centred at the frame's origin.
    pub fn ball(radius: f64) -> Self {
        Shape::Ball { center: Vector3::zeros(), radius }
    }

    /// Checks that every number is finite, extents and radii are positive and a hull has
    /// at least 4 points. Flat hulls pass (see [`ShapeProblem::Flat`]).
    pub fn check(&self) -> Result<(), ShapeProblem> {
        fn finite(field: &'static str, v: &Vector3<f64>) -> Result<(), ShapeProblem> {
            match v.iter().position(|c| !c.is_finite()) {
                Some(index) => Err(ShapeProblem::NonFinite { field, index, value: v[index] }),
                None => Ok(()),
            }
        }
        match self {
            Shape::Box { center, half_extents } => {
                finite("center", center)?;
                finite("half_extents", half_extents)?;
                let smallest = half_extents.min();
                if smallest <= 0.0 {
                    return Err(ShapeProblem::NonPositive {
                        field: "half_extents",
                        value: smallest,
                    });
                }
            }
            Shape::Ball { center, radius } => {
                finite("center", center)?;
                if !radius.is_finite() {
                    return Err(ShapeProblem::NonFinite {
                        field: "radius",
                        index: 0,
                        value: *radius,
                    });
                }
                if *radius <= 0.0 {
                    return Err(ShapeProblem::NonPositive { field: "radius", value: *radius });
                }
            }
            Shape::ConvexHull { points } => {
                for (k, p) in points.iter().enumerate() {
                    if let Some(&value) = p.iter().find(|c| !c.is_finite()) {
                        return Err(ShapeProblem::NonFinite { field: "points", index: k, value });
                    }
                }
                if points.len() < 4 {
                    return Err(ShapeProblem::TooFewPoints { count: points.len() });
                }
            }
        }
        Ok(())
    }
}

/// A 3-vector as the array `[x, y, z]` in files.
#[cfg(feature = "serde")]
mod xyz {
    use nalgebra::Vector3;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &Vector3<f64>, s: S) -> Result<S::Ok, S::Error> {
        [v.x, v.y, v.z].serialize(s)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vector3<f64>, D::Error> {
        <[f64; 3]>::deserialize(d).map(Vector3::from)
    }
}

/// A list of 3-vectors as an array of `[x, y, z]` arrays in files.
#[cfg(feature = "serde")]
mod xyz_list {
    use alloc::vec::Vec;
    use nalgebra::Vector3;
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &[Vector3<f64>], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|p| [p.x, p.y, p.z]))
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Vec<Vector3<f64>>, D::Error> {
        let points = Vec::<[f64; 3]>::deserialize(d)?;
        Ok(points.into_iter().map(Vector3::from).collect())
    }
}
