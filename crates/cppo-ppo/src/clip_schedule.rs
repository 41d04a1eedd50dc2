//! Schedules of the PPO clipping parameter ε (constant, linear decay, piecewise by stage).

use crate::config::ConfigError;
use serde::{Deserialize, Serialize};

/// Where training stands when ε is looked up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClipContext {
    /// Updates completed before this one.
    pub update: u64,
    /// Environment steps (over all copies) collected before this update.
    pub global_step: u64,
    /// Curriculum stage, 0-based.
    pub stage: usize,
    /// Environment steps collected in the current stage before this update.
    pub step_in_stage: u64,
}

/// Unit of a [`ClipSchedule::Linear`] horizon.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScheduleUnit {
    /// PPO updates.
    Updates,
    /// Environment steps.
    Steps,
}

/// One piece of a [`ClipSchedule::Piecewise`]: from `from_step_in_stage` steps into `stage`
/// (until the next piece), ε is `epsilon`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipPiece {
    /// Curriculum stage, 0-based.
    pub stage: usize,
    /// Environment steps into the stage at which this piece starts (default 0).
    #[serde(default)]
    pub from_step_in_stage: u64,
    /// Clipping parameter ε.
    pub epsilon: f32,
}

/// The clipping parameter ε as a function of training progress. In TOML:
/// `clip = { kind = "constant", epsilon = 0.2 }`,
/// `clip = { kind = "linear", start = 0.25, end = 0.15, over = 500, unit = "updates" }`,
/// `clip = { kind = "piecewise", pieces = [{ stage = 0, epsilon = 0.25 }, ...] }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ClipSchedule {
    /// ε fixed.
    Constant {
        /// Clipping parameter.
        epsilon: f32,
    },
    /// ε moves linearly from `start` to `end` over `over` units, then stays at `end`.
    Linear {
        /// ε at the start.
        start: f32,
        /// ε after the horizon.
        end: f32,
        /// Horizon length in `unit`s.
        over: u64,
        /// Unit of the horizon.
        unit: ScheduleUnit,
    },
    /// ε by curriculum stage and steps into the stage: the last piece whose
    /// `(stage, from_step_in_stage)` is not after the context's applies (the first piece
    /// applies before any). Pieces must be sorted by `(stage, from_step_in_stage)`.
    Piecewise {
        /// The pieces, sorted.
        pieces: Vec<ClipPiece>,
    },
}

impl Default for ClipSchedule {
    /// Constant 0.2 (the PPO paper's and Stable-Baselines3's default).
    fn default() -> Self {
        ClipSchedule::Constant { epsilon: 0.2 }
    }
}

impl ClipSchedule {
    /// The CPPO paper's stage-decaying schedule: ε = 0.25 in stage 0, 0.2 in stage 1, and in
    /// stage 2 first 0.2 then 0.15 from `stage3_switch_step` steps into it.
    pub fn paper_stage_decaying(stage3_switch_step: u64) -> Self {
        ClipSchedule::Piecewise {
            pieces: vec![
                ClipPiece {
                    stage: 0,
                    from_step_in_stage: 0,
                    epsilon: 0.25,
                },
                ClipPiece {
                    stage: 1,
                    from_step_in_stage: 0,
                    epsilon: 0.2,
                },
                ClipPiece {
                    stage: 2,
                    from_step_in_stage: 0,
                    epsilon: 0.2,
                },
                ClipPiece {
                    stage: 2,
                    from_step_in_stage: stage3_switch_step,
                    epsilon: 0.15,
                },
            ],
        }
    }

    /// ε for the update about to run.
    pub fn epsilon(&self, ctx: &ClipContext) -> f32 {
        match self {
            ClipSchedule::Constant { epsilon } => *epsilon,
            ClipSchedule::Linear {
                start,
                end,
                over,
                unit,
            } => {
                let done = match unit {
                    ScheduleUnit::Updates => ctx.update,
                    ScheduleUnit::Steps => ctx.global_step,
                };
                if *over == 0 || done >= *over {
                    *end
                } else {
                    let frac = done as f64 / *over as f64;
                    (*start as f64 + (*end as f64 - *start as f64) * frac) as f32
                }
            }
            ClipSchedule::Piecewise { pieces } => {
                let key = (ctx.stage, ctx.step_in_stage);
                pieces
                    .iter()
                    .rev()
                    .find(|p| (p.stage, p.from_step_in_stage) <= key)
                    .or(pieces.first())
                    .map_or(ClipSchedule::default_epsilon(), |p| p.epsilon)
            }
        }
    }

    fn default_epsilon() -> f32 {
        0.2
    }

    /// Checks every ε is in (0, 1) and pieces are non-empty and sorted; `field` prefixes the
    /// error's field name (e.g. `"clip"`).
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        let check = |name: String, eps: f32| {
            if eps.is_finite() && eps > 0.0 && eps < 1.0 {
                Ok(())
            } else {
                Err(ConfigError::new(
                    name,
                    format!("a clipping ε in (0, 1), got {eps}"),
                ))
            }
        };
        match self {
            ClipSchedule::Constant { epsilon } => check(format!("{field}.epsilon"), *epsilon),
            ClipSchedule::Linear { start, end, .. } => {
                check(format!("{field}.start"), *start)?;
                check(format!("{field}.end"), *end)
            }
            ClipSchedule::Piecewise { pieces } => {
                if pieces.is_empty() {
                    return Err(ConfigError::new(
                        format!("{field}.pieces"),
                        "at least one piece".to_string(),
                    ));
                }
                for (i, p) in pieces.iter().enumerate() {
                    check(format!("{field}.pieces[{i}].epsilon"), p.epsilon)?;
                    if i > 0 {
                        let prev = &pieces[i - 1];
                        if (prev.stage, prev.from_step_in_stage) >= (p.stage, p.from_step_in_stage)
                        {
                            return Err(ConfigError::new(
                                format!("{field}.pieces[{i}]"),
                                "pieces sorted strictly by (stage, from_step_in_stage)".to_string(),
                            ));
                        }
                    }
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ctx(update: u64, global_step: u64, stage: usize, step_in_stage: u64) -> ClipContext {
        ClipContext {
            update,
            global_step,
            stage,
            step_in_stage,
        }
    }

    #[test]
    fn paper_schedule_decays_by_stage_and_within_stage_three() {
        let s = ClipSchedule::paper_stage_decaying(10_000);
        s.validate("clip").unwrap();
        assert_eq!(s.epsilon(&ctx(0, 0, 0, 0)), 0.25);
        assert_eq!(s.epsilon(&ctx(9, 900, 0, 900)), 0.25);
        assert_eq!(s.epsilon(&ctx(10, 1000, 1, 0)), 0.2);
        assert_eq!(s.epsilon(&ctx(20, 2000, 2, 9_999)), 0.2);
        assert_eq!(s.epsilon(&ctx(30, 3000, 2, 10_000)), 0.15);
        assert_eq!(s.epsilon(&ctx(30, 3000, 7, 0)), 0.15);
    }

    #[test]
    fn linear_interpolates_then_holds() {
        let s = ClipSchedule::Linear {
            start: 0.3,
            end: 0.1,
            over: 100,
            unit: ScheduleUnit::Updates,
        };
        assert_eq!(s.epsilon(&ctx(0, 0, 0, 0)), 0.3);
        assert!((s.epsilon(&ctx(50, 0, 0, 0)) - 0.2).abs() < 1e-6);
        assert_eq!(s.epsilon(&ctx(500, 0, 0, 0)), 0.1);
        let s = ClipSchedule::Linear {
            start: 0.3,
            end: 0.1,
            over: 1000,
            unit: ScheduleUnit::Steps,
        };
        assert!((s.epsilon(&ctx(0, 250, 0, 0)) - 0.25).abs() < 1e-6);
    }

    #[test]
    fn validation_names_the_field() {
        let e = ClipSchedule::Constant { epsilon: 1.5 }
            .validate("clip")
            .unwrap_err();
        assert_eq!(e.field, "clip.epsilon");
        let s = ClipSchedule::Piecewise {
            pieces: vec![
                ClipPiece {
                    stage: 1,
                    from_step_in_stage: 0,
                    epsilon: 0.2,
                },
                ClipPiece {
                    stage: 0,
                    from_step_in_stage: 0,
                    epsilon: 0.2,
                },
            ],
        };
        assert_eq!(s.validate("clip").unwrap_err().field, "clip.pieces[1]");
        let s = ClipSchedule::Piecewise { pieces: vec![] };
        assert_eq!(s.validate("clip").unwrap_err().field, "clip.pieces");
    }

    #[test]
    fn parses_from_toml() {
        #[derive(Deserialize)]
        struct W {
            clip: ClipSchedule,
        }
        let w: W = toml::from_str(
            "clip = { kind = \"piecewise\", pieces = [{ stage = 0, epsilon = 0.25 }, \
             { stage = 2, from_step_in_stage = 5, epsilon = 0.15 }] }",
        )
        .unwrap();
        assert_eq!(w.clip.epsilon(&ctx(0, 0, 2, 5)), 0.15);
        assert_eq!(w.clip.epsilon(&ctx(0, 0, 1, 5)), 0.25);
    }

    proptest! {
        #[test]
        fn linear_stays_between_its_ends(start in 0.01f32..0.99, end in 0.01f32..0.99,
                                         over in 0u64..1000, done in 0u64..3000) {
            let s = ClipSchedule::Linear { start, end, over, unit: ScheduleUnit::Updates };
            let e = s.epsilon(&ctx(done, 0, 0, 0));
            prop_assert!(e >= start.min(end) - 1e-6 && e <= start.max(end) + 1e-6);
        }

        #[test]
        fn piecewise_is_monotone_in_progress_for_decaying_pieces(stage in 0usize..4, step in 0u64..50_000) {
            let s = ClipSchedule::paper_stage_decaying(10_000);
            let now = s.epsilon(&ctx(0, 0, stage, step));
            let later = s.epsilon(&ctx(0, 0, stage, step + 1));
            let next_stage = s.epsilon(&ctx(0, 0, stage + 1, 0));
            prop_assert!(later <= now && next_stage <= now);
        }
    }
}
