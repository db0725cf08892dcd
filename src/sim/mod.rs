//! The replay: a Rapier 2D world built from the model, the plan as a function of time,
//! and the open-loop replay of one against the other.

pub mod feedforward;
pub mod ideal;
pub mod reference;
pub mod replay;
pub mod replays;
pub mod sticking;
pub mod warm_start;
pub mod world;
