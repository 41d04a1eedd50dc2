//! Vehicles for the observation types' unit tests (hand-built scenes).

use crate::math::Vec2;
use crate::road::network::RoadNetwork;
use crate::vehicle::{IdmParams, Vehicle, VehicleParams};

/// An IDM vehicle at (x, y) with intersection-v0's IDM constants.
pub(crate) fn car(net: &RoadNetwork, id: u32, x: f64, y: f64, heading: f64, speed: f64) -> Vehicle {
    Vehicle::idm(
        id,
        net,
        Vec2::new(x, y),
        heading,
        speed,
        None,
        IdmParams::INTERSECTION,
    )
}

/// The ego (id 99, an `MDPVehicle` with intersection-v0's target speeds) at (x, y).
pub(crate) fn ego(net: &RoadNetwork, x: f64, y: f64, heading: f64, speed: f64) -> Vehicle {
    Vehicle::ego(
        99,
        net,
        Vec2::new(x, y),
        heading,
        speed,
        None,
        &[0.0, 4.5, 9.0],
        VehicleParams::HIGHWAY_ENV,
    )
}
