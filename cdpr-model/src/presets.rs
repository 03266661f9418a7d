//! Built-in robots, written in the native format with the source of every number cited
//! in the files themselves (`cdpr-model/presets/*.toml`).
//!
//! | name | robot | pattern | cables |
//! |---|---|---|---|
//! | `hrpcable` | HRPCable, the paper's robot ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/hrpcable.md)) | 3T3R | 8 |
//! | `ipanema1` | Fraunhofer IPA's IPAnema 1 (WireX and CASPR files) | 3T3R | 8 |
//! | `planar4` | the KNTU planar robot (CASPR's `KNTU_planar`) | 2T1R | 4 |

use crate::error::{ErrorKind, ModelError, Result};
use crate::model::RobotModel;

/// HRPCable preset source ([docs/hrpcable.md](https://github.com/cdpr-rs/cdpr/blob/main/docs/hrpcable.md)).
pub const HRPCABLE_TOML: &str = include_str!("../presets/hrpcable.toml");
/// IPAnema 1 preset source (WireX `IPAnema.wcrfx` and CASPR `IPAnema_1`).
pub const IPANEMA1_TOML: &str = include_str!("../presets/ipanema1.toml");
/// Planar 4-cable preset source (CASPR `KNTU_planar`).
pub const PLANAR4_TOML: &str = include_str!("../presets/planar4.toml");

/// The names accepted by [`by_name`].
pub const NAMES: &[&str] = &["hrpcable", "ipanema1", "planar4"];

/// HRPCable, the paper's 6-DOF 8-cable fully constrained robot, limits [100, 400] N.
pub fn hrpcable() -> RobotModel {
    // The preset is part of the crate and covered by tests, so failing here is a bug.
    crate::io::from_toml_str(HRPCABLE_TOML).expect("the hrpcable preset is valid")
}

/// IPAnema 1, a 6-DOF 8-cable fully constrained robot with pulleys, limits [0, 720] N.
pub fn ipanema1() -> RobotModel {
    crate::io::from_toml_str(IPANEMA1_TOML).expect("the ipanema1 preset is valid")
}

/// A planar 2T1R robot with 4 cables (KNTU planar), limits [0.001, 60] N.
pub fn planar4() -> RobotModel {
    crate::io::from_toml_str(PLANAR4_TOML).expect("the planar4 preset is valid")
}

/// A preset by name (case-insensitive).
pub fn by_name(name: &str) -> Result<RobotModel> {
    match name.to_ascii_lowercase().as_str() {
        "hrpcable" => Ok(hrpcable()),
        "ipanema1" => Ok(ipanema1()),
        "planar4" => Ok(planar4()),
        _ => Err(ModelError::new(ErrorKind::Unsupported)
            .with_field("preset")
            .with_detail(std::format!("unknown preset `{name}`; known: {}", NAMES.join(", ")))),
    }
}
