//! Position grids and orientation sets.

use std::vec::Vec;

use nalgebra::{SVector, Vector3};

use cdpr_model::MotionPattern;

use super::error::{Result, WorkspaceError, check_finite, check_finite_at};

/// One axis of a position grid: `count` cells of equal width over `[min, max]`, sampled
/// at the cell centres `min + (i + 1/2) (max - min) / count`. A zero-width axis
/// (`min == max`) has exactly one point, at `min`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Lower bound (m).
    pub min: f64,
    /// Upper bound (m).
    pub max: f64,
    /// Number of points (cells).
    pub count: usize,
}

impl Axis {
    /// The `i`-th sample.
    pub fn coordinate(&self, i: usize) -> f64 {
        if self.count <= 1 && self.min == self.max {
            return self.min;
        }
        self.min + (i as f64 + 0.5) * (self.max - self.min) / self.count as f64
    }

    /// The cell width `(max - min) / count` (m).
    pub fn cell_width(&self) -> f64 {
        (self.max - self.min) / self.count as f64
    }

    fn validate(&self, axis: char) -> Result<()> {
        let k = match axis {
            'x' => 0,
            'y' => 1,
            _ => 2,
        };
        check_finite(["bounds.x0", "bounds.y0", "bounds.z0"][k], self.min)?;
        check_finite(["bounds.x1", "bounds.y1", "bounds.z1"][k], self.max)?;
        let reason = if self.count == 0 {
            "needs at least 1 point"
        } else if self.min > self.max {
            "the lower bound exceeds the upper bound"
        } else if self.min == self.max && self.count != 1 {
            "zero-width bounds take exactly 1 point"
        } else {
            return Ok(());
        };
        Err(WorkspaceError::InvalidGrid {
            axis,
            min: self.min,
            max: self.max,
            count: self.count,
            reason,
        })
    }
}

/// A regular grid of platform positions over a box. Points are numbered with x fastest:
/// `index = ix + nx (iy + ny iz)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionGrid {
    /// The x axis.
    pub x: Axis,
    /// The y axis.
    pub y: Axis,
    /// The z axis (a single point for planar robots, whose z is ignored).
    pub z: Axis,
}

impl PositionGrid {
    /// A grid of `counts = [nx, ny, nz]` points over `bounds = [x0, x1, y0, y1, z0, z1]`.
    ///
    /// # Errors
    /// A zero count, non-finite or crossed bounds, several points on a zero-width axis.
    pub fn new(counts: [usize; 3], bounds: [f64; 6]) -> Result<Self> {
        let axis = |k: usize| Axis { min: bounds[2 * k], max: bounds[2 * k + 1], count: counts[k] };
        let grid = PositionGrid { x: axis(0), y: axis(1), z: axis(2) };
        grid.x.validate('x')?;
        grid.y.validate('y')?;
        grid.z.validate('z')?;
        Ok(grid)
    }

    /// The axes, x, y, z.
    pub fn axes(&self) -> [Axis; 3] {
        [self.x, self.y, self.z]
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.count * self.y.count * self.z.count
    }

    /// Whether the grid has no points (never true for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid indices `(ix, iy, iz)` of point `index`.
    pub fn indices(&self, index: usize) -> [usize; 3] {
        let ix = index % self.x.count;
        let rest = index / self.x.count;
        [ix, rest % self.y.count, rest / self.y.count]
    }

    /// The point number of grid indices `(ix, iy, iz)`.
    pub fn index(&self, ix: usize, iy: usize, iz: usize) -> usize {
        ix + self.x.count * (iy + self.y.count * iz)
    }

    /// The position of point `index`.
    pub fn position(&self, index: usize) -> Vector3<f64> {
        let [ix, iy, iz] = self.indices(index);
        Vector3::new(self.x.coordinate(ix), self.y.coordinate(iy), self.z.coordinate(iz))
    }

    /// The measure of one cell: the product of the cell widths of the axes with non-zero
    /// width (m^3 for a 3-D box; m^2 for a slice with one zero-width axis, and for planar
    /// robots, whose z axis is left out; a length for a line; 0 when every axis has zero
    /// width, as isolated points have no extent). The workspace volume is the number of inside
    /// points times this measure: the midpoint-rule estimate of the measure of the
    /// workspace within the box, which converges as the grid is refined.
    pub fn cell_measure(&self, pattern: MotionPattern) -> f64 {
        let axes: &[Axis] =
            if pattern.is_planar() { &[self.x, self.y] } else { &[self.x, self.y, self.z] };
        let mut extended = axes.iter().filter(|a| a.max > a.min).peekable();
        if extended.peek().is_none() {
            return 0.0;
        }
        extended.map(Axis::cell_width).product()
    }
}

/// The orientations evaluated at every position, as Euler XYZ angles
/// `(alpha, beta, gamma)` (rad). Planar robots use `gamma` as `theta` (alpha = beta = 0);
/// translational robots only take the identity.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationSet {
    angles: Vec<Vector3<f64>>,
}

impl OrientationSet {
    /// The identity orientation only (the constant-orientation workspace at R = I).
    pub fn identity() -> Self {
        OrientationSet { angles: std::vec![Vector3::zeros()] }
    }

    /// One orientation.
    pub fn single(angles: Vector3<f64>) -> Self {
        OrientationSet { angles: std::vec![angles] }
    }

    /// The given orientations.
    ///
    /// # Errors
    /// An empty list or a non-finite angle.
    pub fn new(angles: Vec<Vector3<f64>>) -> Result<Self> {
        if angles.is_empty() {
            return Err(WorkspaceError::NoOrientations { axis: None });
        }
        for (k, a) in angles.iter().enumerate() {
            for (c, v) in a.iter().enumerate() {
                let field = ["orientation.alpha", "orientation.beta", "orientation.gamma"][c];
                check_finite_at(field, k, *v)?;
            }
        }
        Ok(OrientationSet { angles })
    }

    /// The tensor grid of `counts[k]` angles from `min[k]` to `max[k]` inclusive (one
    /// angle at the midpoint when `counts[k] = 1`), for a total-orientation workspace
    /// over a range of tilts.
    ///
    /// # Errors
    /// A zero count or non-finite bound.
    pub fn grid(min: Vector3<f64>, max: Vector3<f64>, counts: [usize; 3]) -> Result<Self> {
        let mut axes: [Vec<f64>; 3] = Default::default();
        for k in 0..3 {
            check_finite_at("orientation.min", k, min[k])?;
            check_finite_at("orientation.max", k, max[k])?;
            if counts[k] == 0 {
                return Err(WorkspaceError::NoOrientations { axis: Some(k) });
            }
            axes[k] = (0..counts[k])
                .map(|i| {
                    if counts[k] == 1 {
                        0.5 * (min[k] + max[k])
                    } else {
                        min[k] + (max[k] - min[k]) * i as f64 / (counts[k] - 1) as f64
                    }
                })
                .collect();
        }
        let mut angles = Vec::new();
        for &c in &axes[2] {
            for &b in &axes[1] {
                for &a in &axes[0] {
                    angles.push(Vector3::new(a, b, c));
                }
            }
        }
        Ok(OrientationSet { angles })
    }

    /// The orientations.
    pub fn angles(&self) -> &[Vector3<f64>] {
        &self.angles
    }

    /// Number of orientations.
    pub fn len(&self) -> usize {
        self.angles.len()
    }

    /// Whether the set is empty (never true when built by the constructors).
    pub fn is_empty(&self) -> bool {
        self.angles.is_empty()
    }
}

/// A position grid times an orientation set. Pose `k` is position `k / n_o`, orientation
/// `k % n_o` (`n_o` orientations).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseGrid {
    /// Positions.
    pub positions: PositionGrid,
    /// Orientations, evaluated at every position.
    pub orientations: OrientationSet,
}

impl PoseGrid {
    /// A grid of poses.
    pub fn new(positions: PositionGrid, orientations: OrientationSet) -> Self {
        PoseGrid { positions, orientations }
    }

    /// Number of poses (positions times orientations).
    pub fn pose_count(&self) -> usize {
        self.positions.len() * self.orientations.len()
    }

    /// Checks that the grid fits a motion pattern: planar robots need one z point and
    /// `alpha = beta = 0`; translational robots only the identity orientation.
    ///
    /// # Errors
    /// [`WorkspaceError::Pattern`] or [`WorkspaceError::Orientation`] naming what does not
    /// fit.
    pub fn validate_for(&self, pattern: MotionPattern) -> Result<()> {
        let angles = self.orientations.angles().iter();
        let unfit = match pattern {
            MotionPattern::Spatial => None,
            MotionPattern::Planar => {
                if self.positions.z.count != 1 {
                    return Err(WorkspaceError::Pattern {
                        pattern,
                        reason: "they move in the xy plane, so the grid takes one z point \
                                 (nz = 1; z is ignored)",
                    });
                }
                angles
                    .clone()
                    .find(|a| a.x != 0.0 || a.y != 0.0)
                    .map(|a| (a, "has alpha or beta != 0: planar robots only rotate about z"))
            }
            MotionPattern::Translational => angles
                .clone()
                .find(|a| a.norm() != 0.0)
                .map(|a| (a, "is not zero: translational robots keep R = I")),
        };
        match unfit {
            Some((a, reason)) => {
                Err(WorkspaceError::Orientation { pattern, angles: [a.x, a.y, a.z], reason })
            }
            None => Ok(()),
        }
    }

    /// The position and orientation of pose `k`.
    pub fn pose_parts(&self, k: usize) -> (Vector3<f64>, Vector3<f64>) {
        let n_o = self.orientations.len();
        (self.positions.position(k / n_o), self.orientations.angles()[k % n_o])
    }
}

/// The pose vector of the motion pattern for a position and Euler angles:
/// `[x, y, z, alpha, beta, gamma]`, `[x, y, z]` or `[x, y, gamma]` (planar).
///
/// # Errors
/// [`WorkspaceError::Dimension`] when `N` is not the pattern's number of degrees of
/// freedom.
pub fn pose_vector<const N: usize>(
    pattern: MotionPattern,
    position: &Vector3<f64>,
    angles: &Vector3<f64>,
) -> Result<SVector<f64, N>> {
    if pattern.dof() != N {
        return Err(WorkspaceError::Dimension { field: "pose", expected: pattern.dof(), got: N });
    }
    let mut x = SVector::<f64, N>::zeros();
    match pattern {
        MotionPattern::Spatial => {
            x.fixed_rows_mut::<3>(0).copy_from(position);
            x.fixed_rows_mut::<3>(3).copy_from(angles);
        }
        MotionPattern::Translational => x.fixed_rows_mut::<3>(0).copy_from(position),
        MotionPattern::Planar => {
            x[0] = position.x;
            x[1] = position.y;
            x[2] = angles.z;
        }
    }
    Ok(x)
}
