//! Inverse kinematics: cable lengths, unit vectors and the wrench matrix, for the
//! point-anchor model and the pulley model.
//!
//! # Point-anchor model
//!
//! The cable runs straight from the drawing point `a_i` to the platform point
//! `B_i = p + R b_i`: `l_i = |a_i - B_i|`, `u_i = (a_i - B_i) / l_i`
//! ([cable vectors](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md#cable-vectors)).
//!
//! # Pulley model
//!
//! Each drawing point has a pulley frame `R_Ai` (from the model's
//! [`Pulley`](cdpr_model::Pulley)) and a radius `r_p`; the pulley swivels about the frame's
//! local z axis, and the cable arrives at `a_i` along that axis and wraps over the pulley
//! towards the platform. With `b = R_Ai^T (p + R b_i - a_i)`:
//!
//! ```text
//! gamma = atan2(b_y, b_x)                     swivel angle
//! rho   = sqrt(b_x^2 + b_y^2)
//! BM    = sqrt((rho - r_p)^2 + b_z^2)         platform point to pulley centre
//! l_f   = sqrt(BM^2 - r_p^2)                  free length
//! beta  = acos(l_f / BM) + acos(b_z / BM)     wrap angle
//! l     = beta r_p + l_f
//! C     = a_i + R_Ai Rz(gamma) ((r_p, 0, 0) + Ry(beta) (-r_p, 0, 0))   exit point
//! ```
//!
//! The unit vector points from the platform point to the exit point,
//! `u_i = (C_i - B_i) / l_f`, and the wrench matrix is built from these unit vectors with
//! [`GenericRobot::wrench_matrix_from`]. Poses with `BM < 2 r_p`, or with the platform
//! point on
//! the swivel axis (`rho` about 0, where gamma is undefined), are rejected with an error
//! naming the cable. A pulley of radius 0 reproduces the point-anchor model exactly.
//! The pulley model needs a pulley on every cable ([`KinematicsError::MissingPulley`]).
//!
//! Because the free segment leaves the pulley tangentially, the length rate is
//! `ldot_i = -u_i . (v + omega x R b_i)` for both models, so `ldot = -W^T t` holds with
//! either model's W (see [`crate::diff`]).

use cdpr_model::pose::{rot_y, rot_z};
use cdpr_model::{CableAllocator, CablePoints, CableVector, GenericRobot, WrenchMatrix};
use nalgebra::allocator::Allocator;
#[cfg(not(feature = "std"))]
use nalgebra::{ComplexField, RealField};
use nalgebra::{Const, DefaultAllocator, Dim, Dyn, SVector, U1, Vector3};

use crate::error::{KinematicsError, Result, check_finite};

/// Which cable geometry to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum KinematicModel {
    /// Straight cables from fixed drawing points ([cable vectors](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md#cable-vectors)).
    #[default]
    Point,
    /// Swivelling pulleys of finite radius at the drawing points (see the module docs).
    Pulley,
}

impl KinematicModel {
    /// `"point"` or `"pulley"`, as on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            KinematicModel::Point => "point",
            KinematicModel::Pulley => "pulley",
        }
    }

    /// Parses `"point"` or `"pulley"` (case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        if name.eq_ignore_ascii_case("point") {
            Some(KinematicModel::Point)
        } else if name.eq_ignore_ascii_case("pulley") {
            Some(KinematicModel::Pulley)
        } else {
            None
        }
    }
}

impl core::fmt::Display for KinematicModel {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The cable geometry at one pose (base frame, SI units), for cables counted by the
/// nalgebra dimension `M`: [`CableGeometry<M>`] for a fixed m, [`DynCableGeometry`] for
/// an m known at run time.
#[derive(Debug, Clone, PartialEq)]
pub struct GenericCableGeometry<M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    /// Cable lengths `l_i` (m), measured from the drawing point `a_i`; with pulleys they
    /// include the wrapped arc `beta r_p`.
    pub lengths: CableVector<M>,
    /// Unit vectors `u_i` from the platform point towards the exit point.
    pub units: CablePoints<M>,
    /// Where each cable leaves the base: `a_i` (point model) or the pulley exit point `C_i`.
    pub exit_points: CablePoints<M>,
    /// Platform points `B_i = p + R b_i`.
    pub platform_points: CablePoints<M>,
    /// Base-frame attachment offsets `R b_i`.
    pub rotated_attachments: CablePoints<M>,
    /// Straight (free) lengths `|C_i - B_i|` (equal to `lengths` for the point model).
    pub free_lengths: CableVector<M>,
    /// Swivel angles `gamma_i` (rad; 0 for the point model).
    pub swivel_angles: CableVector<M>,
    /// Wrap angles `beta_i` (rad; 0 for the point model).
    pub wrap_angles: CableVector<M>,
}

/// [`GenericCableGeometry`] of m cables fixed at compile time (arrays, `Copy`).
pub type CableGeometry<const M: usize> = GenericCableGeometry<Const<M>>;
/// [`GenericCableGeometry`] of a cable count known at run time.
pub type DynCableGeometry = GenericCableGeometry<Dyn>;

impl<const M: usize> Copy for CableGeometry<M> {}

impl<M: Dim> GenericCableGeometry<M>
where
    DefaultAllocator: Allocator<M>,
{
    /// The wrench matrix `W` (n x m) of this geometry, through
    /// [`GenericRobot::wrench_matrix_from`].
    pub fn wrench_matrix<const N: usize>(&self, robot: &GenericRobot<N, M>) -> WrenchMatrix<N, M>
    where
        DefaultAllocator: CableAllocator<N, M>,
    {
        robot.wrench_matrix_from(&self.rotated_attachments, &self.units)
    }
}

/// One pulley cable, in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PulleyCable {
    pub(crate) length: f64,
    pub(crate) free_length: f64,
    pub(crate) exit_point: Vector3<f64>,
    pub(crate) swivel: f64,
    pub(crate) wrap: f64,
}

/// Relative size of `rho` under which the platform point counts as on the swivel axis.
const AXIS_TOLERANCE: f64 = 1e-9;

/// The pulley formulas of the module docs for one cable.
pub(crate) fn pulley_cable(
    cable: usize,
    anchor: &Vector3<f64>,
    pulley: &cdpr_model::Pulley,
    platform_point: &Vector3<f64>,
) -> Result<PulleyCable> {
    let r_p = pulley.radius;
    let b = pulley.frame.transpose() * (platform_point - anchor);
    let rho = b.x.hypot(b.y);
    if r_p > 0.0 && rho <= AXIS_TOLERANCE * (1.0 + b.norm()) {
        return Err(KinematicsError::OnSwivelAxis { cable, rho });
    }
    let swivel = b.y.atan2(b.x);
    let bm = (rho - r_p).hypot(b.z);
    if bm == 0.0 {
        return Err(KinematicsError::ZeroLength { cable, value: 0.0 });
    }
    if bm < 2.0 * r_p {
        return Err(KinematicsError::TooCloseToPulley { cable, bm, radius: r_p });
    }
    let free_length = (bm * bm - r_p * r_p).sqrt();
    // Rounding can push the ratios a hair outside [-1, 1].
    let wrap = (free_length / bm).clamp(-1.0, 1.0).acos() + (b.z / bm).clamp(-1.0, 1.0).acos();
    let length = wrap * r_p + free_length;
    let local = Vector3::new(r_p, 0.0, 0.0) + rot_y(wrap) * Vector3::new(-r_p, 0.0, 0.0);
    let exit_point = anchor + pulley.frame * (rot_z(swivel) * local);
    Ok(PulleyCable { length, free_length, exit_point, swivel, wrap })
}

/// The cable geometry of `robot` at pose `x` with the given model.
///
/// Fails on a non-finite pose, a zero-length point cable, a length that overflows
/// ([`KinematicsError::LengthOverflow`]), a missing pulley, or an invalid pulley pose (see
/// the module docs); the error names the cable.
pub fn cable_geometry<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
) -> Result<GenericCableGeometry<M>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    check_finite("pose", x.iter())?;
    let frame = robot.frame(x);
    let rotated_attachments = robot.rotated_attachments(&frame);
    let platform_points = rotated_attachments.map(|rb| frame.position + rb);
    let anchors = robot.anchors();
    let m = robot.cable_dim();
    let mut geometry = GenericCableGeometry {
        lengths: CableVector::zeros_generic(m, U1),
        units: CablePoints::from_element_generic(m, U1, Vector3::zeros()),
        exit_points: anchors.clone(),
        platform_points,
        rotated_attachments,
        free_lengths: CableVector::zeros_generic(m, U1),
        swivel_angles: CableVector::zeros_generic(m, U1),
        wrap_angles: CableVector::zeros_generic(m, U1),
    };
    let cables = &robot.model().cables;
    for i in 0..m.value() {
        let platform_point = geometry.platform_points[i];
        let (length, free_length) = match model {
            KinematicModel::Point => {
                let l = (anchors[i] - platform_point).norm();
                (l, l)
            }
            KinematicModel::Pulley => {
                let pulley =
                    cables[i].pulley.as_ref().ok_or(KinematicsError::MissingPulley { cable: i })?;
                let c = pulley_cable(i, &anchors[i], pulley, &platform_point)?;
                geometry.exit_points[i] = c.exit_point;
                geometry.swivel_angles[i] = c.swivel;
                geometry.wrap_angles[i] = c.wrap;
                (c.length, c.free_length)
            }
        };
        let chord = geometry.exit_points[i] - platform_point;
        // A finite pose far enough away overflows the squares in the norm: the length
        // would be inf and the unit vector 0 (an all-zero W), not an answer.
        if !(length.is_finite() && free_length.is_finite()) {
            return Err(KinematicsError::LengthOverflow { cable: i });
        }
        if free_length <= f64::EPSILON * (1.0 + anchors[i].norm()) {
            return Err(KinematicsError::ZeroLength { cable: i, value: free_length });
        }
        geometry.units[i] = chord / chord.norm();
        geometry.lengths[i] = length;
        geometry.free_lengths[i] = free_length;
    }
    Ok(geometry)
}

/// Cable lengths `l(x)` (m).
pub fn cable_lengths<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
) -> Result<CableVector<M>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    Ok(cable_geometry(robot, model, x)?.lengths)
}

/// The wrench matrix `W(x)` (n x m) of the model: column i is `[u_i; (R b_i) x u_i]`
/// projected on the motion pattern, so that `f = W tau`.
pub fn wrench_matrix<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
) -> Result<WrenchMatrix<N, M>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    Ok(cable_geometry(robot, model, x)?.wrench_matrix(robot))
}
