//! Differential kinematics: cable velocities, the Jacobian in Euler-rate coordinates, the
//! rate of the wrench matrix and cable accelerations (for feedforward).
//!
//! With the twist `t = [v; omega]` ([velocity kinematics](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md#velocity-kinematics)):
//!
//! ```text
//! ldot  = -W^T t
//! J     = dl/dx = -W^T T(psi)                 (x the pose vector, xdot = T^-1 t)
//! lddot = -(Wdot^T t + W^T tdot)
//! ```
//!
//! `Wdot` follows from the unit-vector rates
//! `udot = (I - u u^T) (Cdot - Bdot) / l_f`, with `Bdot = v + omega x R b` the velocity of
//! the platform point and `Cdot` that of the exit point: zero for the point model, the
//! swivel `gammadot e_z x (C - a)` for the pulley model (the motion of C along the pulley
//! is along u and drops out).

use cdpr_model::{CableAllocator, CablePoints, CableVector, GenericRobot, WrenchMatrix};
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, Dyn, OMatrix, SVector, U1, Vector3};

use crate::error::{Result, check_finite};
use crate::ik::{GenericCableGeometry, KinematicModel, cable_geometry};
use crate::linalg::product_to;

/// Lengths, velocities and accelerations of the cables at one state, for cables counted
/// by the nalgebra dimension `M` ([`CableKinematics<M>`] for a fixed m,
/// [`DynCableKinematics`] for one known at run time).
#[derive(Debug, Clone, PartialEq)]
pub struct GenericCableKinematics<M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    /// Cable lengths `l` (m).
    pub lengths: CableVector<M>,
    /// Cable velocities `ldot` (m/s).
    pub velocities: CableVector<M>,
    /// Cable accelerations `lddot` (m/s^2).
    pub accelerations: CableVector<M>,
}

/// [`GenericCableKinematics`] of m cables fixed at compile time (arrays, `Copy`).
pub type CableKinematics<const M: usize> = GenericCableKinematics<Const<M>>;
/// [`GenericCableKinematics`] of a cable count known at run time.
pub type DynCableKinematics = GenericCableKinematics<Dyn>;

impl<const M: usize> Copy for CableKinematics<M> {}

/// `ldot = -W^T t`.
pub fn cable_velocities<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
    twist: &SVector<f64, N>,
) -> Result<CableVector<M>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    check_finite("twist", twist.iter())?;
    let w = cable_geometry(robot, model, x)?.wrench_matrix(robot);
    Ok(-(w.transpose() * twist))
}

/// The Jacobian `J = dl/dx = -W^T T(psi)` (m x n) in pose-vector (Euler-rate) coordinates.
pub fn length_jacobian<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
) -> Result<OMatrix<f64, M, Const<N>>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let geometry = cable_geometry(robot, model, x)?;
    Ok(jacobian_from(robot, &geometry, x))
}

/// `-W^T T` from an already computed geometry.
pub(crate) fn jacobian_from<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    geometry: &GenericCableGeometry<M>,
    x: &SVector<f64, N>,
) -> OMatrix<f64, M, Const<N>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let w = geometry.wrench_matrix(robot);
    let mut j = OMatrix::<f64, M, Const<N>>::zeros_generic(robot.cable_dim(), Const::<N>);
    product_to(&w.transpose(), &robot.twist_from_pose_rate_matrix(x), &mut j);
    -j
}

/// Unit-vector rates `udot_i` for the spatial twist `(v, omega)`.
fn unit_rates<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    geometry: &GenericCableGeometry<M>,
    v: &Vector3<f64>,
    omega: &Vector3<f64>,
) -> CablePoints<M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let anchors = robot.anchors();
    let cables = &robot.model().cables;
    CablePoints::from_fn_generic(robot.cable_dim(), U1, |i, _| {
        let u = geometry.units[i];
        let b_dot = v + omega.cross(&geometry.rotated_attachments[i]);
        let c_dot = match (model, cables[i].pulley.as_ref()) {
            (KinematicModel::Pulley, Some(pulley)) => {
                let axis = pulley.frame.column(2).into_owned();
                let local = pulley.frame.transpose() * (geometry.platform_points[i] - anchors[i]);
                let local_rate = pulley.frame.transpose() * b_dot;
                let rho2 = local.x * local.x + local.y * local.y;
                if rho2 > 0.0 {
                    let swivel_rate = (local.x * local_rate.y - local.y * local_rate.x) / rho2;
                    swivel_rate * axis.cross(&(geometry.exit_points[i] - anchors[i]))
                } else {
                    Vector3::zeros()
                }
            }
            _ => Vector3::zeros(),
        };
        let d = c_dot - b_dot;
        (d - u * u.dot(&d)) / geometry.free_lengths[i]
    })
}

/// The time derivative of the wrench matrix along the twist, `Wdot` (n x m).
pub fn wrench_matrix_rate<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
    twist: &SVector<f64, N>,
) -> Result<WrenchMatrix<N, M>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    check_finite("twist", twist.iter())?;
    let geometry = cable_geometry(robot, model, x)?;
    Ok(wrench_rate_from(robot, model, &geometry, twist))
}

fn wrench_rate_from<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    geometry: &GenericCableGeometry<M>,
    twist: &SVector<f64, N>,
) -> WrenchMatrix<N, M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let t6 = robot.embed(twist);
    let v = Vector3::new(t6[0], t6[1], t6[2]);
    let omega = Vector3::new(t6[3], t6[4], t6[5]);
    let u_dot = unit_rates(robot, model, geometry, &v, &omega);
    let m = robot.cable_dim();
    let mut w_dot = WrenchMatrix::<N, M>::zeros_generic(Const::<N>, m);
    for i in 0..m.value() {
        let rb = geometry.rotated_attachments[i];
        let u = geometry.units[i];
        // d/dt [u; rb x u] with d(rb)/dt = omega x rb.
        let moment_rate = omega.cross(&rb).cross(&u) + rb.cross(&u_dot[i]);
        let spatial = SVector::<f64, 6>::new(
            u_dot[i].x,
            u_dot[i].y,
            u_dot[i].z,
            moment_rate.x,
            moment_rate.y,
            moment_rate.z,
        );
        w_dot.set_column(i, &robot.project(&spatial));
    }
    w_dot
}

/// Cable accelerations `lddot = -(Wdot^T t + W^T tdot)` for twist `t` and twist rate `tdot`.
pub fn cable_accelerations<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
    twist: &SVector<f64, N>,
    twist_rate: &SVector<f64, N>,
) -> Result<CableVector<M>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    Ok(cable_kinematics(robot, model, x, twist, twist_rate)?.accelerations)
}

/// Lengths, velocities and accelerations in one geometry evaluation.
pub fn cable_kinematics<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
    twist: &SVector<f64, N>,
    twist_rate: &SVector<f64, N>,
) -> Result<GenericCableKinematics<M>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    check_finite("twist", twist.iter())?;
    check_finite("twist_rate", twist_rate.iter())?;
    let geometry = cable_geometry(robot, model, x)?;
    let w = geometry.wrench_matrix(robot);
    let w_dot = wrench_rate_from(robot, model, &geometry, twist);
    Ok(GenericCableKinematics {
        lengths: geometry.lengths,
        velocities: -(w.transpose() * twist),
        accelerations: -(w_dot.transpose() * twist + w.transpose() * twist_rate),
    })
}
