//! The robot and its world: files, the immutable model, and the algorithms that read
//! it (kinematics, dynamics, the stance-computed base, static postures).

pub mod constrained;
pub mod dynamics;
pub mod kinematics;
pub mod posture;
pub mod reach;
pub mod robot;
pub mod scenario;
pub mod stance_base;
pub mod surface;
pub mod toml_file;
pub mod twin;
pub mod workspace;

pub use robot::Model;
pub use scenario::Scenario;
pub use workspace::Workspace;
