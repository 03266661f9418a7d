//! The robot definition: cables, winch, cable material, platform.
//!
//! [`RobotModel`] is the dynamically sized definition that files are read into and that
//! is validated once. The per-tick math lives on the statically sized
//! [`Robot`](crate::Robot), built from a model.

use alloc::string::String;
use alloc::vec::Vec;
use nalgebra::{Matrix3, Vector3};

use crate::error::{ErrorKind, ModelError, Result};
use crate::pattern::MotionPattern;
use crate::pose::{check_rotation, repair_rotation};
use crate::shape::{Shape, ShapeProblem};

/// Standard gravity of the base frame (z up), m/s^2.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// A pulley at a drawing point: the cable swivels about the pulley frame's z axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulley {
    /// Rotation from the pulley frame to the base frame (`R_Ai`).
    pub frame: Matrix3<f64>,
    /// Pulley radius `r_p` (m).
    pub radius: f64,
}

/// One cable: where it leaves the base, where it attaches to the platform, its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cable {
    /// Drawing point `a_i` in the base frame (m). Planar robots use z = 0.
    pub anchor: Vector3<f64>,
    /// Attachment point `b_i` in the platform frame (m). Planar robots use z = 0.
    pub attachment: Vector3<f64>,
    /// The pulley at the drawing point, for the pulley kinematics; `None` for a point anchor.
    pub pulley: Option<Pulley>,
    /// Minimum tension `tau_min_i` (N), at least 0.
    pub tension_min: f64,
    /// Maximum tension `tau_max_i` (N).
    pub tension_max: f64,
}

impl Cable {
    /// A point-anchor cable with the given tension limits.
    pub fn new(
        anchor: Vector3<f64>,
        attachment: Vector3<f64>,
        tension_min: f64,
        tension_max: f64,
    ) -> Self {
        Cable { anchor, attachment, pulley: None, tension_min, tension_max }
    }
}

/// The winch shared by all cables. Motor angle q is positive when the drum winds cable in:
/// `l = l_ref - (r_d / N_g) (q - q_ref)`.
///
/// Every motor quantity is on the motor side of the gearbox. No model file format read
/// here gives a motor torque limit (WireX has `max_power`, usually 0), so there is none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Winch {
    /// Drum radius `r_d` (m).
    pub drum_radius: f64,
    /// Gear ratio `N_g` (motor turns per drum turn).
    pub gear_ratio: f64,
    /// Motor speed limit (rad/s at the motor).
    pub motor_speed_limit: f64,
    /// Motor acceleration limit (rad/s^2 at the motor).
    pub motor_acceleration_limit: f64,
    /// Rotor inertia of the motor (kg m^2, about the motor shaft).
    pub motor_inertia: f64,
}

impl Winch {
    /// Cable length rate per motor rate: `dl/dq = -r_d / N_g`.
    pub fn length_per_motor_angle(&self) -> f64 {
        -self.drum_radius / self.gear_ratio
    }
}

impl Winch {
    /// The default motor acceleration limit (rad/s^2): the simulator's drive model has
    /// always used it (an AM8061-class motor with the drum's inertia).
    pub const DEFAULT_MOTOR_ACCELERATION_LIMIT: f64 = 2e4;
    /// The default rotor inertia (kg m^2): the motor of WireX's `HRPCables.wcrfx`
    /// winch entry (`<motor inertia="0.001527">`).
    pub const DEFAULT_MOTOR_INERTIA: f64 = 0.001527;
}

impl Default for Winch {
    /// HRPCable's winch ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/hrpcable.md#winch-and-cable)): `N_g = 25`, `r_d = 0.075 m`, 6000 rpm,
    /// [`Winch::DEFAULT_MOTOR_ACCELERATION_LIMIT`], [`Winch::DEFAULT_MOTOR_INERTIA`].
    fn default() -> Self {
        Winch {
            drum_radius: 0.075,
            gear_ratio: 25.0,
            motor_speed_limit: 6000.0 * core::f64::consts::TAU / 60.0,
            motor_acceleration_limit: Winch::DEFAULT_MOTOR_ACCELERATION_LIMIT,
            motor_inertia: Winch::DEFAULT_MOTOR_INERTIA,
        }
    }
}

/// Material of the cables, shared by all cables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableProperties {
    /// Axial stiffness `EA` (N); the stiffness of a cable of free length `l0` is `EA / l0`.
    pub axial_stiffness: f64,
    /// Specific damping (N s): the damping coefficient of a cable of length `l0` is
    /// `damping / l0` (N s/m), the viscous analogue of `EA / l0`.
    pub damping: f64,
    /// Linear mass density (kg/m).
    pub mass_per_metre: f64,
    /// Diameter (m), used by the interference checks.
    pub diameter: f64,
}

impl Default for CableProperties {
    /// A 6 mm steel rope: `E = 1.1e11 Pa` on its nominal area ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/hrpcable.md#winch-and-cable)), damping
    /// `2e-3 s` times the stiffness, 0.14 kg/m (typical of 6 mm steel wire rope).
    fn default() -> Self {
        let diameter = 0.006;
        let area = core::f64::consts::PI * diameter * diameter / 4.0;
        CableProperties {
            axial_stiffness: 1.1e11 * area,
            damping: 1.1e11 * area * 2e-3,
            mass_per_metre: 0.14,
            diameter,
        }
    }
}

impl CableProperties {
    /// The axial stiffness of a rope of `diameter` (m) of the default rope's material:
    /// the default `EA` times the ratio of the areas. The importers use it for a file that
    /// gives a rope's diameter but not its modulus.
    pub fn default_axial_stiffness(diameter: f64) -> f64 {
        let d = CableProperties::default();
        d.axial_stiffness * (diameter / d.diameter) * (diameter / d.diameter)
    }

    /// The damping of a rope of `axial_stiffness` (N) with the default damping ratio
    /// (`damping / EA` of the default rope, 2e-3 s). The importers use it for a file
    /// that gives a stiffness but no damping.
    pub fn default_damping(axial_stiffness: f64) -> f64 {
        let d = CableProperties::default();
        d.damping / d.axial_stiffness * axial_stiffness
    }
}

/// The moving platform's inertia, in the platform frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Platform {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass relative to the reference point, in the platform frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the platform frame (kg m^2).
    pub inertia: Matrix3<f64>,
    /// Optional shape for interference checks, in the platform frame.
    pub shape: Option<Shape>,
}

/// A number of a [`RobotModel`] that its file did not give and that was filled in with a
/// default (an importer's [`Winch::default`], [`CableProperties::default`], a default
/// maximum tension), recorded in [`RobotModel::defaulted`] so that tools can say so
/// instead of silently using, say, HRPCable's winch for another robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum DefaultedField {
    /// [`Winch::drum_radius`].
    DrumRadius,
    /// [`Winch::gear_ratio`].
    GearRatio,
    /// [`Winch::motor_speed_limit`].
    MotorSpeedLimit,
    /// [`Winch::motor_acceleration_limit`].
    MotorAccelerationLimit,
    /// [`Winch::motor_inertia`].
    MotorInertia,
    /// [`CableProperties::axial_stiffness`] (or the modulus it is computed from).
    AxialStiffness,
    /// [`CableProperties::damping`] (or the damping ratio it is computed from).
    Damping,
    /// [`CableProperties::mass_per_metre`].
    MassPerMetre,
    /// [`CableProperties::diameter`].
    CableDiameter,
    /// The maximum tension of the cables ([`Cable::tension_max`]).
    TensionMax,
}

impl DefaultedField {
    /// The winch's fields, all defaulted when a file has no winch.
    pub const WINCH: [DefaultedField; 5] = [
        DefaultedField::DrumRadius,
        DefaultedField::GearRatio,
        DefaultedField::MotorSpeedLimit,
        DefaultedField::MotorAccelerationLimit,
        DefaultedField::MotorInertia,
    ];

    /// The cable material's fields, all defaulted when a file has none.
    pub const CABLE_PROPERTIES: [DefaultedField; 4] = [
        DefaultedField::AxialStiffness,
        DefaultedField::Damping,
        DefaultedField::MassPerMetre,
        DefaultedField::CableDiameter,
    ];

    /// The field's name in the native format: `winch.drum_radius`,
    /// `cable_properties.damping`, `cables.tension_max`, ...
    pub const fn name(self) -> &'static str {
        match self {
            DefaultedField::DrumRadius => "winch.drum_radius",
            DefaultedField::GearRatio => "winch.gear_ratio",
            DefaultedField::MotorSpeedLimit => "winch.motor_speed_limit",
            DefaultedField::MotorAccelerationLimit => "winch.motor_acceleration_limit",
            DefaultedField::MotorInertia => "winch.motor_inertia",
            DefaultedField::AxialStiffness => "cable_properties.axial_stiffness",
            DefaultedField::Damping => "cable_properties.damping",
            DefaultedField::MassPerMetre => "cable_properties.mass_per_metre",
            DefaultedField::CableDiameter => "cable_properties.diameter",
            DefaultedField::TensionMax => "cables.tension_max",
        }
    }

    /// The value `model` holds for the field (SI units; the first cable's for
    /// [`DefaultedField::TensionMax`], `NaN` for a model without cables).
    pub fn value(self, model: &RobotModel) -> f64 {
        let (w, c) = (&model.winch, &model.cable_properties);
        match self {
            DefaultedField::DrumRadius => w.drum_radius,
            DefaultedField::GearRatio => w.gear_ratio,
            DefaultedField::MotorSpeedLimit => w.motor_speed_limit,
            DefaultedField::MotorAccelerationLimit => w.motor_acceleration_limit,
            DefaultedField::MotorInertia => w.motor_inertia,
            DefaultedField::AxialStiffness => c.axial_stiffness,
            DefaultedField::Damping => c.damping,
            DefaultedField::MassPerMetre => c.mass_per_metre,
            DefaultedField::CableDiameter => c.diameter,
            DefaultedField::TensionMax => model.cables.first().map_or(f64::NAN, |c| c.tension_max),
        }
    }
}

impl core::fmt::Display for DefaultedField {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// A change an importer made to a number of the file so that the model is valid, recorded
/// in [`RobotModel::import_notes`] so that tools can say so (`cdpr model show`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ImportNote {
    /// A rotation matrix written with few digits was within
    /// [`ROTATION_REPAIR_TOLERANCE`](crate::pose::ROTATION_REPAIR_TOLERANCE) of a rotation
    /// and was replaced by the nearest rotation
    /// ([`nearest_rotation`](crate::pose::nearest_rotation)).
    Reorthonormalized {
        /// The field, in the native format's names (`pulley_frame`).
        field: String,
        /// The 0-based index of the cable, for a per-cable matrix.
        cable: Option<usize>,
        /// The matrix's [`rotation_error`](crate::pose::rotation_error) as read.
        error: f64,
    },
}

impl core::fmt::Display for ImportNote {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ImportNote::Reorthonormalized { field, cable, error } => {
                if let Some(i) = cable {
                    write!(f, "cable {} ", i + 1)?;
                }
                write!(f, "{field} re-orthonormalised (orthonormality error {error:.1e})")
            }
        }
    }
}

/// A complete robot definition. Validate it with [`RobotModel::validate`] (every
/// constructor of [`Robot`](crate::Robot) does).
///
/// `==` compares the robot, not where its numbers came from: [`RobotModel::defaulted`]
/// and [`RobotModel::import_notes`] are left out, so that a model and its native copy (which writes every number
/// explicitly) are equal.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// Human-readable name.
    pub name: String,
    /// Motion pattern; fixes the number of degrees of freedom.
    pub motion_pattern: MotionPattern,
    /// The cables, in order.
    pub cables: Vec<Cable>,
    /// The winch shared by all cables.
    pub winch: Winch,
    /// The cable material.
    pub cable_properties: CableProperties,
    /// The platform.
    pub platform: Platform,
    /// Gravity in the base frame (m/s^2), `(0, 0, -9.81)` by default.
    pub gravity: Vector3<f64>,
    /// The fields that the file this model was read from did not give and that were
    /// filled in with defaults, in [`DefaultedField`] order; empty for models built in
    /// code and for files that give everything. Not written to files (the native writer
    /// writes every number), not validated, not compared by `==`.
    pub defaulted: Vec<DefaultedField>,
    /// What the importer changed in the file's numbers to make the model valid (rotations
    /// rounded in the file, re-orthonormalised: [`RobotModel::orthonormalize_rotations`]);
    /// empty for models built in code. Not written to files (the native writer writes the
    /// corrected numbers), not validated, not compared by `==`.
    pub import_notes: Vec<ImportNote>,
}

impl PartialEq for RobotModel {
    fn eq(&self, other: &Self) -> bool {
        // Destructured, so that a new field must be considered here.
        let RobotModel {
            name,
            motion_pattern,
            cables,
            winch,
            cable_properties,
            platform,
            gravity,
            defaulted: _,
            import_notes: _,
        } = self;
        *name == other.name
            && *motion_pattern == other.motion_pattern
            && *cables == other.cables
            && *winch == other.winch
            && *cable_properties == other.cable_properties
            && *platform == other.platform
            && *gravity == other.gravity
    }
}

impl RobotModel {
    /// The number of degrees of freedom n.
    pub fn dof(&self) -> usize {
        self.motion_pattern.dof()
    }

    /// The box of the cable anchors: its lowest and highest corners (base frame, m);
    /// infinite for a model without cables.
    pub fn anchor_box(&self) -> (Vector3<f64>, Vector3<f64>) {
        self.cables.iter().fold(
            (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)),
            |(lo, hi), c| (lo.inf(&c.anchor), hi.sup(&c.anchor)),
        )
    }

    /// The frame's length scale (m): the smallest extent of the anchors' box, leaving out
    /// directions in which the box is flat (less than a tenth of its largest extent: a
    /// planar robot's z, the anchors of a suspended robot, all near one height). The
    /// default weights, the tension loop's reference cable length and the following-error
    /// limit scale with it. Infinite for anchors that all coincide.
    pub fn anchor_box_smallest_extent(&self) -> f64 {
        let (lo, hi) = self.anchor_box();
        let extent = hi - lo;
        let largest = extent.iter().copied().fold(0.0, f64::max);
        extent.iter().copied().filter(|e| *e > 0.1 * largest).fold(f64::INFINITY, f64::min)
    }

    /// The number of cables m.
    pub fn cable_count(&self) -> usize {
        self.cables.len()
    }

    /// The degree of redundancy `m - n`.
    pub fn redundancy(&self) -> isize {
        self.cable_count() as isize - self.dof() as isize
    }

    /// Sets the same tension limits on every cable (the maximum is then no longer a
    /// default, if it was one).
    pub fn set_tension_limits(&mut self, tension_min: f64, tension_max: f64) {
        for c in &mut self.cables {
            c.tension_min = tension_min;
            c.tension_max = tension_max;
        }
        self.defaulted.retain(|&f| f != DefaultedField::TensionMax);
    }

    /// Records that `fields` were filled in with defaults (kept sorted, without repeats).
    pub fn mark_defaulted(&mut self, fields: impl IntoIterator<Item = DefaultedField>) {
        self.defaulted.extend(fields);
        self.defaulted.sort_unstable();
        self.defaulted.dedup();
    }

    /// Replaces each pulley frame that a file wrote with few digits (a
    /// [`rotation_error`](crate::pose::rotation_error) above
    /// [`ROTATION_TOLERANCE`](crate::pose::ROTATION_TOLERANCE) but within
    /// [`ROTATION_REPAIR_TOLERANCE`](crate::pose::ROTATION_REPAIR_TOLERANCE)) by the nearest
    /// rotation, and records each in [`RobotModel::import_notes`]. The importers call it
    /// before [`RobotModel::validate`]; frames that are rotations to
    /// `ROTATION_TOLERANCE` are left bit for bit.
    ///
    /// # Errors
    /// [`ErrorKind::InvalidRotation`] naming the cable and `pulley_frame`, with the measured
    /// error as the value, for a frame beyond `ROTATION_REPAIR_TOLERANCE`;
    /// [`ErrorKind::NonFinite`] for a frame with a NaN or infinity. The frames before it
    /// are repaired then.
    pub fn orthonormalize_rotations(&mut self) -> Result<()> {
        for (i, c) in self.cables.iter_mut().enumerate() {
            if let Some(p) = &mut c.pulley {
                let field = "pulley_frame";
                if let Some(error) =
                    repair_rotation(&mut p.frame, field).map_err(|e| e.with_cable(i))?
                {
                    self.import_notes.push(ImportNote::Reorthonormalized {
                        field: field.into(),
                        cable: Some(i),
                        error,
                    });
                }
            }
        }
        Ok(())
    }

    /// Checks everything the math relies on. The error names the cable, field and value.
    pub fn validate(&self) -> Result<()> {
        let n = self.dof();
        if self.cables.len() < n {
            return Err(ModelError::new(ErrorKind::TooFewCables)
                .with_field("cables")
                .with_value(self.cables.len() as f64)
                .with_detail(alloc::format!("{} needs at least {n}", self.motion_pattern)));
        }
        for (i, c) in self.cables.iter().enumerate() {
            finite3(&c.anchor, "anchor").map_err(|e| e.with_cable(i))?;
            finite3(&c.attachment, "attachment").map_err(|e| e.with_cable(i))?;
            finite(c.tension_min, "tension_min").map_err(|e| e.with_cable(i))?;
            finite(c.tension_max, "tension_max").map_err(|e| e.with_cable(i))?;
            if c.tension_min < 0.0 {
                return Err(ModelError::new(ErrorKind::InvalidTensionLimits)
                    .with_cable(i)
                    .with_field("tension_min")
                    .with_value(c.tension_min));
            }
            if c.tension_min >= c.tension_max {
                return Err(ModelError::new(ErrorKind::InvalidTensionLimits)
                    .with_cable(i)
                    .with_field("tension_max")
                    .with_value(c.tension_max)
                    .with_detail(alloc::format!("must exceed tension_min = {}", c.tension_min)));
            }
            if let Some(p) = &c.pulley {
                finite(p.radius, "pulley_radius").map_err(|e| e.with_cable(i))?;
                if p.radius < 0.0 {
                    return Err(ModelError::new(ErrorKind::InvalidWinch)
                        .with_cable(i)
                        .with_field("pulley_radius")
                        .with_value(p.radius));
                }
                check_rotation(&p.frame, "pulley_frame").map_err(|e| e.with_cable(i))?;
            }
            if self.motion_pattern.is_planar() {
                for (z, field) in [(c.anchor.z, "anchor.z"), (c.attachment.z, "attachment.z")] {
                    if z != 0.0 {
                        return Err(ModelError::new(ErrorKind::DimensionMismatch)
                            .with_cable(i)
                            .with_field(field)
                            .with_value(z)
                            .with_detail("planar robots have all points in the xy plane (z = 0)"));
                    }
                }
            }
        }
        let w = &self.winch;
        for (v, f) in [
            (w.drum_radius, "winch.drum_radius"),
            (w.gear_ratio, "winch.gear_ratio"),
            (w.motor_speed_limit, "winch.motor_speed_limit"),
            (w.motor_acceleration_limit, "winch.motor_acceleration_limit"),
            (w.motor_inertia, "winch.motor_inertia"),
        ] {
            finite(v, f)?;
            if v <= 0.0 {
                return Err(ModelError::new(ErrorKind::InvalidWinch).with_field(f).with_value(v));
            }
        }
        let cp = &self.cable_properties;
        for (v, f) in [
            (cp.axial_stiffness, "cable.axial_stiffness"),
            (cp.damping, "cable.damping"),
            (cp.mass_per_metre, "cable.mass_per_metre"),
            (cp.diameter, "cable.diameter"),
        ] {
            finite(v, f)?;
            if v < 0.0 {
                return Err(ModelError::new(ErrorKind::InvalidCable).with_field(f).with_value(v));
            }
        }
        let p = &self.platform;
        finite(p.mass, "platform.mass")?;
        if p.mass <= 0.0 {
            return Err(ModelError::new(ErrorKind::NonPositiveMass)
                .with_field("platform.mass")
                .with_value(p.mass));
        }
        finite3(&p.com, "platform.com")?;
        // The native format writes planar points as 2-vectors: a z here would be lost.
        if self.motion_pattern.is_planar() && p.com.z != 0.0 {
            return Err(ModelError::new(ErrorKind::DimensionMismatch)
                .with_field("platform.com.z")
                .with_value(p.com.z)
                .with_detail("planar robots have the centre of mass in the xy plane (z = 0)"));
        }
        if p.inertia.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::new(ErrorKind::NonFinite).with_field("platform.inertia"));
        }
        check_inertia(&p.inertia, self.motion_pattern)?;
        if let Some(shape) = &p.shape {
            shape.check().map_err(platform_shape_error)?;
        }
        finite3(&self.gravity, "gravity")?;
        // Finite inputs can still overflow in a product: the weight m g and its moment
        // c x m g enter every gravity wrench, and an infinite one would surface far from
        // the mass that caused it.
        let weight = p.mass * self.gravity;
        let moment = p.com.cross(&weight);
        if weight.iter().chain(moment.iter()).any(|v| !v.is_finite()) {
            return Err(ModelError::new(ErrorKind::NonFinite)
                .with_field("platform.mass")
                .with_value(p.mass)
                .with_detail(alloc::format!(
                    "the weight m g (this mass times gravity [{}, {}, {}] m/s^2) or its moment \
                     about the origin overflows f64",
                    self.gravity.x,
                    self.gravity.y,
                    self.gravity.z
                )));
        }
        Ok(())
    }
}

/// A platform shape's problem as a model error naming `platform.shape.<field>`.
fn platform_shape_error(problem: ShapeProblem) -> ModelError {
    match problem {
        ShapeProblem::NonFinite { field, index, value } => {
            let path = match field {
                "points" => alloc::format!("platform.shape.points[{index}]"),
                "radius" => "platform.shape.radius".into(),
                _ => alloc::format!("platform.shape.{field}.{}", ["x", "y", "z"][index.min(2)]),
            };
            ModelError::new(ErrorKind::NonFinite).with_field(path).with_value(value)
        }
        ShapeProblem::NonPositive { field, value } => ModelError::new(ErrorKind::InvalidShape)
            .with_field(alloc::format!("platform.shape.{field}"))
            .with_value(value),
        ShapeProblem::TooFewPoints { count } => ModelError::new(ErrorKind::InvalidShape)
            .with_field("platform.shape.points")
            .with_value(count as f64)
            .with_detail("a convex hull needs at least 4 points"),
        other => ModelError::new(ErrorKind::InvalidShape)
            .with_field("platform.shape")
            .with_detail(alloc::format!("{other}")),
    }
}

fn check_inertia(inertia: &Matrix3<f64>, pattern: MotionPattern) -> Result<()> {
    let field = "platform.inertia";
    let scale = inertia.abs().max().max(f64::MIN_POSITIVE);
    if (inertia - inertia.transpose()).abs().max() > 1e-9 * scale {
        return Err(ModelError::new(ErrorKind::InvalidInertia)
            .with_field(field)
            .with_detail("not symmetric"));
    }
    match pattern {
        // A planar platform only ever rotates about z, so only Izz matters
        // (CASPR's planar files leave Ixx = Iyy = 0).
        MotionPattern::Planar => {
            if inertia[(2, 2)] <= 0.0 {
                return Err(ModelError::new(ErrorKind::InvalidInertia)
                    .with_field("platform.inertia.zz")
                    .with_value(inertia[(2, 2)]));
            }
        }
        MotionPattern::Spatial | MotionPattern::Translational => {
            if inertia.cholesky().is_none() {
                return Err(ModelError::new(ErrorKind::InvalidInertia)
                    .with_field(field)
                    .with_detail("not positive definite"));
            }
        }
    }
    Ok(())
}

pub(crate) fn finite(v: f64, field: &str) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ModelError::new(ErrorKind::NonFinite).with_field(field).with_value(v))
    }
}

pub(crate) fn finite3(v: &Vector3<f64>, field: &str) -> Result<()> {
    for (k, c) in v.iter().enumerate() {
        if !c.is_finite() {
            let axis = ["x", "y", "z"][k];
            return Err(ModelError::new(ErrorKind::NonFinite)
                .with_field(alloc::format!("{field}.{axis}"))
                .with_value(*c));
        }
    }
    Ok(())
}
