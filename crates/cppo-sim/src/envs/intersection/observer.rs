//! The ego's observation of the configured type: highway-env's `observation_factory` over the
//! reusable observation types of [`crate::observation`].

use super::IntersectionConfig;
use crate::observation::lidar::{observe_lidar, LidarConfig};
use crate::observation::occupancy_grid::{
    observe_occupancy_grid, OccupancyGridConfig, OccupancyGridScratch,
};
use crate::observation::time_to_collision::{
    observe_time_to_collision, TimeToCollisionConfig, TimeToCollisionScratch,
};
use crate::observation::{observe, KinematicsConfig, ObservationKind, ObservationScratch};
use crate::world::World;

/// The configured observation type with its buffers and numpy's shape (computed once: the
/// step must not allocate).
#[derive(Debug, Clone)]
pub(super) struct Observer {
    kind: ObserverKind,
    shape: Vec<usize>,
    len: usize,
}

/// One observation type with its buffers.
#[derive(Debug, Clone)]
enum ObserverKind {
    Kinematics {
        cfg: KinematicsConfig,
        scratch: ObservationScratch,
    },
    TimeToCollision {
        cfg: TimeToCollisionConfig,
        policy_frequency_hz: u32,
        scratch: TimeToCollisionScratch,
    },
    Lidar {
        cfg: LidarConfig,
    },
    OccupancyGrid {
        cfg: OccupancyGridConfig,
        scratch: OccupancyGridScratch,
    },
}

impl Observer {
    /// The observer of `cfg`'s observation type, with buffers for `vehicles` vehicles.
    pub(super) fn new(cfg: &IntersectionConfig, vehicles: usize) -> Observer {
        let kind = ObserverKind::new(cfg, vehicles);
        let shape = kind.shape();
        Observer {
            len: shape.iter().product(),
            shape,
            kind,
        }
    }

    /// numpy's shape of the observation.
    pub(super) fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Length of the flat (C-order) observation buffer.
    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// Write the observation of `world.vehicles[observer]` into `out` (of [`Self::len`]).
    pub(super) fn observe(&mut self, world: &World, observer: usize, out: &mut [f32]) {
        self.kind.observe(world, observer, out);
    }
}

impl ObserverKind {
    fn new(cfg: &IntersectionConfig, vehicles: usize) -> ObserverKind {
        let o = &cfg.observation;
        match o.kind {
            ObservationKind::Kinematics => ObserverKind::Kinematics {
                cfg: o.to_kinematics(),
                scratch: ObservationScratch::with_capacity(vehicles),
            },
            ObservationKind::TimeToCollision => {
                let ttc = o.to_time_to_collision();
                let cells = ttc.len(cfg.policy_frequency_hz);
                ObserverKind::TimeToCollision {
                    scratch: TimeToCollisionScratch::with_capacity(vehicles, cells),
                    cfg: ttc,
                    policy_frequency_hz: cfg.policy_frequency_hz,
                }
            }
            ObservationKind::LidarObservation => ObserverKind::Lidar { cfg: o.to_lidar() },
            ObservationKind::OccupancyGrid => {
                let grid = o.to_occupancy_grid();
                ObserverKind::OccupancyGrid {
                    scratch: OccupancyGridScratch::with_capacity(grid.len()),
                    cfg: grid,
                }
            }
        }
    }

    fn shape(&self) -> Vec<usize> {
        match self {
            ObserverKind::Kinematics { cfg, .. } => vec![cfg.vehicles_count, cfg.features.len()],
            ObserverKind::TimeToCollision {
                cfg,
                policy_frequency_hz,
                ..
            } => cfg.shape(*policy_frequency_hz).to_vec(),
            ObserverKind::Lidar { cfg } => cfg.shape().to_vec(),
            ObserverKind::OccupancyGrid { cfg, .. } => cfg.shape().to_vec(),
        }
    }

    fn observe(&mut self, world: &World, observer: usize, out: &mut [f32]) {
        let (network, vehicles) = (&world.network, &world.vehicles);
        match self {
            ObserverKind::Kinematics { cfg, scratch } => {
                observe(
                    cfg,
                    network,
                    vehicles,
                    observer,
                    &world.params.quirks,
                    scratch,
                    out,
                );
            }
            ObserverKind::TimeToCollision {
                cfg,
                policy_frequency_hz,
                scratch,
            } => observe_time_to_collision(
                cfg,
                network,
                vehicles,
                observer,
                *policy_frequency_hz,
                scratch,
                out,
            ),
            ObserverKind::Lidar { cfg } => observe_lidar(cfg, vehicles, observer, out),
            ObserverKind::OccupancyGrid { cfg, scratch } => {
                observe_occupancy_grid(cfg, network, vehicles, observer, scratch, out)
            }
        }
    }
}
