//! Kralj events of sit-to-stand: the original definitions (eqs 2.1-2.6) and the thesis' modified
//! event0/event5 (eqs 4.12-4.13), with the rules that make two labs get the same times.

pub mod kralj;
pub mod seat_off;

/// The names of event0..event5 in the output files.
pub const EVENT_NAMES: [&str; 6] = [
    "event0",
    "event1",
    "event2_seat_off",
    "event3",
    "event4",
    "event5_standing_on",
];

pub use kralj::{detect, Definition, KraljSignals, Rules, SeatOff, TrialEvents};
pub use seat_off::{choose_seat_off, SeatOffChoice, SeatOffRule};
