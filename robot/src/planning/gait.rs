//! The crawl gait: one leg in swing at a time, in the order LF, RB, RF, LB, each swing preceded
//! by a body shift that puts the CoM inside the support triangle of the other three feet.

use foothold_protocol::Leg;

/// Timing of the crawl gait.
#[derive(Clone, Debug, PartialEq)]
pub struct CrawlTiming {
    /// Duration of the body shift before each swing, s. Default: 0.25 s.
    pub shift_s: f64,
    /// Duration of each swing, s. Default: 0.35 s.
    pub swing_s: f64,
}

impl Default for CrawlTiming {
    fn default() -> Self {
        CrawlTiming {
            shift_s: 0.2,
            swing_s: 0.3,
        }
    }
}

/// Where in the gait cycle the robot is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaitPhase {
    /// All four feet down; the body moves towards the next support triangle.
    Shift {
        /// The leg that swings next.
        next_swing: Leg,
        /// Progress through the shift, 0..1.
        progress: f64,
    },
    /// One leg in the air.
    Swing {
        /// The swinging leg.
        leg: Leg,
        /// Progress through the swing, 0..1.
        progress: f64,
    },
}

impl GaitPhase {
    /// The swinging leg, if any.
    pub fn swing_leg(&self) -> Option<Leg> {
        match *self {
            GaitPhase::Swing { leg, .. } => Some(leg),
            GaitPhase::Shift { .. } => None,
        }
    }

    /// Planned contact per leg (true = stance).
    pub fn stance(&self) -> [bool; 4] {
        let mut stance = [true; 4];
        if let Some(leg) = self.swing_leg() {
            stance[leg.index()] = false;
        }
        stance
    }
}

/// The crawl sequencer: shift, swing LF; shift, swing RB; shift, swing RF; shift, swing LB.
#[derive(Clone, Debug, PartialEq)]
pub struct CrawlGait {
    timing: CrawlTiming,
    /// Index into [`Leg::CRAWL_SWING_ORDER`] of the current/next swing.
    order_index: usize,
    in_swing: bool,
    elapsed_s: f64,
    /// Duration of the current shift (the timing's, or longer when the body must move far).
    shift_s: f64,
}

impl CrawlGait {
    /// A gait that starts with the shift before LF's swing.
    pub fn new(timing: CrawlTiming) -> Self {
        CrawlGait {
            shift_s: timing.shift_s,
            timing,
            order_index: 0,
            in_swing: false,
            elapsed_s: 0.0,
        }
    }

    /// The timing.
    pub fn timing(&self) -> &CrawlTiming {
        &self.timing
    }

    /// Lengthens the current body shift to `duration_s` (never below the timing's shift), e.g.
    /// so that the body's peak speed stays bounded when it must move far. No effect in a swing.
    pub fn stretch_shift(&mut self, duration_s: f64) {
        if !self.in_swing && duration_s.is_finite() {
            self.shift_s = duration_s.max(self.timing.shift_s);
        }
    }

    /// The leg whose shift or swing is current.
    pub fn current_leg(&self) -> Leg {
        Leg::CRAWL_SWING_ORDER[self.order_index]
    }

    /// The phase now.
    pub fn phase(&self) -> GaitPhase {
        let leg = self.current_leg();
        if self.in_swing {
            GaitPhase::Swing {
                leg,
                progress: (self.elapsed_s / self.timing.swing_s).clamp(0.0, 1.0),
            }
        } else {
            GaitPhase::Shift {
                next_swing: leg,
                progress: (self.elapsed_s / self.shift_s).clamp(0.0, 1.0),
            }
        }
    }

    /// Seconds left in the current shift or swing.
    pub fn remaining_s(&self) -> f64 {
        let total = if self.in_swing {
            self.timing.swing_s
        } else {
            self.shift_s
        };
        (total - self.elapsed_s).max(0.0)
    }

    /// The planned stance of each leg at `t_ahead_s` from now (for the MPC horizon).
    pub fn stance_at(&self, t_ahead_s: f64) -> [bool; 4] {
        let mut probe = self.clone();
        probe.elapsed_s += t_ahead_s.max(0.0);
        probe.settle();
        probe.phase().stance()
    }

    /// Advances time by `dt_s`; returns true when a shift or swing ended during it.
    pub fn advance(&mut self, dt_s: f64) -> bool {
        self.elapsed_s += dt_s.max(0.0);
        self.settle()
    }

    /// Ends the current segment now (e.g. early touchdown); returns true if it moved on.
    pub fn finish_segment(&mut self) -> bool {
        self.elapsed_s = self.elapsed_s.max(if self.in_swing {
            self.timing.swing_s
        } else {
            self.shift_s
        });
        self.settle()
    }

    /// Holds the current segment at its start (the robot is standing, or a leg cannot lift).
    pub fn hold(&mut self) {
        self.elapsed_s = 0.0;
    }

    fn settle(&mut self) -> bool {
        let mut moved = false;
        loop {
            let total = if self.in_swing {
                self.timing.swing_s
            } else {
                self.shift_s
            };
            if self.elapsed_s < total || total <= 0.0 && moved {
                return moved;
            }
            self.elapsed_s -= total;
            moved = true;
            if self.in_swing {
                self.in_swing = false;
                self.shift_s = self.timing.shift_s;
                self.order_index = (self.order_index + 1) % Leg::CRAWL_SWING_ORDER.len();
            } else {
                self.in_swing = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gait_sequence_is_lf_rb_rf_lb_with_a_shift_before_each_swing() {
        let mut gait = CrawlGait::new(CrawlTiming::default());
        let mut swings = Vec::new();
        let mut last = gait.phase();
        let dt = 0.002;
        for _ in 0..((2.0 * 4.0 * 0.6) / dt) as usize {
            gait.advance(dt);
            let phase = gait.phase();
            if let (GaitPhase::Shift { .. }, GaitPhase::Swing { leg, .. }) = (last, phase) {
                swings.push(leg);
            }
            // Never two legs up at once.
            assert!(phase.stance().iter().filter(|s| !**s).count() <= 1);
            last = phase;
        }
        assert_eq!(
            swings[..8],
            [
                Leg::LF,
                Leg::RB,
                Leg::RF,
                Leg::LB,
                Leg::LF,
                Leg::RB,
                Leg::RF,
                Leg::LB
            ]
        );
    }

    #[test]
    fn stance_ahead_sees_the_coming_swing() {
        let gait = CrawlGait::new(CrawlTiming::default());
        assert_eq!(gait.stance_at(0.0), [true; 4]);
        assert_eq!(gait.stance_at(0.25), [false, true, true, true]);
        assert_eq!(
            gait.stance_at(0.25 + 0.35 + 0.25 + 0.1),
            [true, true, true, false]
        );
    }
}
