//! `ContinuousAction.get_action` and `DiscreteAction`'s action table (`dynamical: False`):
//! an agent's action in [−1, 1] per axis becomes the acceleration and steering a plain
//! commanded `Vehicle` holds until the next decision.
//!
//! highway-env maps with `utils.lmap(v, [-1, 1], range)`. Where `v` is a numpy float32 (a
//! float32 array from `action_space.sample()`, or `DiscreteAction`'s float32 `linspace`),
//! numpy does that arithmetic in float32 (NEP 50: the Python numbers of the range are cast to
//! float32), so the command is a float32 value; `clip_actions` then turns it into a Python
//! float. [`ContinuousActionConfig::command`] reproduces both precisions.

use crate::vehicle::LowLevelAction;
use serde::{Deserialize, Serialize};

/// `ContinuousAction.ACCELERATION_RANGE` (m/s²).
pub const ACCELERATION_RANGE_MPS2: [f64; 2] = [-5.0, 5.0];
/// `ContinuousAction.STEERING_RANGE` = ±π/4 (rad).
pub const STEERING_RANGE_RAD: [f64; 2] = [-std::f64::consts::PI / 4.0, std::f64::consts::PI / 4.0];
/// `DiscreteAction`'s default grid: values per axis.
pub const DEFAULT_ACTIONS_PER_AXIS: usize = 3;
/// Largest accepted `actions_per_axis` (the table holds its square).
pub const MAX_ACTIONS_PER_AXIS: usize = 1024;

/// `ContinuousAction`'s keyword arguments (`dynamical: False`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContinuousActionConfig {
    /// Accelerations at −1 and +1 (m/s²). [−5, 5].
    pub acceleration_range_mps2: [f64; 2],
    /// Steering angles at −1 and +1 (rad). [−π/4, π/4].
    pub steering_range_rad: [f64; 2],
    /// With `Some`, the ego's speed guard (`MIN_SPEED`, `MAX_SPEED`, m/s) from the first
    /// action on; `None` keeps highway-env's ±40. `DiscreteAction` never sets it.
    pub speed_range_mps: Option<[f64; 2]>,
    /// Throttle axis. true.
    pub longitudinal: bool,
    /// Steering axis. true.
    pub lateral: bool,
    /// Clip the action to [−1, 1] before mapping. true.
    pub clip: bool,
}

impl Default for ContinuousActionConfig {
    fn default() -> Self {
        ContinuousActionConfig {
            acceleration_range_mps2: ACCELERATION_RANGE_MPS2,
            steering_range_rad: STEERING_RANGE_RAD,
            speed_range_mps: None,
            longitudinal: true,
            lateral: true,
            clip: true,
        }
    }
}

/// A [`ContinuousActionConfig`] value highway-env's classes would reject or mishandle: the
/// key, what is allowed, what was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: expected {expected}, got {got}")]
pub struct ActionConfigError {
    pub field: &'static str,
    pub expected: &'static str,
    pub got: String,
}

impl ContinuousActionConfig {
    /// Number of axes: 2 with throttle and steering, else 1.
    pub fn size(&self) -> usize {
        if self.longitudinal && self.lateral {
            2
        } else {
            1
        }
    }

    pub fn validate(&self) -> Result<(), ActionConfigError> {
        if !(self.longitudinal || self.lateral) {
            return Err(ActionConfigError {
                field: "longitudinal",
                expected: "longitudinal and/or lateral control",
                got: "neither".into(),
            });
        }
        let finite = |r: [f64; 2]| r.iter().all(|x| x.is_finite());
        for (field, range) in [
            ("acceleration_range", self.acceleration_range_mps2),
            ("steering_range", self.steering_range_rad),
        ] {
            if !finite(range) {
                return Err(ActionConfigError {
                    field,
                    expected: "two finite numbers [at -1, at +1]",
                    got: format!("{range:?}"),
                });
            }
        }
        if let Some(range) = self.speed_range_mps {
            if !(finite(range) && range[0] <= range[1]) {
                return Err(ActionConfigError {
                    field: "speed_range",
                    expected: "finite [min, max] speeds with min <= max, or null",
                    got: format!("{range:?}"),
                });
            }
        }
        Ok(())
    }

    /// `get_action(action)`: the command for one action of [`Self::size`] values.
    /// `float32` says the values are numpy float32 (they must then be float32-representable,
    /// as the f64 of an f32 is), which makes the mapping float32 arithmetic.
    pub fn command(&self, action: &[f64], float32: bool) -> LowLevelAction {
        let axis = |k: usize| {
            let v = action.get(k).copied().unwrap_or(0.0);
            if self.clip {
                v.clamp(-1.0, 1.0)
            } else {
                v
            }
        };
        let map = |v: f64, range: [f64; 2]| {
            if float32 {
                f64::from(lmap_unit_f32(v as f32, range))
            } else {
                lmap_unit(v, range)
            }
        };
        let (acceleration, steering) = match (self.longitudinal, self.lateral) {
            (true, true) => (
                map(axis(0), self.acceleration_range_mps2),
                map(axis(1), self.steering_range_rad),
            ),
            (true, false) => (map(axis(0), self.acceleration_range_mps2), 0.0),
            _ => (0.0, map(axis(0), self.steering_range_rad)),
        };
        LowLevelAction {
            steering_rad: steering,
            acceleration_mps2: acceleration,
        }
    }

    /// `DiscreteAction`'s table: action k plays `get_action(all_actions[k])`, where
    /// `all_actions = itertools.product(*linspace(low, high, n).T)` of the float32 box
    /// (the last axis varies fastest). `speed_range` does not apply (`DiscreteAction` does
    /// not pass it on).
    pub fn discrete_commands(&self, actions_per_axis: usize) -> Vec<LowLevelAction> {
        let axis = linspace_unit_f32(actions_per_axis);
        let n = axis.len();
        let size = self.size();
        let count = n.pow(size as u32);
        (0..count)
            .map(|k| {
                let values: Vec<f64> = if size == 2 {
                    vec![f64::from(axis[k / n]), f64::from(axis[k % n])]
                } else {
                    vec![f64::from(axis[k])]
                };
                self.command(&values, true)
            })
            .collect()
    }
}

/// `utils.lmap(v, [-1, 1], range)` in float64: `y0 + (v − (−1))·(y1 − y0) / 2`.
fn lmap_unit(v: f64, range: [f64; 2]) -> f64 {
    range[0] + (v - -1.0) * (range[1] - range[0]) / 2.0
}

/// `utils.lmap(v, [-1, 1], range)` for a numpy float32 `v`: the span `y1 − y0` is Python
/// arithmetic (f64), then every operation with `v` is float32.
fn lmap_unit_f32(v: f32, range: [f64; 2]) -> f32 {
    let span = (range[1] - range[0]) as f32;
    range[0] as f32 + (v - -1.0f32) * span / 2.0f32
}

/// numpy's `linspace(-1, 1, n)` of float32 bounds: `arange(n)·(2 / (n − 1)) + (−1)` in
/// float32, the last value set to 1; `[-1]` for n = 1 (numpy multiplies by the span
/// instead of dividing by n − 1 = 0).
fn linspace_unit_f32(n: usize) -> Vec<f32> {
    if n <= 1 {
        return vec![-1.0; n];
    }
    let step = 2.0f32 / (n - 1) as f32;
    let mut values: Vec<f32> = (0..n).map(|k| k as f32 * step + -1.0f32).collect();
    values[n - 1] = 1.0;
    values
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn float64_actions_map_linearly_onto_the_ranges() {
        let cfg = ContinuousActionConfig::default();
        let c = cfg.command(&[1.0, -1.0], false);
        assert_eq!(c.acceleration_mps2, 5.0);
        assert_eq!(c.steering_rad, -std::f64::consts::PI / 4.0);
        let c = cfg.command(&[0.5, 2.0], false);
        assert_eq!(c.acceleration_mps2, 2.5);
        assert_eq!(c.steering_rad, std::f64::consts::PI / 4.0, "clipped to +1");
        let unclipped = ContinuousActionConfig {
            clip: false,
            ..cfg.clone()
        };
        assert_eq!(
            unclipped.command(&[2.0, 0.0], false).acceleration_mps2,
            10.0
        );
    }

    #[test]
    fn float32_actions_are_mapped_in_float32() {
        let cfg = ContinuousActionConfig::default();
        let v = 0.3f32;
        let c = cfg.command(&[f64::from(v), f64::from(v)], true);
        // numpy: np.float32(-5) + (v + 1) * np.float32(10) / 2 and the same with π/2.
        let acc = -5.0f32 + (v + 1.0) * 10.0f32 / 2.0f32;
        let steer = (-std::f64::consts::PI / 4.0) as f32
            + (v + 1.0) * (std::f64::consts::PI / 2.0) as f32 / 2.0f32;
        assert_eq!(c.acceleration_mps2, f64::from(acc));
        assert_eq!(c.steering_rad, f64::from(steer));
        assert_ne!(
            c.steering_rad,
            cfg.command(&[f64::from(v), f64::from(v)], false)
                .steering_rad,
            "the two precisions differ here"
        );
    }

    #[test]
    fn one_axis_configs_leave_the_other_command_zero() {
        let long = ContinuousActionConfig {
            lateral: false,
            ..Default::default()
        };
        assert_eq!(long.size(), 1);
        let c = long.command(&[1.0], false);
        assert_eq!((c.acceleration_mps2, c.steering_rad), (5.0, 0.0));
        let lat = ContinuousActionConfig {
            longitudinal: false,
            ..Default::default()
        };
        let c = lat.command(&[1.0], false);
        assert_eq!(c.acceleration_mps2, 0.0);
        assert_eq!(c.steering_rad, std::f64::consts::PI / 4.0);
        let neither = ContinuousActionConfig {
            longitudinal: false,
            lateral: false,
            ..Default::default()
        };
        assert_eq!(neither.validate().unwrap_err().field, "longitudinal");
    }

    #[test]
    fn discrete_table_is_the_product_of_float32_linspaces() {
        let cfg = ContinuousActionConfig::default();
        let table = cfg.discrete_commands(3);
        assert_eq!(table.len(), 9);
        // itertools.product: acceleration outer, steering inner.
        assert_eq!(table[0].acceleration_mps2, -5.0);
        assert_eq!(
            table[0].steering_rad,
            f64::from((-std::f64::consts::PI / 4.0) as f32)
        );
        assert_eq!(table[1].acceleration_mps2, -5.0);
        assert_eq!(table[1].steering_rad, 0.0);
        assert_eq!(table[3].acceleration_mps2, 0.0);
        assert_eq!(table[8].acceleration_mps2, 5.0);
        assert_eq!(linspace_unit_f32(4)[1], 0.0f32 + 1.0 * (2.0f32 / 3.0) - 1.0);
        assert_eq!(linspace_unit_f32(4)[3], 1.0);
        assert_eq!(linspace_unit_f32(1), vec![-1.0]);
        let long = ContinuousActionConfig {
            lateral: false,
            ..Default::default()
        };
        assert_eq!(long.discrete_commands(5).len(), 5);
    }

    proptest! {
        #[test]
        fn clipped_commands_stay_in_their_ranges(a in -10.0f64..10.0, s in -10.0f64..10.0, f32_input: bool) {
            let cfg = ContinuousActionConfig::default();
            let (a, s) = if f32_input { (f64::from(a as f32), f64::from(s as f32)) } else { (a, s) };
            let c = cfg.command(&[a, s], f32_input);
            prop_assert!((-5.0..=5.0).contains(&c.acceleration_mps2));
            let limit = f64::from(std::f32::consts::FRAC_PI_4).max(std::f64::consts::FRAC_PI_4);
            prop_assert!(c.steering_rad.abs() <= limit);
        }
    }
}
