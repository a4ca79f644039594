//! The environment acting on the barge: waves ([`waves`]), wind and its gusts ([`wind`]), and
//! the one direction convention they and the current share ([`direction`]).

pub mod direction;
pub mod waves;
pub mod wind;
