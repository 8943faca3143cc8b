//! Kralj events of sit-to-stand: the original definitions (eqs 2.1-2.6) and the thesis' modified
//! event0/event5 (eqs 4.12-4.13), with the rules that make two labs get the same times.

pub mod kralj;
pub mod seat_off;

pub use kralj::{detect, Definition, KraljSignals, Rules, SeatOff, TrialEvents};
pub use seat_off::{choose_seat_off, SeatOffChoice, SeatOffRule};
