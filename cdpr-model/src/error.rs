//! The crate's error types.
//!
//! [`ModelError`] is the error of building, validating and loading a model. It is opaque
//! in the style of `urdf-rs`: match on [`ModelError::kind`] and read the context through
//! accessors, so the context can grow without breaking users. It allocates (a file name,
//! a field path, a detail), which is fine where models are read and built.
//!
//! [`SingularityError`] is the error of evaluating a built robot at a state (the pose
//! rates, the forward dynamics), on the per-tick path of controllers and simulators. It
//! follows the workspace convention of `cdpr-qp`: a `#[non_exhaustive]` enum carrying
//! numbers only, `Copy`, so that a failure there allocates nothing.

use alloc::boxed::Box;
use alloc::string::String;
use core::fmt;

/// What went wrong, without the context. Stable for matching.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// A number is NaN or infinite.
    NonFinite,
    /// Fewer cables than degrees of freedom (m < n).
    TooFewCables,
    /// Platform mass is zero or negative.
    NonPositiveMass,
    /// Inertia tensor not symmetric positive definite.
    InvalidInertia,
    /// `tension_min < 0` or `tension_min >= tension_max`.
    InvalidTensionLimits,
    /// Drum radius, gear ratio, speed limit or pulley radius is not positive.
    InvalidWinch,
    /// Cable properties (EA, damping, mass per metre) are negative.
    InvalidCable,
    /// Sizes do not match (statically sized robot against a model, vector lengths).
    DimensionMismatch,
    /// A rotation matrix (pulley frame, pose) is not orthonormal with determinant 1.
    InvalidRotation,
    /// The platform shape is degenerate.
    InvalidShape,
    /// A model file could not be parsed, or misses something required.
    Parse,
    /// The file format or feature is not supported.
    Unsupported,
    /// Reading or writing a file failed.
    Io,
    /// An input is larger than a loader's limit (the file, or what its XML entities
    /// expand to); see [`crate::limits`].
    TooLarge,
    /// The geometry cannot hold or move the platform at the reference pose: a zero-length
    /// cable, or a wrench matrix of rank below n.
    DegenerateGeometry,
    /// The mass matrix could not be factorised.
    SingularMassMatrix,
    /// The pose is at a singularity of its representation (Euler XYZ with cos beta = 0).
    Singularity,
}

impl ErrorKind {
    fn describe(self) -> &'static str {
        match self {
            ErrorKind::NonFinite => "non-finite number",
            ErrorKind::TooFewCables => "fewer cables than degrees of freedom",
            ErrorKind::NonPositiveMass => "platform mass must be positive",
            ErrorKind::InvalidInertia => "inertia must be symmetric positive definite",
            ErrorKind::InvalidTensionLimits => "tension limits must satisfy 0 <= min < max",
            ErrorKind::InvalidWinch => "winch parameter must be positive",
            ErrorKind::InvalidCable => "cable property must be non-negative",
            ErrorKind::DimensionMismatch => "dimension mismatch",
            ErrorKind::InvalidRotation => "not a rotation matrix",
            ErrorKind::InvalidShape => "invalid platform shape",
            ErrorKind::Parse => "model file error",
            ErrorKind::Unsupported => "unsupported",
            ErrorKind::Io => "i/o error",
            ErrorKind::TooLarge => "input too large",
            ErrorKind::DegenerateGeometry => "degenerate geometry",
            ErrorKind::SingularMassMatrix => "mass matrix is not positive definite",
            ErrorKind::Singularity => "pose at a representation singularity",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Context {
    kind: ErrorKind,
    cable: Option<usize>,
    field: Option<String>,
    value: Option<f64>,
    file: Option<String>,
    line: Option<usize>,
    detail: Option<String>,
}

/// An error from building, validating or loading a robot model.
///
/// The message names the cable, field and value at fault, and for files the file, element
/// and line.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError(Box<Context>);

impl ModelError {
    /// A new error of `kind`; add context with the builder methods.
    pub fn new(kind: ErrorKind) -> Self {
        ModelError(Box::new(Context {
            kind,
            cable: None,
            field: None,
            value: None,
            file: None,
            line: None,
            detail: None,
        }))
    }
    /// Attach the 0-based index of the cable at fault.
    pub fn with_cable(mut self, cable: usize) -> Self {
        self.0.cable = Some(cable);
        self
    }
    /// Attach the name of the field at fault (for example `platform.mass`).
    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        self.0.field = Some(field.into());
        self
    }
    /// Attach the offending value.
    pub fn with_value(mut self, value: f64) -> Self {
        self.0.value = Some(value);
        self
    }
    /// Attach the file the error comes from.
    pub fn with_file(mut self, file: impl Into<String>) -> Self {
        self.0.file = Some(file.into());
        self
    }
    /// Attach the 1-based line in the file.
    pub fn with_line(mut self, line: usize) -> Self {
        self.0.line = Some(line);
        self
    }
    /// Attach a free-form explanation.
    pub fn with_detail(mut self, detail: impl Into<String>) -> Self {
        self.0.detail = Some(detail.into());
        self
    }
    /// What went wrong.
    pub fn kind(&self) -> ErrorKind {
        self.0.kind
    }
    /// The 0-based index of the cable at fault, if any.
    pub fn cable(&self) -> Option<usize> {
        self.0.cable
    }
    /// The field at fault, if any.
    pub fn field(&self) -> Option<&str> {
        self.0.field.as_deref()
    }
    /// The offending value, if any.
    pub fn value(&self) -> Option<f64> {
        self.0.value
    }
    /// The file the error comes from, if any.
    pub fn file(&self) -> Option<&str> {
        self.0.file.as_deref()
    }
    /// The 1-based line in the file, if known.
    pub fn line(&self) -> Option<usize> {
        self.0.line
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.0;
        if let Some(file) = &c.file {
            write!(f, "{file}")?;
            if let Some(line) = c.line {
                write!(f, ":{line}")?;
            }
            write!(f, ": ")?;
        }
        write!(f, "{}", c.kind.describe())?;
        if let Some(cable) = c.cable {
            // Users count cables from 1, as every model file and paper does.
            write!(f, ", cable {}", cable + 1)?;
        }
        if let Some(field) = &c.field {
            write!(f, ", field `{field}`")?;
        }
        if let Some(value) = c.value {
            // 1e308 as such, not as 309 digits.
            let magnitude = value.abs();
            if magnitude >= 1e15 || (magnitude != 0.0 && magnitude < 1e-6) {
                write!(f, ", value {value:e}")?;
            } else {
                write!(f, ", value {value}")?;
            }
        }
        if let Some(detail) = &c.detail {
            write!(f, ": {detail}")?;
        }
        Ok(())
    }
}

impl core::error::Error for ModelError {}

/// A state at which a built robot cannot be evaluated. Carries numbers only (`Copy`), so
/// that the per-tick path allocates nothing when it fails.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SingularityError {
    /// The Euler XYZ singularity `cos(beta) = 0`, where the Euler rates of an angular
    /// velocity are undefined.
    #[error("pose at the Euler XYZ singularity: beta = {beta} rad, cos(beta) = 0")]
    EulerAngles {
        /// The pose's `beta` (rad).
        beta: f64,
    },
    /// The mass matrix is not positive definite (to working precision).
    #[error("mass matrix is not positive definite")]
    MassMatrix,
}

impl From<SingularityError> for ModelError {
    /// The same failure as a [`ModelError`] ([`ErrorKind::Singularity`] naming `pose.beta`,
    /// or [`ErrorKind::SingularMassMatrix`]), for code that reports model errors.
    fn from(e: SingularityError) -> Self {
        match e {
            SingularityError::EulerAngles { beta } => ModelError::new(ErrorKind::Singularity)
                .with_field("pose.beta")
                .with_value(beta)
                .with_detail("Euler XYZ singularity: cos(beta) = 0"),
            SingularityError::MassMatrix => ModelError::new(ErrorKind::SingularMassMatrix),
        }
    }
}

/// Shorthand for results of this crate.
pub type Result<T, E = ModelError> = core::result::Result<T, E>;

/// An error and its sources, outermost first: the chain the `cdpr` command line prints as
/// `error:` and `caused by:` lines, and the Python package joins into one message.
///
/// ```
/// use cdpr_model::error::{ErrorChain, error_chain};
///
/// #[derive(Debug)]
/// struct Outer(std::io::Error);
/// impl std::fmt::Display for Outer {
///     fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
///         f.write_str("scenario.toml: cannot be read")
///     }
/// }
/// impl std::error::Error for Outer {
///     fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
///         Some(&self.0)
///     }
/// }
///
/// let e = Outer(std::io::Error::other("no such file"));
/// let lines: Vec<String> = error_chain(&e).map(|e| e.to_string()).collect();
/// assert_eq!(lines, ["scenario.toml: cannot be read", "no such file"]);
/// assert_eq!(ErrorChain(&e).to_string(), "scenario.toml: cannot be read: no such file");
/// ```
pub fn error_chain(
    error: &dyn core::error::Error,
) -> impl Iterator<Item = &dyn core::error::Error> {
    core::iter::successors(Some(error), |e| e.source().map(|s| s as &dyn core::error::Error))
}

/// Shows an error and its sources on one line, `outer: cause: root cause` (each message
/// once, as [`error_chain`] lists them).
#[derive(Debug, Clone, Copy)]
pub struct ErrorChain<'a>(pub &'a dyn core::error::Error);

impl fmt::Display for ErrorChain<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, e) in error_chain(self.0).enumerate() {
            if k > 0 {
                f.write_str(": ")?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}
