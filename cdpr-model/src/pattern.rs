//! Motion patterns: which of the six spatial degrees of freedom a robot controls.

/// The motion pattern of the platform.
///
/// Every pattern is a subset of the spatial twist `[v; omega]`, so the spatial formulas
/// (wrench matrix, mass matrix, ...) are computed once and projected with
/// [`MotionPattern::spatial_indices`]. This keeps one implementation of the math.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MotionPattern {
    /// Spatial 6-DOF: pose `[x, y, z, alpha, beta, gamma]` (Euler XYZ).
    #[cfg_attr(feature = "serde", serde(rename = "3T3R"))]
    Spatial,
    /// Spatial translational 3-DOF: pose `[x, y, z]`, orientation fixed at identity.
    #[cfg_attr(feature = "serde", serde(rename = "3T"))]
    Translational,
    /// Planar 3-DOF in the xy plane: pose `[x, y, theta]`, `R = Rz(theta)`.
    #[cfg_attr(feature = "serde", serde(rename = "2T1R"))]
    Planar,
}

impl MotionPattern {
    /// The number of degrees of freedom n.
    pub const fn dof(self) -> usize {
        match self {
            MotionPattern::Spatial => 6,
            MotionPattern::Translational | MotionPattern::Planar => 3,
        }
    }

    /// The rows of the spatial twist / wrench `[v; omega]` that this pattern keeps.
    pub const fn spatial_indices(self) -> &'static [usize] {
        match self {
            MotionPattern::Spatial => &[0, 1, 2, 3, 4, 5],
            MotionPattern::Translational => &[0, 1, 2],
            MotionPattern::Planar => &[0, 1, 5],
        }
    }

    /// The name used in files and on the CLI: `3T3R`, `3T` or `2T1R`.
    pub const fn name(self) -> &'static str {
        match self {
            MotionPattern::Spatial => "3T3R",
            MotionPattern::Translational => "3T",
            MotionPattern::Planar => "2T1R",
        }
    }

    /// Parse `3T3R` (also `3R3T`, WireX's spelling, and `THREE_R_THREE_T`, OCDPR's), `3T`
    /// (also `THREE_T`) or `2T1R` (also `1R2T` and `ONE_R_TWO_T`). The 2-DOF `2T`
    /// (`TWO_T`) and other patterns are not supported: `None`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name.trim() {
            "3T3R" | "3R3T" | "THREE_R_THREE_T" => Some(MotionPattern::Spatial),
            "3T" | "3T0R" | "0R3T" | "THREE_T" => Some(MotionPattern::Translational),
            "2T1R" | "1R2T" | "ONE_R_TWO_T" => Some(MotionPattern::Planar),
            _ => None,
        }
    }

    /// Whether the geometry lives in the xy plane (2-vectors in reports).
    pub const fn is_planar(self) -> bool {
        matches!(self, MotionPattern::Planar)
    }
}

impl core::fmt::Display for MotionPattern {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}
