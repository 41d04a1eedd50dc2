//! The comparison of a replay with its recording, within the tolerances of
//! `tests/golden/README.md` ([`Tolerances`]); position error is the larger of |Δx| and |Δy|.

use super::replay::{ReplayResult, ReplayedInfo, VehicleSnapshot};
use crate::episode::{EpisodeFile, LaneRef, StepInfo};
use crate::road::network::{LaneIndex, RoadNetwork};
use std::fmt;

/// Comparison tolerances (README "Recommended for a conformance test").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// x, y (m). 1e-6.
    pub position_m: f64,
    /// Heading (rad). 1e-7.
    pub heading_rad: f64,
    /// Speed and target speed (m/s). 1e-7.
    pub speed_mps: f64,
    /// Steering and acceleration commands: absolute part. 1e-6.
    pub command_abs: f64,
    /// Steering and acceleration commands: relative part. 1e-9.
    pub command_rel: f64,
    /// Rewards and reward components. 1e-9.
    pub reward: f64,
    /// Normalised observations. 1e-6.
    pub observation_normalized: f64,
    /// Raw observations: absolute part (a float32 step near 100 m is 7.6e-6). 1e-5.
    pub observation_raw_abs: f64,
    /// Raw observations: relative part. 1e-6.
    pub observation_raw_rel: f64,
    /// env.time (s). 1e-9.
    pub time_s: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            position_m: 1e-6,
            heading_rad: 1e-7,
            speed_mps: 1e-7,
            command_abs: 1e-6,
            command_rel: 1e-9,
            reward: 1e-9,
            observation_normalized: 1e-6,
            observation_raw_abs: 1e-5,
            observation_raw_rel: 1e-6,
            time_s: 1e-9,
        }
    }
}

/// The first place where the replay left the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// Policy step (0-based), None for the reset.
    pub step: Option<usize>,
    /// Frame (1-based within the episode), None for step-level fields.
    pub frame: Option<u64>,
    /// Vehicle id, for vehicle fields.
    pub vehicle_id: Option<u32>,
    /// Field name (`x`, `lane`, `reward`, `obs[3][1]`, ...).
    pub field: String,
    /// Replayed vs recorded value.
    pub detail: String,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.frame, self.step) {
            (Some(frame), Some(step)) => write!(f, "frame {frame} (step {step})")?,
            (None, Some(step)) => write!(f, "step {step}")?,
            _ => write!(f, "reset")?,
        }
        if let Some(id) = self.vehicle_id {
            write!(f, " vehicle {id}")?;
        }
        write!(f, " field {}: {}", self.field, self.detail)
    }
}

/// Result of checking one episode file.
#[derive(Debug, Clone, PartialEq)]
pub struct ConformanceReport {
    /// File name (without directories).
    pub file: String,
    pub passed: bool,
    pub steps: usize,
    pub frames: usize,
    /// Largest |Δx|, |Δy| over every vehicle of every frame (m).
    pub max_position_error_m: f64,
    /// Largest heading difference (rad).
    pub max_heading_error_rad: f64,
    /// Largest speed difference (m/s).
    pub max_speed_error_mps: f64,
    /// Number of compared values out of tolerance.
    pub mismatches: usize,
    pub first_divergence: Option<Divergence>,
}

impl fmt::Display for ConformanceReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {} steps={} frames={} max_pos_err={:.3e} m max_heading_err={:.3e} rad max_speed_err={:.3e} m/s",
            self.file,
            if self.passed { "PASS" } else { "FAIL" },
            self.steps,
            self.frames,
            self.max_position_error_m,
            self.max_heading_error_rad,
            self.max_speed_error_mps
        )?;
        if let Some(d) = &self.first_divergence {
            write!(f, " mismatches={} first_divergence: {d}", self.mismatches)?;
        }
        Ok(())
    }
}

/// Accumulates errors and the first divergence.
struct Comparer<'a> {
    tol: Tolerances,
    network: &'a RoadNetwork,
    report: ConformanceReport,
    step: Option<usize>,
    frame: Option<u64>,
}

impl Comparer<'_> {
    fn diverge(&mut self, vehicle_id: Option<u32>, field: &str, detail: String) {
        self.report.mismatches += 1;
        if self.report.first_divergence.is_none() {
            self.report.first_divergence = Some(Divergence {
                step: self.step,
                frame: self.frame,
                vehicle_id,
                field: field.to_string(),
                detail,
            });
        }
    }

    fn close(
        &mut self,
        id: Option<u32>,
        field: &str,
        got: f64,
        want: f64,
        abs: f64,
        rel: f64,
    ) -> f64 {
        let err = (got - want).abs();
        let ok = err <= abs + rel * want.abs();
        if !ok || got.is_nan() {
            self.diverge(
                id,
                field,
                format!("got {got:e}, want {want:e} (|diff| {err:.3e})"),
            );
        }
        if err.is_nan() {
            f64::INFINITY
        } else {
            err
        }
    }

    fn exact<T: PartialEq + fmt::Debug>(&mut self, id: Option<u32>, field: &str, got: T, want: T) {
        if got != want {
            self.diverge(id, field, format!("got {got:?}, want {want:?}"));
        }
    }

    fn lane_name(&self, l: LaneIndex) -> LaneRef {
        LaneRef(
            self.network.node_name(l.from).to_string(),
            self.network.node_name(l.to).to_string(),
            l.id,
        )
    }

    fn lane(&mut self, id: Option<u32>, field: &str, got: LaneIndex, want: &LaneRef) {
        let got = self.lane_name(got);
        if &got != want {
            self.diverge(
                id,
                field,
                format!(
                    "got [{}, {}, {}], want [{}, {}, {}]",
                    got.0, got.1, got.2, want.0, want.1, want.2
                ),
            );
        }
    }

    fn observation(&mut self, got: &[f32], columns: usize, want: &[Vec<f64>], normalized: bool) {
        let rows = got.len().checked_div(columns).unwrap_or(0);
        if want.len() != rows || want.iter().any(|r| r.len() != columns) {
            self.diverge(
                None,
                "obs",
                format!("shape: got {rows}x{columns}, recorded {}x?", want.len()),
            );
            return;
        }
        let t = self.tol;
        for (r, row) in want.iter().enumerate() {
            for (c, &w) in row.iter().enumerate() {
                let g = f64::from(got[r * columns + c]);
                let field = format!("obs[{r}][{c}]");
                if normalized {
                    self.close(None, &field, g, w, t.observation_normalized, 0.0);
                } else {
                    let err = (g - w).abs();
                    if !(err <= t.observation_raw_abs || err <= t.observation_raw_rel * w.abs()) {
                        self.diverge(None, &field, format!("got {g:e}, want {w:e}"));
                    }
                }
            }
        }
    }

    fn info(&mut self, got: &ReplayedInfo, want: &StepInfo) {
        let t = self.tol;
        self.close(None, "info.speed", got.speed, want.speed, t.speed_mps, 0.0);
        self.exact(None, "info.crashed", got.crashed, want.crashed);
        let (g, w) = (&got.rewards, &want.rewards);
        self.close(
            None,
            "info.rewards.collision_reward",
            g.collision_reward,
            w.collision_reward,
            t.reward,
            0.0,
        );
        self.close(
            None,
            "info.rewards.high_speed_reward",
            g.high_speed_reward,
            w.high_speed_reward,
            t.reward,
            0.0,
        );
        self.close(
            None,
            "info.rewards.arrived_reward",
            g.arrived_reward,
            w.arrived_reward,
            t.reward,
            0.0,
        );
        self.close(
            None,
            "info.rewards.on_road_reward",
            g.on_road_reward,
            w.on_road_reward,
            t.reward,
            0.0,
        );
        self.exact(
            None,
            "info.agents_rewards.len",
            1,
            want.agents_rewards.len(),
        );
        if let Some(&w) = want.agents_rewards.first() {
            self.close(
                None,
                "info.agents_rewards[0]",
                got.agent_reward,
                w,
                t.reward,
                0.0,
            );
        }
        self.exact(
            None,
            "info.agents_terminated",
            vec![got.agent_terminated],
            want.agents_terminated.clone(),
        );
    }

    fn vehicle(&mut self, got: &VehicleSnapshot, want: &crate::episode::FrameVehicle) {
        let t = self.tol;
        let id = Some(want.id);
        let ex = self.close(id, "x", got.position.x, want.x, t.position_m, 0.0);
        let ey = self.close(id, "y", got.position.y, want.y, t.position_m, 0.0);
        let eh = self.close(id, "h", got.heading, want.h, t.heading_rad, 0.0);
        let ev = self.close(id, "v", got.speed, want.v, t.speed_mps, 0.0);
        let r = &mut self.report;
        r.max_position_error_m = r.max_position_error_m.max(ex).max(ey);
        r.max_heading_error_rad = r.max_heading_error_rad.max(eh);
        r.max_speed_error_mps = r.max_speed_error_mps.max(ev);
        self.lane(id, "lane", got.lane, &want.lane);
        self.exact(id, "crashed", got.crashed, want.crashed);
        self.exact(id, "yielding", got.yielding, want.yielding);
        self.close(id, "ts", got.target_speed, want.ts, t.speed_mps, 0.0);
        self.lane(id, "tl", got.target_lane, &want.tl);
        self.close(
            id,
            "steer",
            got.steering,
            want.steer,
            t.command_abs,
            t.command_rel,
        );
        self.close(
            id,
            "acc",
            got.acceleration,
            want.acc,
            t.command_abs,
            t.command_rel,
        );
        match (got.impact, want.impact) {
            (None, None) => {}
            (Some(g), Some([wx, wy])) => {
                self.close(id, "impact.x", g.x, wx, t.position_m, 0.0);
                self.close(id, "impact.y", g.y, wy, t.position_m, 0.0);
            }
            (g, w) => self.diverge(id, "impact", format!("got {g:?}, want {w:?}")),
        }
    }
}

/// Compare a replay with its recording.
pub fn compare(
    file: &EpisodeFile,
    replayed: &ReplayResult,
    file_name: &str,
    tol: Tolerances,
) -> ConformanceReport {
    let mut cmp = Comparer {
        tol,
        network: &replayed.network,
        report: ConformanceReport {
            file: file_name.to_string(),
            passed: false,
            steps: replayed.steps.len(),
            frames: replayed.steps.iter().map(|s| s.frames.len()).sum(),
            max_position_error_m: 0.0,
            max_heading_error_rad: 0.0,
            max_speed_error_mps: 0.0,
            mismatches: 0,
            first_divergence: None,
        },
        step: None,
        frame: None,
    };
    let normalized = file.config.observation.normalize;
    let columns = replayed.obs_columns;
    cmp.observation(
        &replayed.initial_observation,
        columns,
        &file.initial_observation,
        normalized,
    );
    if let Some(info) = &file.reset_info {
        cmp.info(&replayed.reset_info, info);
    }
    for (k, (got, want)) in replayed.steps.iter().zip(&file.steps).enumerate() {
        cmp.step = Some(k);
        cmp.frame = None;
        cmp.exact(
            None,
            "available_actions",
            got.available_actions.clone(),
            want.available_actions.clone(),
        );
        for (gf, wf) in got.frames.iter().zip(&want.frames) {
            cmp.frame = Some(wf.frame);
            cmp.exact(None, "frame", gf.frame, wf.frame);
            cmp.exact(None, "road_steps", gf.road_steps, wf.road_steps);
            cmp.exact(None, "regulation", gf.regulation, wf.regulation);
            let got_ids: Vec<u32> = gf.vehicles.iter().map(|v| v.id).collect();
            let want_ids: Vec<u32> = wf.vehicles.iter().map(|v| v.id).collect();
            cmp.exact(None, "vehicles (ids in road order)", &got_ids, &want_ids);
            for w in &wf.vehicles {
                if let Some(g) = gf.vehicles.iter().find(|g| g.id == w.id) {
                    cmp.vehicle(g, w);
                }
            }
        }
        cmp.frame = None;
        cmp.close(None, "time", got.time, want.time, tol.time_s, 0.0);
        cmp.close(None, "reward", got.reward, want.reward, tol.reward, 0.0);
        cmp.exact(None, "terminated", got.terminated, want.terminated);
        cmp.exact(None, "truncated", got.truncated, want.truncated);
        cmp.info(&got.info, &want.info);
        if want.info.action != Some(want.action) {
            cmp.diverge(
                None,
                "info.action",
                format!(
                    "recorded {:?}, step action {}",
                    want.info.action, want.action
                ),
            );
        }
        cmp.observation(&got.obs, columns, &want.obs, normalized);
        cmp.exact(
            None,
            "removed_after_step",
            got.removed.clone(),
            want.removed_after_step.clone(),
        );
    }
    let mut report = cmp.report;
    report.passed = report.first_divergence.is_none();
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_lines() {
        let mut r = ConformanceReport {
            file: "a.json".into(),
            passed: true,
            steps: 2,
            frames: 30,
            max_position_error_m: 1.5e-15,
            max_heading_error_rad: 0.0,
            max_speed_error_mps: 2e-16,
            mismatches: 0,
            first_divergence: None,
        };
        assert_eq!(
            r.to_string(),
            "a.json PASS steps=2 frames=30 max_pos_err=1.500e-15 m max_heading_err=0.000e0 rad max_speed_err=2.000e-16 m/s"
        );
        r.passed = false;
        r.mismatches = 3;
        r.first_divergence = Some(Divergence {
            step: Some(1),
            frame: Some(20),
            vehicle_id: Some(4),
            field: "x".into(),
            detail: "got 1e0, want 2e0 (|diff| 1.000e0)".into(),
        });
        let line = r.to_string();
        assert!(line.starts_with("a.json FAIL"), "{line}");
        assert!(line.ends_with("mismatches=3 first_divergence: frame 20 (step 1) vehicle 4 field x: got 1e0, want 2e0 (|diff| 1.000e0)"));
        let d = Divergence {
            step: None,
            frame: None,
            vehicle_id: None,
            field: "obs[0][1]".into(),
            detail: "d".into(),
        };
        assert_eq!(d.to_string(), "reset field obs[0][1]: d");
    }
}
