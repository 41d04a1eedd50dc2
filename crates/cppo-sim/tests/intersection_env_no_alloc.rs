//! `IntersectionEnv::step` does not allocate once the first episodes have grown the
//! scratch buffers: a counting global allocator checks every step of whole episodes with
//! spawning traffic (resets, which build the new vehicles, are not counted).

use cppo_sim::envs::intersection::{IntersectionConfig, IntersectionEnv};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The counter is global: the tests take turns.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn step_does_not_allocate_after_the_first_episodes() {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    ALLOCATIONS.store(0, Ordering::SeqCst);
    for spawn_probability in [0.6, 1.0] {
        let mut env = IntersectionEnv::new(IntersectionConfig {
            spawn_probability,
            ..IntersectionConfig::default()
        })
        .unwrap();
        let mut obs = vec![0.0f32; env.obs_dim()];
        // Uncounted episodes let the scratch buffers reach their size.
        for seed in 1000..1010 {
            env.reset(seed, &mut obs).unwrap();
            while env.is_running() {
                env.step(2, &mut obs).unwrap();
            }
        }
        let mut steps = 0usize;
        for seed in 0..40u64 {
            env.reset(seed, &mut obs).unwrap();
            while env.is_running() {
                let action = ((seed as usize + steps) % 3) as u32;
                COUNTING.store(true, Ordering::SeqCst);
                let result = env.step(action, &mut obs);
                COUNTING.store(false, Ordering::SeqCst);
                result.unwrap();
                steps += 1;
            }
        }
        assert!(steps > 200, "exercised {steps} steps");
        assert_eq!(
            ALLOCATIONS.load(Ordering::SeqCst),
            0,
            "allocations during {steps} steps at spawn probability {spawn_probability}"
        );
    }
}

#[test]
fn every_observation_and_action_type_steps_without_allocating() {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    use cppo_sim::action::ActionKind;
    use cppo_sim::observation::{Feature, ObservationKind};
    let mut configs = Vec::new();
    for kind in [
        ObservationKind::TimeToCollision,
        ObservationKind::LidarObservation,
        ObservationKind::OccupancyGrid,
    ] {
        let mut cfg = IntersectionConfig::default();
        cfg.observation.kind = kind;
        if kind == ObservationKind::OccupancyGrid {
            cfg.observation.absolute = false;
            cfg.observation.features = vec![Feature::Presence, Feature::Vx, Feature::OnRoad];
        }
        configs.push((cfg, false));
    }
    for kind in [ActionKind::ContinuousAction, ActionKind::DiscreteAction] {
        let mut cfg = IntersectionConfig::default();
        cfg.action.kind = kind;
        cfg.action.lateral = true;
        configs.push((cfg, kind == ActionKind::ContinuousAction));
    }
    for (cfg, continuous) in configs {
        let name = format!("{:?} / {:?}", cfg.observation.kind, cfg.action.kind);
        let mut env = IntersectionEnv::new(cfg).unwrap();
        let mut obs = vec![0.0f32; env.obs_dim()];
        let play = |env: &mut IntersectionEnv, obs: &mut [f32], k: usize, count: bool| {
            COUNTING.store(count, Ordering::SeqCst);
            let result = if continuous {
                let a = [0.5 - 0.1 * (k % 7) as f64, 0.2 * (k % 3) as f64 - 0.2];
                env.step_continuous(&a, k.is_multiple_of(2), obs)
            } else {
                env.step((k % 3) as u32, obs)
            };
            COUNTING.store(false, Ordering::SeqCst);
            result.unwrap();
        };
        for seed in 1000..1010 {
            env.reset(seed, &mut obs).unwrap();
            let mut k = 0;
            while env.is_running() {
                play(&mut env, &mut obs, k, false);
                k += 1;
            }
        }
        ALLOCATIONS.store(0, Ordering::SeqCst);
        let mut steps = 0usize;
        for seed in 0..20u64 {
            env.reset(seed, &mut obs).unwrap();
            while env.is_running() {
                play(&mut env, &mut obs, steps, true);
                steps += 1;
            }
        }
        assert!(steps > 50, "{name}: exercised {steps} steps");
        assert_eq!(
            ALLOCATIONS.load(Ordering::SeqCst),
            0,
            "{name}: allocations in {steps} steps"
        );
    }
}
