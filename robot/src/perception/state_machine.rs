//! Stair state machine (OnGround -> StartStairs -> OnStairs -> EndStairs -> OnGround) driven by
//! front and rear foothold-candidate counts and body pitch, plus the candidate counter.
//!
//! The paper: on flat ground the front and rear counts match; when they first differ the robot is
//! starting the stairs; the next change means it has reached the end. We use the signed ratio
//! `(front - rear) / max(front, rear)`: at the start the front legs are over risers and nosings
//! (few safe cells) while the rear legs are on open ground, so the ratio goes negative; at the end
//! the front legs reach the open landing while the rear legs are still on treads, so it goes
//! positive. This holds for climbing and descending alike. Body pitch separates "the counts match
//! again because all legs are on the stairs" (pitched) from "it was a one-off obstacle" (level).
//!
//! Against chatter: enter and exit thresholds differ (hysteresis), a transition needs its
//! condition on `confirm_updates` consecutive updates, and the two pitch thresholds leave a band in
//! which neither pitch-gated transition fires.

use super::heightmap::GridGeometry;

/// Where the robot is relative to a staircase.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum StairState {
    /// No stairs under the robot.
    #[default]
    OnGround,
    /// Front legs on the stairs, rear legs not yet.
    StartStairs,
    /// All legs on the stairs.
    OnStairs,
    /// Front legs past the stairs, rear legs still on them.
    EndStairs,
}

/// Thresholds of the stair state machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StairStateMachineConfig {
    /// |ratio| above which front and rear counts "differ" (ratio defined in the module docs).
    /// Default 0.3.
    pub enter_ratio: f64,
    /// |ratio| below which they "match" again; below `enter_ratio` for hysteresis. Default 0.15.
    pub exit_ratio: f64,
    /// Consecutive updates a condition must hold before the state changes. Default 3
    /// (about 40 ms at 80 Hz).
    pub confirm_updates: u32,
    /// |body pitch| from which matching counts mean "all legs on the stairs", rad.
    /// Default 0.087 (5 degrees).
    pub min_stairs_pitch_rad: f64,
    /// |body pitch| below which matching counts mean "on level ground", rad; at most
    /// `min_stairs_pitch_rad`. Default 0.052 (3 degrees).
    pub max_ground_pitch_rad: f64,
}

impl Default for StairStateMachineConfig {
    fn default() -> Self {
        Self {
            enter_ratio: 0.3,
            exit_ratio: 0.15,
            confirm_updates: 3,
            min_stairs_pitch_rad: 5.0f64.to_radians(),
            max_ground_pitch_rad: 3.0f64.to_radians(),
        }
    }
}

impl StairStateMachineConfig {
    /// Checks ranges and orderings; returns the offending field name and the reason.
    pub fn check(&self) -> Result<(), (&'static str, &'static str)> {
        let unit = |v: f64| v.is_finite() && v > 0.0 && v <= 1.0;
        if !unit(self.enter_ratio) {
            return Err(("enter_ratio", "must be in (0, 1]"));
        }
        if !unit(self.exit_ratio) || self.exit_ratio >= self.enter_ratio {
            return Err(("exit_ratio", "must be in (0, enter_ratio)"));
        }
        if self.confirm_updates == 0 {
            return Err(("confirm_updates", "must be at least 1"));
        }
        let angle = |v: f64| v.is_finite() && (0.0..std::f64::consts::FRAC_PI_2).contains(&v);
        if !angle(self.min_stairs_pitch_rad) {
            return Err(("min_stairs_pitch_rad", "must be in [0, pi/2)"));
        }
        if !angle(self.max_ground_pitch_rad)
            || self.max_ground_pitch_rad > self.min_stairs_pitch_rad
        {
            return Err((
                "max_ground_pitch_rad",
                "must be in [0, min_stairs_pitch_rad]",
            ));
        }
        Ok(())
    }
}

/// One update's inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StairMachineInput {
    /// Foothold candidates per leg, order LF, RF, LB, RB.
    pub candidates: [u32; 4],
    /// Body pitch, rad (sign ignored: climbing and descending alike).
    pub body_pitch_rad: f64,
}

impl StairMachineInput {
    /// Front (LF + RF) candidate count.
    pub fn front(&self) -> u32 {
        self.candidates[0].saturating_add(self.candidates[1])
    }

    /// Rear (LB + RB) candidate count.
    pub fn rear(&self) -> u32 {
        self.candidates[2].saturating_add(self.candidates[3])
    }

    /// `(front - rear) / max(front, rear)` in [-1, 1]; 0 when both are 0.
    pub fn ratio(&self) -> f64 {
        let (front, rear) = (f64::from(self.front()), f64::from(self.rear()));
        let larger = front.max(rear);
        if larger > 0.0 {
            (front - rear) / larger
        } else {
            0.0
        }
    }
}

/// The stair state machine; holds only its state and a debounce counter.
#[derive(Clone, Debug)]
pub struct StairStateMachine {
    config: StairStateMachineConfig,
    state: StairState,
    pending: Option<StairState>,
    pending_updates: u32,
}

impl StairStateMachine {
    /// A machine in [`StairState::OnGround`]. The config should have passed
    /// [`StairStateMachineConfig::check`] (the perception config does this).
    pub fn new(config: StairStateMachineConfig) -> Self {
        Self {
            config,
            state: StairState::OnGround,
            pending: None,
            pending_updates: 0,
        }
    }

    /// Current state.
    pub fn state(&self) -> StairState {
        self.state
    }

    /// Back to [`StairState::OnGround`] (e.g. after a relocalisation).
    pub fn reset(&mut self) {
        self.state = StairState::OnGround;
        self.pending = None;
        self.pending_updates = 0;
    }

    /// The state this input argues for, if different from the current one.
    fn proposal(&self, input: &StairMachineInput) -> Option<StairState> {
        let c = &self.config;
        let ratio = input.ratio();
        let pitch = input.body_pitch_rad.abs();
        let matching = ratio.abs() < c.exit_ratio;
        match self.state {
            StairState::OnGround => (ratio < -c.enter_ratio).then_some(StairState::StartStairs),
            StairState::StartStairs if matching && pitch >= c.min_stairs_pitch_rad => {
                Some(StairState::OnStairs)
            }
            StairState::StartStairs if matching && pitch < c.max_ground_pitch_rad => {
                Some(StairState::OnGround)
            }
            StairState::StartStairs => None,
            StairState::OnStairs => (ratio > c.enter_ratio).then_some(StairState::EndStairs),
            StairState::EndStairs if matching && pitch < c.max_ground_pitch_rad => {
                Some(StairState::OnGround)
            }
            // A landing between flights: the front legs meet the next flight.
            StairState::EndStairs => (ratio < -c.enter_ratio).then_some(StairState::StartStairs),
        }
    }

    /// Feeds one update and returns the (possibly new) state.
    pub fn step(&mut self, input: &StairMachineInput) -> StairState {
        match self.proposal(input) {
            Some(next) => {
                if self.pending == Some(next) {
                    self.pending_updates += 1;
                } else {
                    self.pending = Some(next);
                    self.pending_updates = 1;
                }
                if self.pending_updates >= self.config.confirm_updates {
                    self.state = next;
                    self.pending = None;
                    self.pending_updates = 0;
                }
            }
            None => {
                self.pending = None;
                self.pending_updates = 0;
            }
        }
        self.state
    }
}

/// Counts safe cells whose centre lies within `radius_m` of each shoulder's x, y (grid frame,
/// order LF, RF, LB, RB): the foothold search candidates of the paper. Cells off the map count as
/// not safe. `safe` has `geometry.cells()` entries.
pub fn count_foothold_candidates(
    geometry: &GridGeometry,
    safe: &[bool],
    shoulders_in_grid_m: &[[f64; 2]; 4],
    radius_m: f64,
) -> [u32; 4] {
    let res = geometry.resolution_m;
    let radius_sq = radius_m * radius_m;
    let half = [0.5 * geometry.length_x_m(), 0.5 * geometry.length_y_m()];
    let cell_range = |centre: f64, half_len: f64, n: usize| {
        let lo = ((centre - radius_m + half_len) / res).floor().max(0.0);
        let hi = ((centre + radius_m + half_len) / res)
            .floor()
            .min(n as f64 - 1.0);
        // Written so that NaN gives an empty range.
        if lo <= hi {
            lo as usize..hi as usize + 1
        } else {
            0..0
        }
    };
    shoulders_in_grid_m.map(|[sx, sy]| {
        let mut count = 0u32;
        for row in cell_range(sx, half[0], geometry.rows) {
            for col in cell_range(sy, half[1], geometry.cols) {
                let [x, y] = geometry.cell_centre_m(row, col);
                let d_sq = (x - sx) * (x - sx) + (y - sy) * (y - sy);
                if d_sq <= radius_sq && safe[geometry.index(row, col)] {
                    count += 1;
                }
            }
        }
        count
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(front_each: u32, rear_each: u32, pitch_deg: f64) -> StairMachineInput {
        StairMachineInput {
            candidates: [front_each, front_each, rear_each, rear_each],
            body_pitch_rad: pitch_deg.to_radians(),
        }
    }

    /// Counts of a robot approaching, climbing and leaving a staircase (per leg: ~35 candidates
    /// on open ground, ~18 over treads), with a deterministic wobble of +-2 on the front counts.
    fn climb_script() -> Vec<StairMachineInput> {
        let wobble = |k: usize| [0i32, 1, -1, 2, -2, 1, 0, -1][k % 8];
        let mut script = Vec::new();
        let mut push = |front: i32, rear: i32, pitch_deg: f64, k: usize| {
            script.push(input((front + wobble(k)) as u32, rear as u32, pitch_deg));
        };
        for k in 0..20 {
            push(35, 35, 0.0, k); // approaching on flat ground
        }
        for k in 0..20 {
            push(18, 35, 20.0 * k as f64 / 20.0, k); // front legs on the first steps
        }
        for k in 0..30 {
            push(18, 18, 36.9, k); // all legs on the stairs
        }
        for k in 0..15 {
            push(35, 18, 36.9 * (1.0 - k as f64 / 15.0), k); // front legs on the landing
        }
        for k in 0..20 {
            push(35, 35, 0.0, k); // all legs on the landing
        }
        script
    }

    fn run(script: &[StairMachineInput]) -> Vec<StairState> {
        let mut machine = StairStateMachine::new(StairStateMachineConfig::default());
        let mut visited = vec![machine.state()];
        for i in script {
            let s = machine.step(i);
            if visited.last() != Some(&s) {
                visited.push(s);
            }
        }
        visited
    }

    #[test]
    fn climbing_a_staircase_walks_through_all_four_states_in_order() {
        assert_eq!(
            run(&climb_script()),
            [
                StairState::OnGround,
                StairState::StartStairs,
                StairState::OnStairs,
                StairState::EndStairs,
                StairState::OnGround,
            ]
        );
    }

    #[test]
    fn counts_hovering_at_the_enter_threshold_do_not_chatter() {
        // Ratio alternating just above and below -enter_ratio (-0.3): 0.29 / 0.31 difference.
        let mut script = Vec::new();
        for k in 0..200 {
            let rear = 100;
            let front = if k % 2 == 0 { 69 } else { 71 };
            script.push(input(front, rear, 0.0));
        }
        // Never confirmed: the condition never holds 3 updates in a row.
        assert_eq!(run(&script), [StairState::OnGround]);
    }

    #[test]
    fn counts_hovering_between_the_thresholds_do_not_chatter() {
        // Enter StartStairs, then hover at ratio ~0.2 (between exit 0.15 and enter 0.3): stays.
        let mut script: Vec<_> = (0..5).map(|_| input(20, 40, 10.0)).collect();
        for k in 0..200 {
            let front = if k % 3 == 0 { 31 } else { 33 };
            script.push(input(front, 40, 10.0));
        }
        assert_eq!(
            run(&script),
            [StairState::OnGround, StairState::StartStairs]
        );
    }

    #[test]
    fn a_one_off_obstacle_on_level_ground_returns_to_on_ground() {
        let mut script: Vec<_> = (0..5).map(|_| input(20, 40, 0.0)).collect();
        script.extend((0..5).map(|_| input(40, 40, 0.0)));
        assert_eq!(
            run(&script),
            [
                StairState::OnGround,
                StairState::StartStairs,
                StairState::OnGround
            ]
        );
    }

    #[test]
    fn zero_candidates_everywhere_keeps_the_state() {
        assert_eq!(input(0, 0, 0.0).ratio(), 0.0);
        let script: Vec<_> = (0..10).map(|_| input(0, 0, 30.0)).collect();
        assert_eq!(run(&script), [StairState::OnGround]);
    }

    #[test]
    fn default_config_passes_its_own_check() {
        assert_eq!(StairStateMachineConfig::default().check(), Ok(()));
        let bad = StairStateMachineConfig {
            exit_ratio: 0.5,
            ..StairStateMachineConfig::default()
        };
        assert_eq!(bad.check().map_err(|e| e.0), Err("exit_ratio"));
    }

    #[test]
    fn candidates_are_the_safe_cells_within_the_radius() {
        let g = GridGeometry::from_lengths(1.0, 1.0, 0.03);
        let safe = vec![true; g.cells()];
        // Shoulders on cell centres (multiples of 3 cm on this grid).
        let shoulders = [[0.21, 0.09], [0.21, -0.09], [-0.21, 0.09], [-0.21, -0.09]];
        let counts = count_foothold_candidates(&g, &safe, &shoulders, 0.1);
        // Cell centres lie on a 3 cm lattice through each shoulder, so the
        // count is the number of lattice points in a disc of radius 0.1/0.03 = 3.33 cells: 37.
        let expected = (-3i32..=3)
            .flat_map(|a| (-3i32..=3).map(move |b| (a, b)))
            .filter(|(a, b)| f64::from(a * a + b * b) <= (0.1f64 / 0.03).powi(2))
            .count() as u32;
        assert_eq!(expected, 37);
        assert_eq!(counts, [expected; 4]);
        // Off the map: nothing.
        let off = [[5.0, 0.0]; 4];
        assert_eq!(count_foothold_candidates(&g, &safe, &off, 0.1), [0; 4]);
        let nan = [[f64::NAN, 0.0]; 4];
        assert_eq!(count_foothold_candidates(&g, &safe, &nan, 0.1), [0; 4]);
    }
}
