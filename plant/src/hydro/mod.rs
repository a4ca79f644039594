//! The hydrodynamics of the barge on its own, independent of any sea state: the database and
//! its loading conditions ([`database`]), WAMIT import ([`wamit`]), the state-space fit of the
//! radiation memory ([`radiation`]) and its passivity ([`passivity`]), and the frequency-domain
//! solver that verifies the time domain ([`freq`]).

pub mod database;
pub mod freq;
pub mod passivity;
pub mod radiation;
pub mod wamit;
