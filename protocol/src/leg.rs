//! The four legs, their order on the wire and the crawl gait's swing order.

use serde::{Deserialize, Serialize};

/// One leg of a quadruped. The discriminant is the leg's index in every per-leg array on the
/// wire (`[T; 4]`): LF, RF, LB, RB, as in the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Leg {
    /// Left front.
    LF = 0,
    /// Right front.
    RF = 1,
    /// Left back (hind).
    LB = 2,
    /// Right back (hind).
    RB = 3,
}

impl Leg {
    /// All legs in wire (index) order.
    pub const ALL: [Leg; 4] = [Leg::LF, Leg::RF, Leg::LB, Leg::RB];

    /// The crawl gait's swing order: LF, RB, RF, LB.
    pub const CRAWL_SWING_ORDER: [Leg; 4] = [Leg::LF, Leg::RB, Leg::RF, Leg::LB];

    /// Index into per-leg arrays.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The leg with this index, if it is one of 0..4.
    pub const fn from_index(index: usize) -> Option<Leg> {
        match index {
            0 => Some(Leg::LF),
            1 => Some(Leg::RF),
            2 => Some(Leg::LB),
            3 => Some(Leg::RB),
            _ => None,
        }
    }

    /// True for the two front legs.
    pub const fn is_front(self) -> bool {
        matches!(self, Leg::LF | Leg::RF)
    }

    /// True for the two left legs.
    pub const fn is_left(self) -> bool {
        matches!(self, Leg::LF | Leg::LB)
    }

    /// Short upper-case name, as used in URDF joint names (`LF_haa`).
    pub const fn name(self) -> &'static str {
        match self {
            Leg::LF => "LF",
            Leg::RF => "RF",
            Leg::LB => "LB",
            Leg::RB => "RB",
        }
    }
}

impl std::fmt::Display for Leg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trips() {
        for leg in Leg::ALL {
            assert_eq!(Leg::from_index(leg.index()), Some(leg));
        }
        assert_eq!(Leg::from_index(4), None);
    }

    #[test]
    fn crawl_order_is_lf_rb_rf_lb_and_covers_each_leg_once() {
        let mut seen = [false; 4];
        for leg in Leg::CRAWL_SWING_ORDER {
            assert!(!seen[leg.index()]);
            seen[leg.index()] = true;
        }
        assert_eq!(
            Leg::CRAWL_SWING_ORDER.map(Leg::name),
            ["LF", "RB", "RF", "LB"]
        );
    }
}
