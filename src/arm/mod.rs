//! The two-link manipulator of SPEC §1: parameters, the world, the scalar f64 reference,
//! the batched f32 structure-of-arrays kernel and the start-state sampler.
//!
//! - [`params`]: [`ArmParams`], the dynamics and servo constants (SPEC §1.2–§1.3);
//! - [`world`]: [`World`], obstacles, joint ranges and destinations, as data (SPEC §1.4);
//! - [`reference`](mod@reference): the f64 scalar derivative, RK4 substep and control period;
//! - [`lanes`]: the f32 kernel stepping B arms in lockstep, events per substep and lane;
//! - [`choice`]: the instruction set and lane width of the hot loops, chosen at start-up;
//! - [`sampler`]: start states of a trial (SPEC §1.4), with a bounded number of draws;
//! - [`analysis`]: what is known before training — inverse kinematics per destination,
//!   blocked paths, free starts, the closed loop's eigenvalues and RK4's margin.

pub mod analysis;
pub mod choice;
pub mod lanes;
pub mod params;
pub mod reference;
pub mod sampler;
pub mod world;

pub use params::{ArmParams, Coefficients, ParamError};
pub use world::World;

/// Which links a collision involves (a joint out of range counts for its own link).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Collision {
    pub link1: bool,
    pub link2: bool,
}

impl Collision {
    /// `None` unless at least one link is involved.
    pub fn from_links(link1: bool, link2: bool) -> Option<Self> {
        (link1 || link2).then_some(Self { link1, link2 })
    }
}

/// What ends a control period early.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// A link touched an obstacle or its joint left its range.
    Collision(Collision),
    /// The end-effector reached destination `destination` (0-based: D1 is 0).
    Arrival { destination: u8 },
    /// The state stopped being finite; the period keeps the last finite state.
    NonFinite,
}

/// Compact per-lane event codes written by the batched kernel.
pub mod code {
    /// No event.
    pub const NONE: u8 = 0;
    /// Collision bits: link 1 is bit 0, link 2 is bit 1.
    pub const LINK1: u8 = 1;
    pub const LINK2: u8 = 2;
    /// Arrival at destination k is `ARRIVAL | k`.
    pub const ARRIVAL: u8 = 0x10;
    /// The state stopped being finite.
    pub const NON_FINITE: u8 = 0xFF;
}

impl Event {
    /// The kernel's code of this event.
    pub fn code(self) -> u8 {
        match self {
            Event::Collision(c) => ((c.link1 as u8) * code::LINK1) | ((c.link2 as u8) * code::LINK2),
            Event::Arrival { destination } => code::ARRIVAL | destination,
            Event::NonFinite => code::NON_FINITE,
        }
    }

    /// The event of a kernel code (`None` for [`code::NONE`]).
    pub fn from_code(c: u8) -> Option<Event> {
        match c {
            code::NONE => None,
            code::NON_FINITE => Some(Event::NonFinite),
            c if c & code::ARRIVAL != 0 => Some(Event::Arrival { destination: c & 0x0F }),
            c => Collision::from_links(c & code::LINK1 != 0, c & code::LINK2 != 0).map(Event::Collision),
        }
    }
}
