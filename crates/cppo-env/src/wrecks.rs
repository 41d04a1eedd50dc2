//! Wrecks: the time at which each vehicle of an episode first crashed, the towing of
//! surrounding vehicles' wrecks `traffic.tow_crashed_after_s` after their crash, and the count
//! of crashes among surrounding vehicles. Crash times are indexed by vehicle id, NaN while a
//! vehicle has not crashed.

use crate::scenario_world::EGO_ID;
use cppo_sim::vehicle::Vehicle;
use cppo_sim::world::World;

/// Notes `time_s` (the frame's time) as the crash time of every crashed vehicle that had not
/// crashed before.
pub(crate) fn record_crashes(crash_time_s: &mut [f64], vehicles: &[Vehicle], time_s: f64) {
    for v in vehicles.iter().filter(|v| v.crashed) {
        if let Some(t) = crash_time_s.get_mut(v.id as usize) {
            if t.is_nan() {
                *t = time_s;
            }
        }
    }
}

/// Removes from `world` the surrounding vehicles that crashed at least `after_s` ago (the ego
/// is never removed: its crash ends the episode), pushing their ids to `removed`; `inf` keeps
/// every wreck.
pub(crate) fn tow_wrecks(
    world: &mut World,
    crash_time_s: &[f64],
    after_s: f64,
    removed: &mut Vec<u32>,
) {
    if !after_s.is_finite() {
        return;
    }
    // Frame times are sums of 1/15 s; the tolerance keeps "3 s after" from missing by an ulp.
    let due_before_s = world.clock.time_s - after_s + 1e-9;
    world.vehicles.retain(|v| {
        let towed = v.id != EGO_ID
            && crash_time_s
                .get(v.id as usize)
                .is_some_and(|&t| t <= due_before_s);
        if towed {
            removed.push(v.id);
        }
        !towed
    });
}

/// Surrounding vehicles that crashed before the ego did (or while it has not).
pub(crate) fn surrounding_crashes(crash_time_s: &[f64]) -> usize {
    let ego_s = crash_time_s
        .get(EGO_ID as usize)
        .copied()
        .filter(|t| !t.is_nan())
        .unwrap_or(f64::INFINITY);
    crash_time_s
        .iter()
        .enumerate()
        .filter(|&(id, &t)| id != EGO_ID as usize && t < ego_s)
        .count()
}
