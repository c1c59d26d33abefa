//! Stair state machine (OnGround -> StartStairs -> OnStairs -> EndStairs -> OnGround) driven by
//! front and rear foothold-candidate counts and body pitch, plus the candidate counter.
//!
//! The paper: on flat ground the front and rear counts match; when they first differ the robot is
//! starting the stairs; the next change means it has reached the end. Counts are compared as
//! fractions of the cells in each search disc (`f = safe / cells`, front legs together, rear legs
//! together), which makes the thresholds independent of radius and resolution. At the start the
//! front discs are over risers and nosings (few safe cells) while the rear ones are on open
//! ground, so `f_front - f_rear` goes strongly negative; at the end it goes strongly positive.
//! This holds for climbing and descending alike.
//!
//! On the stairs themselves the difference is not a reliable "match": with hips 0.4 m apart and
//! 0.2 m treads the two discs sit at different phases of the step pattern and the difference
//! swings by +-0.25 as the robot walks. So "all legs on the stairs" is "the rear discs are broken
//! too" (`f_rear < broken_fraction`) with the body pitched, and "past the end" is "the front
//! discs are open" (`f_front >= open_fraction`) with a strongly positive difference; body pitch
//! also separates a one-off obstacle on level ground (abort back to OnGround) from stairs.
//!
//! Against chatter: thresholds with gaps between them (hysteresis), a transition needs its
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
    /// `|f_front - f_rear|` above which front and rear "differ" (fractions as in the module
    /// docs). Default 0.3.
    pub enter_difference: f64,
    /// `|f_front - f_rear|` below which they "match" again; below `enter_difference`.
    /// Default 0.15.
    pub exit_difference: f64,
    /// A side whose fraction is at least this is on open ground. Default 0.8.
    pub open_fraction: f64,
    /// A side whose fraction is below this is over steps; below `open_fraction`. Default 0.6.
    pub broken_fraction: f64,
    /// Consecutive updates a condition must hold before the state changes. Default 3
    /// (about 40 ms at 80 Hz).
    pub confirm_updates: u32,
    /// |body pitch| from which the robot counts as pitched onto stairs, rad.
    /// Default 0.087 (5 degrees).
    pub min_stairs_pitch_rad: f64,
    /// |body pitch| below which the robot counts as level, rad; at most `min_stairs_pitch_rad`.
    /// Default 0.052 (3 degrees).
    pub max_ground_pitch_rad: f64,
}

impl Default for StairStateMachineConfig {
    fn default() -> Self {
        Self {
            enter_difference: 0.3,
            exit_difference: 0.15,
            open_fraction: 0.8,
            broken_fraction: 0.6,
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
        if !unit(self.enter_difference) {
            return Err(("enter_difference", "must be in (0, 1]"));
        }
        if !unit(self.exit_difference) || self.exit_difference >= self.enter_difference {
            return Err(("exit_difference", "must be in (0, enter_difference)"));
        }
        if !unit(self.open_fraction) {
            return Err(("open_fraction", "must be in (0, 1]"));
        }
        if !unit(self.broken_fraction) || self.broken_fraction >= self.open_fraction {
            return Err(("broken_fraction", "must be in (0, open_fraction)"));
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
    /// Foothold candidates (safe cells in the disc) per leg, order LF, RF, LB, RB.
    pub candidates: [u32; 4],
    /// Cells in each leg's disc that lie on the map (the most candidates it could have).
    pub disc_cells: [u32; 4],
    /// Body pitch, rad (sign ignored: climbing and descending alike).
    pub body_pitch_rad: f64,
}

fn fraction(safe: u32, cells: u32) -> f64 {
    if cells > 0 {
        f64::from(safe) / f64::from(cells)
    } else {
        0.0
    }
}

impl StairMachineInput {
    /// Front legs' (LF + RF) candidates over their disc cells, in [0, 1]; 0 with no cells.
    pub fn front_fraction(&self) -> f64 {
        let c = &self.candidates;
        let d = &self.disc_cells;
        fraction(c[0].saturating_add(c[1]), d[0].saturating_add(d[1]))
    }

    /// Rear legs' (LB + RB) candidates over their disc cells, in [0, 1]; 0 with no cells.
    pub fn rear_fraction(&self) -> f64 {
        let c = &self.candidates;
        let d = &self.disc_cells;
        fraction(c[2].saturating_add(c[3]), d[2].saturating_add(d[3]))
    }

    /// `f_front - f_rear`, in [-1, 1].
    pub fn difference(&self) -> f64 {
        self.front_fraction() - self.rear_fraction()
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
        let difference = input.difference();
        let (front, rear) = (input.front_fraction(), input.rear_fraction());
        let pitch = input.body_pitch_rad.abs();
        let level = pitch < c.max_ground_pitch_rad;
        match self.state {
            StairState::OnGround => {
                (difference < -c.enter_difference).then_some(StairState::StartStairs)
            }
            StairState::StartStairs
                if rear < c.broken_fraction && pitch >= c.min_stairs_pitch_rad =>
            {
                Some(StairState::OnStairs)
            }
            // A one-off obstacle: both sides open again and the body level.
            StairState::StartStairs
                if difference.abs() < c.exit_difference && front >= c.open_fraction && level =>
            {
                Some(StairState::OnGround)
            }
            StairState::StartStairs => None,
            StairState::OnStairs => (difference > c.enter_difference && front >= c.open_fraction)
                .then_some(StairState::EndStairs),
            StairState::EndStairs if rear >= c.open_fraction && level => Some(StairState::OnGround),
            // A landing between flights: the front legs meet the next flight.
            StairState::EndStairs => {
                (difference < -c.enter_difference).then_some(StairState::StartStairs)
            }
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

/// Foothold candidates per leg, order LF, RF, LB, RB.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FootholdCandidates {
    /// Safe cells in each disc.
    pub safe: [u32; 4],
    /// Cells in each disc that lie on the map.
    pub disc_cells: [u32; 4],
}

/// Counts the safe cells whose centre lies within `radius_m` of each shoulder's x, y (grid frame,
/// order LF, RF, LB, RB): the foothold search candidates of the paper; also the disc's cells on
/// the map. Cells off the map count as neither. `safe` has `geometry.cells()` entries.
pub fn count_foothold_candidates(
    geometry: &GridGeometry,
    safe: &[bool],
    shoulders_in_grid_m: &[[f64; 2]; 4],
    radius_m: f64,
) -> FootholdCandidates {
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
    let mut out = FootholdCandidates::default();
    for (leg, &[sx, sy]) in shoulders_in_grid_m.iter().enumerate() {
        for row in cell_range(sx, half[0], geometry.rows) {
            for col in cell_range(sy, half[1], geometry.cols) {
                let [x, y] = geometry.cell_centre_m(row, col);
                let d_sq = (x - sx) * (x - sx) + (y - sy) * (y - sy);
                if d_sq <= radius_sq {
                    out.disc_cells[leg] += 1;
                    out.safe[leg] += u32::from(safe[geometry.index(row, col)]);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Per-leg candidates out of 35 disc cells each.
    fn input(front_each: u32, rear_each: u32, pitch_deg: f64) -> StairMachineInput {
        StairMachineInput {
            candidates: [front_each, front_each, rear_each, rear_each],
            disc_cells: [35; 4],
            body_pitch_rad: pitch_deg.to_radians(),
        }
    }

    /// Counts of a robot approaching, climbing and leaving a staircase (per leg: 35 candidates on
    /// open ground, 9..18 over treads, swinging with the step phase as measured by the pipeline
    /// walking up Stairs II), with a deterministic wobble of +-2 on the front counts.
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
            let phase = [(16, 16), (12, 10), (17, 9), (11, 17), (10, 18)][k % 5];
            push(phase.0, phase.1, 36.9, k); // all legs on the stairs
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
        // Difference alternating just beyond and just within -enter_difference (-0.3):
        // (24 - 35) / 35 = -0.314, (25 - 35) / 35 = -0.286.
        let mut script = Vec::new();
        for k in 0..200 {
            let front = if k % 2 == 0 { 24 } else { 25 };
            script.push(input(front, 35, 0.0));
        }
        // Never confirmed: the condition never holds 3 updates in a row.
        assert_eq!(run(&script), [StairState::OnGround]);
    }

    #[test]
    fn counts_hovering_between_the_thresholds_do_not_chatter() {
        // Enter StartStairs, then hover with the rear fraction around 0.7 (between broken 0.6
        // and open 0.8) and the front near it: neither OnStairs nor OnGround.
        let mut script: Vec<_> = (0..5).map(|_| input(10, 35, 10.0)).collect();
        for k in 0..200 {
            let rear = if k % 3 == 0 { 22 } else { 27 };
            script.push(input(25, rear, if k % 2 == 0 { 2.0 } else { 10.0 }));
        }
        assert_eq!(
            run(&script),
            [StairState::OnGround, StairState::StartStairs]
        );
    }

    #[test]
    fn a_one_off_obstacle_on_level_ground_returns_to_on_ground() {
        let mut script: Vec<_> = (0..5).map(|_| input(15, 35, 0.0)).collect();
        script.extend((0..5).map(|_| input(35, 35, 0.0)));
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
        let nothing = StairMachineInput::default();
        assert_eq!(nothing.difference(), 0.0);
        let script: Vec<_> = (0..10).map(|_| input(0, 0, 30.0)).collect();
        assert_eq!(run(&script), [StairState::OnGround]);
    }

    #[test]
    fn default_config_passes_its_own_check() {
        assert_eq!(StairStateMachineConfig::default().check(), Ok(()));
        let bad = StairStateMachineConfig {
            exit_difference: 0.5,
            ..StairStateMachineConfig::default()
        };
        assert_eq!(bad.check().map_err(|e| e.0), Err("exit_difference"));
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
        assert_eq!(counts.safe, [expected; 4]);
        assert_eq!(counts.disc_cells, [expected; 4]);
        let none_safe = vec![false; g.cells()];
        let counts = count_foothold_candidates(&g, &none_safe, &shoulders, 0.1);
        assert_eq!((counts.safe, counts.disc_cells), ([0; 4], [expected; 4]));
        // Off the map: nothing.
        let off = [[5.0, 0.0]; 4];
        assert_eq!(
            count_foothold_candidates(&g, &safe, &off, 0.1),
            FootholdCandidates::default()
        );
        let nan = [[f64::NAN, 0.0]; 4];
        assert_eq!(
            count_foothold_candidates(&g, &safe, &nan, 0.1),
            FootholdCandidates::default()
        );
    }
}
