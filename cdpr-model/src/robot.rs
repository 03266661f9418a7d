//! The robot on the per-tick path: geometry and dynamics.
//!
//! [`GenericRobot<N, M>`](GenericRobot) has n = `N` degrees of freedom fixed at compile
//! time and its cables counted by the nalgebra dimension `M`: [`Robot<N, M>`](Robot)
//! (`M = Const<m>`) keeps every per-cable quantity in arrays and allocates nothing;
//! [`DynRobot<N>`](DynRobot) (`M = Dyn`) takes its cable count from the model file, for
//! tools that load robots of any size. Both run the same code. The spatial formulas are
//! computed once and projected on the pattern's rows ([`MotionPattern::spatial_indices`]),
//! so planar and translational robots reuse them.

use nalgebra::allocator::Allocator;
use nalgebra::{
    Const, DefaultAllocator, Dim, Dyn, Matrix3, OMatrix, OVector, SMatrix, SVector, U1, Vector3,
};

use crate::error::{ErrorKind, ModelError, Result, SingularityError};
use crate::model::RobotModel;
use crate::pattern::MotionPattern;
use crate::pose::{euler_rate_matrix, rot_z, rotation_from_euler_xyz, skew};

/// One number per cable (lengths, tensions, velocities): an array for `Const<m>`, a
/// heap vector for `Dyn`.
pub type CableVector<M> = OVector<f64, M>;

/// One 3-vector per cable (drawing points, attachments, unit vectors), indexed like an
/// array: `points[i]` is cable i's `Vector3`.
pub type CablePoints<M> = OVector<Vector3<f64>, M>;

/// The wrench matrix `W`, n x m.
pub type WrenchMatrix<const N: usize, M> = OMatrix<f64, Const<N>, M>;

/// The storage every computation on a robot with n = `N` degrees of freedom and cable
/// dimension `M` needs: per-cable vectors (m), `W` (n x m), `W^T` and the length Jacobian
/// (m x n), and m x m matrices such as `W^T W`.
///
/// Generic code states the one bound `where DefaultAllocator: CableAllocator<N, M>`: the
/// four nalgebra allocator bounds are supertraits, which the compiler carries to every
/// use site (plain where-clauses would have to be repeated on every function). It holds
/// for every `Const<m>` and for `Dyn` through the blanket impl.
pub trait CableAllocator<const N: usize, M: Dim>:
    Allocator<M> + Allocator<Const<N>, M> + Allocator<M, Const<N>> + Allocator<M, M>
{
}

impl<const N: usize, M: Dim, A> CableAllocator<N, M> for A where
    A: Allocator<M> + Allocator<Const<N>, M> + Allocator<M, Const<N>> + Allocator<M, M>
{
}

/// Position and rotation of the platform frame in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformFrame {
    /// Position of the reference point (m).
    pub position: Vector3<f64>,
    /// Rotation from the platform frame to the base frame.
    pub rotation: Matrix3<f64>,
}

/// The terms of `M tdot + C t = g + W tau + w_ext` at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsTerms<const N: usize> {
    /// Mass matrix `M(x)` (symmetric positive definite).
    pub mass: SMatrix<f64, N, N>,
    /// Coriolis and centrifugal wrench `C(x, t) t`.
    pub coriolis: SVector<f64, N>,
    /// Gravity wrench `g(x)`.
    pub gravity: SVector<f64, N>,
}

/// A robot with n = `N` degrees of freedom and cables counted by the nalgebra dimension
/// `M`; use it through [`Robot<N, M>`](Robot) (m fixed at compile time) or
/// [`DynRobot<N>`](DynRobot) (m read from the model).
///
/// Build it from a [`RobotModel`] with [`GenericRobot::new`], which validates the model
/// and checks its sizes. Pose vectors `x` and twists `t` are `SVector<f64, N>` in the
/// layout of the motion pattern (see [`crate::pose`]); per-cable quantities are
/// [`CableVector<M>`] and [`CablePoints<M>`].
#[derive(Debug, Clone)]
pub struct GenericRobot<const N: usize, M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    model: RobotModel,
    anchors: CablePoints<M>,
    attachments: CablePoints<M>,
    tension_min: CableVector<M>,
    tension_max: CableVector<M>,
}

/// A robot with n degrees of freedom and m cables known at compile time: every
/// per-cable quantity is an array, and the per-tick math allocates nothing.
pub type Robot<const N: usize, const M: usize> = GenericRobot<N, Const<M>>;

/// A robot with n degrees of freedom whose cable count is read from the model at run
/// time (any m >= n), for file-driven tools; per-cable quantities live on the heap.
pub type DynRobot<const N: usize> = GenericRobot<N, Dyn>;

/// A spatial 6-DOF robot with m cables.
pub type SpatialRobot<const M: usize> = Robot<6, M>;
/// A 3-DOF robot (planar or translational) with m cables.
pub type Robot3<const M: usize> = Robot<3, M>;

impl<const N: usize, M: Dim> GenericRobot<N, M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    /// Validates `model` and fixes its sizes. Fails with
    /// [`ErrorKind::DimensionMismatch`] when the model does not have n = N, or, for a
    /// fixed cable dimension, m = M.
    pub fn new(model: RobotModel) -> Result<Self> {
        model.validate()?;
        if model.dof() != N {
            return Err(ModelError::new(ErrorKind::DimensionMismatch)
                .with_field("motion_pattern")
                .with_value(model.dof() as f64)
                .with_detail(alloc::format!("the robot type has N = {N} degrees of freedom")));
        }
        if let Some(m) = M::try_to_usize()
            && model.cable_count() != m
        {
            return Err(ModelError::new(ErrorKind::DimensionMismatch)
                .with_field("cables")
                .with_value(model.cable_count() as f64)
                .with_detail(alloc::format!("the robot type has M = {m} cables")));
        }
        let m = M::from_usize(model.cable_count());
        let cables = &model.cables;
        let anchors = CablePoints::from_fn_generic(m, U1, |i, _| cables[i].anchor);
        let attachments = CablePoints::from_fn_generic(m, U1, |i, _| cables[i].attachment);
        let tension_min = CableVector::from_fn_generic(m, U1, |i, _| cables[i].tension_min);
        let tension_max = CableVector::from_fn_generic(m, U1, |i, _| cables[i].tension_max);
        Ok(GenericRobot { model, anchors, attachments, tension_min, tension_max })
    }

    /// The number of cables m.
    pub fn cable_count(&self) -> usize {
        self.tension_min.len()
    }

    /// The cable dimension as a value of `M`, for building per-cable nalgebra values
    /// (`CableVector::zeros_generic(robot.cable_dim(), U1)`).
    pub fn cable_dim(&self) -> M {
        self.tension_min.shape_generic().0
    }

    /// The definition this robot was built from.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The motion pattern.
    pub fn motion_pattern(&self) -> MotionPattern {
        self.model.motion_pattern
    }

    /// Drawing points `a_i` (base frame).
    pub fn anchors(&self) -> &CablePoints<M> {
        &self.anchors
    }

    /// Attachment points `b_i` (platform frame).
    pub fn attachments(&self) -> &CablePoints<M> {
        &self.attachments
    }

    /// Per-cable minimum tensions.
    pub fn tension_min(&self) -> &CableVector<M> {
        &self.tension_min
    }

    /// Per-cable maximum tensions.
    pub fn tension_max(&self) -> &CableVector<M> {
        &self.tension_max
    }

    /// Replaces the tension limits (all cables), keeping the model consistent. Fails
    /// with [`ErrorKind::DimensionMismatch`] when a vector does not have m entries.
    pub fn set_tension_limits(
        &mut self,
        tension_min: &CableVector<M>,
        tension_max: &CableVector<M>,
    ) -> Result<()> {
        let m = self.cable_count();
        for (v, field) in [(tension_min, "tension_min"), (tension_max, "tension_max")] {
            if v.len() != m {
                return Err(ModelError::new(ErrorKind::DimensionMismatch)
                    .with_field(field)
                    .with_value(v.len() as f64)
                    .with_detail(alloc::format!("the robot has {m} cables")));
            }
        }
        let mut model = self.model.clone();
        for i in 0..m {
            model.cables[i].tension_min = tension_min[i];
            model.cables[i].tension_max = tension_max[i];
        }
        *self = Self::new(model)?;
        Ok(())
    }

    /// Position and rotation of the platform for the pose vector `x`.
    pub fn frame(&self, x: &SVector<f64, N>) -> PlatformFrame {
        match self.model.motion_pattern {
            MotionPattern::Spatial => PlatformFrame {
                position: Vector3::new(x[0], x[1], x[2]),
                rotation: rotation_from_euler_xyz(&Vector3::new(x[3], x[4], x[5])),
            },
            MotionPattern::Translational => PlatformFrame {
                position: Vector3::new(x[0], x[1], x[2]),
                rotation: Matrix3::identity(),
            },
            MotionPattern::Planar => {
                PlatformFrame { position: Vector3::new(x[0], x[1], 0.0), rotation: rot_z(x[2]) }
            }
        }
    }

    /// The base-frame attachment offsets `R b_i`.
    pub fn rotated_attachments(&self, frame: &PlatformFrame) -> CablePoints<M> {
        self.attachments.map(|b| frame.rotation * b)
    }

    /// Cable vectors `l_i = a_i - p - R b_i` (point-anchor model), from the platform
    /// towards the base.
    pub fn cable_vectors(&self, x: &SVector<f64, N>) -> CablePoints<M> {
        let f = self.frame(x);
        CablePoints::from_fn_generic(self.cable_dim(), U1, |i, _| self.cable_vector(&f, i))
    }

    /// The cable vector `l_i = a_i - p - R b_i` of cable `i` with the platform at `frame`
    /// (for loops that keep their own buffers).
    pub fn cable_vector(&self, frame: &PlatformFrame, i: usize) -> Vector3<f64> {
        self.anchors[i] - frame.position - frame.rotation * self.attachments[i]
    }

    /// Cable lengths `|l_i|` (point-anchor model).
    pub fn lengths(&self, x: &SVector<f64, N>) -> CableVector<M> {
        self.cable_vectors(x).map(|v| v.norm())
    }

    /// Unit vectors `u_i = l_i / |l_i|`. A zero-length cable gives a zero vector.
    pub fn unit_vectors(&self, x: &SVector<f64, N>) -> CablePoints<M> {
        self.cable_vectors(x).map(|v| v.try_normalize(0.0).unwrap_or_else(Vector3::zeros))
    }

    /// The wrench matrix `W` (n x m) of the point-anchor model: column i is
    /// `[u_i; (R b_i) x u_i]` projected on the pattern, so that `f = W tau`.
    pub fn wrench_matrix(&self, x: &SVector<f64, N>) -> WrenchMatrix<N, M> {
        let mut w = WrenchMatrix::<N, M>::zeros_generic(Const::<N>, self.cable_dim());
        self.wrench_matrix_to(x, &mut w);
        w
    }

    /// [`GenericRobot::wrench_matrix`] written into `out`, which a [`DynRobot`] caller
    /// can keep from pose to pose instead of allocating a new matrix.
    ///
    /// # Panics
    /// When `out` does not have one column per cable.
    pub fn wrench_matrix_to(&self, x: &SVector<f64, N>, out: &mut WrenchMatrix<N, M>) {
        let m = self.cable_count();
        assert!(out.ncols() == m, "wrench_matrix_to: {} columns for {m} cables", out.ncols());
        let f = self.frame(x);
        for i in 0..m {
            let rb = f.rotation * self.attachments[i];
            let u = (self.anchors[i] - f.position - rb)
                .try_normalize(0.0)
                .unwrap_or_else(Vector3::zeros);
            self.set_wrench_column(out, i, &rb, &u);
        }
    }

    /// `W` from base-frame attachment offsets `R b_i` and unit vectors `u_i`. The pulley
    /// model of `cdpr-kinematics` reuses this with its own unit vectors.
    ///
    /// # Panics
    /// When either argument does not have one entry per cable (only possible with
    /// [`DynRobot`]).
    pub fn wrench_matrix_from(
        &self,
        rotated_attachments: &CablePoints<M>,
        units: &CablePoints<M>,
    ) -> WrenchMatrix<N, M> {
        let m = self.cable_dim();
        assert!(
            rotated_attachments.len() == m.value() && units.len() == m.value(),
            "wrench_matrix_from: {} offsets and {} unit vectors for {} cables",
            rotated_attachments.len(),
            units.len(),
            m.value()
        );
        let mut w = WrenchMatrix::<N, M>::zeros_generic(Const::<N>, m);
        for i in 0..m.value() {
            self.set_wrench_column(&mut w, i, &rotated_attachments[i], &units[i]);
        }
        w
    }

    /// Column i of `W`: `[u_i; (R b_i) x u_i]` projected on the pattern's rows (all n of
    /// them, so every entry of the column is written).
    fn set_wrench_column(
        &self,
        w: &mut WrenchMatrix<N, M>,
        i: usize,
        rotated_attachment: &Vector3<f64>,
        u: &Vector3<f64>,
    ) {
        let rows = self.model.motion_pattern.spatial_indices();
        let moment = rotated_attachment.cross(u);
        let spatial = [u.x, u.y, u.z, moment.x, moment.y, moment.z];
        for (r, &k) in rows.iter().enumerate() {
            w[(r, i)] = spatial[k];
        }
    }

    /// Projects a spatial 6-vector on the pattern's rows.
    pub fn project(&self, spatial: &SVector<f64, 6>) -> SVector<f64, N> {
        let rows = self.model.motion_pattern.spatial_indices();
        SVector::from_fn(|r, _| spatial[rows[r]])
    }

    /// Embeds a pattern vector in the spatial 6-vector (zeros elsewhere).
    pub fn embed(&self, v: &SVector<f64, N>) -> SVector<f64, 6> {
        let rows = self.model.motion_pattern.spatial_indices();
        let mut s = SVector::<f64, 6>::zeros();
        for (r, &k) in rows.iter().enumerate() {
            s[k] = v[r];
        }
        s
    }

    /// The spatial mass matrix, Coriolis wrench and gravity wrench ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/dynamics.md#mass-matrix-and-coriolis-wrench)).
    fn spatial_dynamics(&self, frame: &PlatformFrame, twist: &SVector<f64, 6>) -> DynamicsTerms<6> {
        let p = &self.model.platform;
        let m = p.mass;
        let c = frame.rotation * p.com;
        let c_hat = skew(&c);
        let inertia_g = frame.rotation * p.inertia * frame.rotation.transpose();
        let h = inertia_g + m * c_hat * c_hat.transpose();
        let mut mass = SMatrix::<f64, 6, 6>::zeros();
        mass.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * m));
        mass.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-m * c_hat));
        mass.fixed_view_mut::<3, 3>(3, 0).copy_from(&(m * c_hat));
        mass.fixed_view_mut::<3, 3>(3, 3).copy_from(&h);
        let omega = Vector3::new(twist[3], twist[4], twist[5]);
        let w_hat = skew(&omega);
        let lin = m * (w_hat * (w_hat * c));
        let ang = w_hat * (h * omega);
        let coriolis = SVector::<f64, 6>::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
        // The gravity force m g0 acts at the centre of mass: moment c x (m g0).
        let force = m * self.model.gravity;
        let moment = c.cross(&force);
        let gravity =
            SVector::<f64, 6>::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        DynamicsTerms { mass, coriolis, gravity }
    }

    /// `M(x)`, `C(x, t) t` and `g(x)` for the pose `x` and twist `t`.
    pub fn dynamics(&self, x: &SVector<f64, N>, t: &SVector<f64, N>) -> DynamicsTerms<N> {
        let frame = self.frame(x);
        let s = self.spatial_dynamics(&frame, &self.embed(t));
        let rows = self.model.motion_pattern.spatial_indices();
        DynamicsTerms {
            mass: SMatrix::from_fn(|r, c| s.mass[(rows[r], rows[c])]),
            coriolis: SVector::from_fn(|r, _| s.coriolis[rows[r]]),
            gravity: SVector::from_fn(|r, _| s.gravity[rows[r]]),
        }
    }

    /// The mass matrix `M(x)`.
    pub fn mass_matrix(&self, x: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.dynamics(x, &SVector::zeros()).mass
    }

    /// The gravity wrench `g(x)` (the external wrench of gravity on the platform).
    pub fn gravity_wrench(&self, x: &SVector<f64, N>) -> SVector<f64, N> {
        self.dynamics(x, &SVector::zeros()).gravity
    }

    /// Forward dynamics `tdot = M^-1 (W tau + g + w_ext - C t)`. Fails with
    /// [`SingularityError::MassMatrix`] when `M(x)` is not positive definite.
    pub fn forward_dynamics(
        &self,
        x: &SVector<f64, N>,
        t: &SVector<f64, N>,
        tau: &CableVector<M>,
        w_ext: &SVector<f64, N>,
    ) -> core::result::Result<SVector<f64, N>, SingularityError> {
        let d = self.dynamics(x, t);
        let rhs = self.wrench_matrix(x) * tau + d.gravity + w_ext - d.coriolis;
        solve_spd(d.mass, &rhs).ok_or(SingularityError::MassMatrix)
    }

    /// The matrix `T(psi)` with `t = T xdot` (identity for planar and translational robots).
    pub fn twist_from_pose_rate_matrix(&self, x: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let mut t = SMatrix::<f64, N, N>::identity();
        if self.model.motion_pattern == MotionPattern::Spatial {
            let s = euler_rate_matrix(&Vector3::new(x[3], x[4], x[5]));
            t.fixed_view_mut::<3, 3>(3, 3).copy_from(&s);
        }
        t
    }

    /// `xdot = T(psi)^-1 t`. Fails with [`SingularityError::EulerAngles`] at the Euler
    /// singularity `cos beta = 0`.
    pub fn pose_rate(
        &self,
        x: &SVector<f64, N>,
        t: &SVector<f64, N>,
    ) -> core::result::Result<SVector<f64, N>, SingularityError> {
        let mut xdot = *t;
        if self.model.motion_pattern == MotionPattern::Spatial {
            let psi = Vector3::new(x[3], x[4], x[5]);
            let omega = Vector3::new(t[3], t[4], t[5]);
            let rates = crate::pose::euler_rates_from_angular_velocity(&psi, &omega)
                .ok_or(SingularityError::EulerAngles { beta: x[4] })?;
            xdot.fixed_rows_mut::<3>(3).copy_from(&rates);
        }
        Ok(xdot)
    }
}

/// Solves `A z = b` for a symmetric positive definite `A` by Cholesky; `None` when `A`
/// is not positive definite (to working precision).
pub fn solve_spd<const N: usize>(
    a: SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    a.cholesky().map(|chol| chol.solve(b))
}
