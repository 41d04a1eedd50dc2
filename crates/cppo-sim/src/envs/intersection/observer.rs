//! The ego's observation of the configured type: highway-env's `observation_factory` over the
//! reusable observation types of [`crate::observation`].

use super::IntersectionConfig;
use crate::observation::{observe, KinematicsConfig, ObservationKind, ObservationScratch};
use crate::world::World;

/// One observation type with its buffers.
#[derive(Debug, Clone)]
pub(super) enum Observer {
    Kinematics {
        cfg: KinematicsConfig,
        scratch: ObservationScratch,
    },
}

impl Observer {
    /// The observer of `cfg`'s observation type, with buffers for `vehicles` vehicles.
    pub(super) fn new(cfg: &IntersectionConfig, vehicles: usize) -> Observer {
        match cfg.observation.kind {
            ObservationKind::Kinematics => Observer::Kinematics {
                cfg: cfg.observation.to_kinematics(),
                scratch: ObservationScratch::with_capacity(vehicles),
            },
            // validate() refuses the others until they are built.
            _ => Observer::Kinematics {
                cfg: cfg.observation.to_kinematics(),
                scratch: ObservationScratch::with_capacity(vehicles),
            },
        }
    }

    /// numpy's shape of the observation.
    pub(super) fn shape(&self) -> Vec<usize> {
        match self {
            Observer::Kinematics { cfg, .. } => vec![cfg.vehicles_count, cfg.features.len()],
        }
    }

    /// Length of the flat (C-order) observation buffer.
    pub(super) fn len(&self) -> usize {
        self.shape().iter().product()
    }

    /// Write the observation of `world.vehicles[observer]` into `out` (of [`Self::len`]).
    pub(super) fn observe(&mut self, world: &World, observer: usize, out: &mut [f32]) {
        match self {
            Observer::Kinematics { cfg, scratch } => {
                observe(
                    cfg,
                    &world.network,
                    &world.vehicles,
                    observer,
                    &world.params.quirks,
                    scratch,
                    out,
                );
            }
        }
    }
}
