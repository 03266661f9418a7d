//! Poses, rotations and twists ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md#pose)).
//!
//! A pose vector is `x = [p; psi]` with `psi = (alpha, beta, gamma)` and
//! `R = Rx(alpha) Ry(beta) Rz(gamma)` for spatial robots, `x = [px, py, theta]` with
//! `R = Rz(theta)` for planar robots and `x = p` for translational robots. The twist is
//! `t = [pdot; omega]` with `omega` the angular velocity in the base frame, and
//! `omega = S(psi) psidot`.

use nalgebra::{ComplexField, Matrix3, RealField, Rotation3, Vector3};

use crate::error::{ErrorKind, ModelError, Result};

/// Rotation about x.
pub fn rot_x(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y.
pub fn rot_y(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z.
pub fn rot_z(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `R = Rx(alpha) Ry(beta) Rz(gamma)`, written out so that it costs one `sin_cos` per angle.
pub fn rotation_from_euler_xyz(psi: &Vector3<f64>) -> Matrix3<f64> {
    let (sa, ca) = psi.x.sin_cos();
    let (sb, cb) = psi.y.sin_cos();
    let (sc, cc) = psi.z.sin_cos();
    Matrix3::new(
        cb * cc,
        -cb * sc,
        sb,
        ca * sc + sa * sb * cc,
        ca * cc - sa * sb * sc,
        -sa * cb,
        sa * sc - ca * sb * cc,
        sa * cc + ca * sb * sc,
        ca * cb,
    )
}

/// The Euler XYZ angles of a rotation matrix, with `beta` in `[-pi/2, pi/2]`.
///
/// At the singularity `|beta| = pi/2` only `alpha + gamma` (or `alpha - gamma`) is defined;
/// the returned angles put all of it in `alpha` and set `gamma = 0`.
pub fn euler_xyz_from_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let sb = r[(0, 2)].clamp(-1.0, 1.0);
    let beta = sb.asin();
    let cb = (r[(1, 2)] * r[(1, 2)] + r[(2, 2)] * r[(2, 2)]).sqrt();
    if cb > 1e-12 {
        let alpha = (-r[(1, 2)]).atan2(r[(2, 2)]);
        let gamma = (-r[(0, 1)]).atan2(r[(0, 0)]);
        Vector3::new(alpha, beta, gamma)
    } else {
        Vector3::new(r[(2, 1)].atan2(r[(1, 1)]), beta, 0.0)
    }
}

/// `S(psi)` with `omega = S(psi) psidot` for Euler XYZ angles.
pub fn euler_rate_matrix(psi: &Vector3<f64>) -> Matrix3<f64> {
    let (sa, ca) = psi.x.sin_cos();
    let (sb, cb) = psi.y.sin_cos();
    Matrix3::new(1.0, 0.0, sb, 0.0, ca, -sa * cb, 0.0, sa, ca * cb)
}

/// The time derivative of `S(psi)` along `psidot`, needed for `omega_dot`.
pub fn euler_rate_matrix_derivative(psi: &Vector3<f64>, psi_dot: &Vector3<f64>) -> Matrix3<f64> {
    let (sa, ca) = psi.x.sin_cos();
    let (sb, cb) = psi.y.sin_cos();
    let (ad, bd) = (psi_dot.x, psi_dot.y);
    Matrix3::new(
        0.0,
        0.0,
        cb * bd,
        0.0,
        -sa * ad,
        -ca * cb * ad + sa * sb * bd,
        0.0,
        ca * ad,
        -sa * cb * ad - ca * sb * bd,
    )
}

/// `psidot = S(psi)^-1 omega`, in closed form (`det S = cos beta`).
///
/// Returns `None` at the Euler singularity `cos beta = 0`.
pub fn euler_rates_from_angular_velocity(
    psi: &Vector3<f64>,
    omega: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let (sa, ca) = psi.x.sin_cos();
    let (sb, cb) = psi.y.sin_cos();
    if cb.abs() < 1e-12 {
        return None;
    }
    let gamma_dot = (-sa * omega.y + ca * omega.z) / cb;
    let beta_dot = ca * omega.y + sa * omega.z;
    let alpha_dot = omega.x - sb * gamma_dot;
    Some(Vector3::new(alpha_dot, beta_dot, gamma_dot))
}

/// The skew-symmetric matrix `v^` with `v^ w = v x w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The rotation vector (axis times angle) of `R`, for orientation errors.
///
/// Uses nalgebra's robust logarithm, valid over the whole rotation group.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    Rotation3::from_matrix_unchecked(*r).scaled_axis()
}

/// How far `r` is from a rotation: the larger of the largest entry of `|R^T R - I|` and
/// `|det R - 1|` (0 for an exact rotation, about 1e-16 for a computed one).
pub fn rotation_error(r: &Matrix3<f64>) -> f64 {
    let orth = (r.transpose() * r - Matrix3::identity()).abs().max();
    orth.max((r.determinant() - 1.0).abs())
}

/// The rotation nearest to `r` in the Frobenius norm: `U V^T` of the singular value
/// decomposition `r = U S V^T`, with the column of `U` of the smallest singular value
/// negated when `det(U V^T) = -1` (so that a reflection is never returned).
///
/// For an `r` within `e` of a rotation ([`rotation_error`]), the result is within about
/// `e` of `r`, entry by entry.
pub fn nearest_rotation(r: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = r.svd(true, true);
    let (Some(mut u), Some(v_t)) = (svd.u, svd.v_t) else {
        // Not reached: both factors were asked for.
        return *r;
    };
    if (u * v_t).determinant() < 0.0 {
        // nalgebra sorts the singular values in decreasing order: the last is the smallest.
        let smallest = (0..3)
            .min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))
            .unwrap_or(2);
        u.column_mut(smallest).neg_mut();
    }
    u * v_t
}

/// The largest [`rotation_error`] that a rotation read from a file may have to be
/// accepted: files often write their matrices to 6 or 7 digits, which leaves errors of
/// about 1e-6. Such a matrix is replaced by its [`nearest_rotation`], and the model
/// records it ([`ImportNote`](crate::ImportNote)).
pub const ROTATION_REPAIR_TOLERANCE: f64 = 1e-5;

/// The largest [`rotation_error`] that [`RobotModel::validate`](crate::RobotModel::validate)
/// accepts: a few thousand roundings of a computed rotation.
pub const ROTATION_TOLERANCE: f64 = 1e-9;

/// Checks that `r` is a rotation matrix to [`ROTATION_TOLERANCE`]; `field` names it in the
/// error, which gives the measured error.
pub(crate) fn check_rotation(r: &Matrix3<f64>, field: &str) -> Result<()> {
    if r.iter().any(|v| !v.is_finite()) {
        return Err(ModelError::new(ErrorKind::NonFinite).with_field(field));
    }
    let error = rotation_error(r);
    if error > ROTATION_TOLERANCE {
        return Err(ModelError::new(ErrorKind::InvalidRotation)
            .with_field(field)
            .with_value(error)
            .with_detail(alloc::format!(
                "expected an orthonormal matrix with determinant 1: max(|R^T R - I|, \
                 |det R - 1|) = {error:e}, more than {ROTATION_TOLERANCE:e}"
            )));
    }
    Ok(())
}

/// Makes `r`, read from a file, a rotation: within [`ROTATION_TOLERANCE`] it is left as it
/// is (`Ok(None)`); within [`ROTATION_REPAIR_TOLERANCE`] it is replaced by its
/// [`nearest_rotation`] and its error is returned; beyond, the error names `field` and
/// gives the measured error.
pub(crate) fn repair_rotation(r: &mut Matrix3<f64>, field: &str) -> Result<Option<f64>> {
    if r.iter().any(|v| !v.is_finite()) {
        return Err(ModelError::new(ErrorKind::NonFinite).with_field(field));
    }
    let error = rotation_error(r);
    if error <= ROTATION_TOLERANCE {
        return Ok(None);
    }
    if error > ROTATION_REPAIR_TOLERANCE {
        return Err(ModelError::new(ErrorKind::InvalidRotation)
            .with_field(field)
            .with_value(error)
            .with_detail(alloc::format!(
                "not a rotation: max(|R^T R - I|, |det R - 1|) = {error:e}, more than the \
                 {ROTATION_REPAIR_TOLERANCE:e} of a matrix rounded to 6 digits"
            )));
    }
    *r = nearest_rotation(r);
    Ok(Some(error))
}

/// Wraps an angle to `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = f64::two_pi();
    let mut w = a % two_pi;
    if w > f64::pi() {
        w -= two_pi;
    } else if w <= -f64::pi() {
        w += two_pi;
    }
    w
}
