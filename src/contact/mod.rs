//! Buttocks-chair contact: hyperelastic springs (eqs 4.3-4.7, B.14) and the Kelvin-Voigt element with
//! elastogap (eqs 4.8-4.10).

pub mod bootstrap;
pub mod choice;
pub mod files;
pub mod fit;
pub mod kelvin_voigt;
pub mod population;
pub mod springs;

pub use kelvin_voigt::KelvinVoigt;
pub use springs::Spring;
