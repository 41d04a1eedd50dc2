"""`TwoLaneIntersectionEnv`: highway-env 1.12.1's `IntersectionEnv` with `lanes_per_direction`
lanes per direction, the class that re-creates the two-lane episodes `cppo` exports
(`env_class = "two_lane_env.TwoLaneIntersectionEnv"`).

What differs from the stock class, all of it from the two-lane layout's specification (copied
into this repository's docs as the recorder's contract):
* the road: a generalisation of `IntersectionEnv._make_road` with N lanes per direction; with
  `lanes_per_direction = 1` it is the stock network, lane for lane and double for double;
* the route look-ahead (`MultiLaneRoadNetwork`): a route entry with no lane id takes the
  current lane id when the *route's* road has that lane, else 0 (stock tests the current road,
  which raises `IndexError` when an inbound lane 1 leads into a one-lane turn);
* spawning: a right turn starts on lane N-1, a left turn on lane 0, straight on a lane drawn
  with `integers(N)`; a candidate is rejected only by a vehicle on its own lane within 15 m;
* the ego on lane `ego_lane` (`None`: drawn with `integers(N)` after the destination draw).
Reward, termination, truncation, removals and the observation are the stock class's.
"""

from __future__ import annotations

import numpy as np
from highway_env import utils
from highway_env.envs.intersection_env import IntersectionEnv
from highway_env.road.lane import AbstractLane, CircularLane, LineType, StraightLane
from highway_env.road.regulation import RegulatedRoad
from highway_env.road.road import RoadNetwork


class MultiLaneRoadNetwork(RoadNetwork):
    """Stock `RoadNetwork` but for the lane a route entry without an id resolves to."""

    def position_heading_along_route(self, route, longitudinal, lateral, current_lane_index):
        def head_with_id(route_):
            from_, to_, id_ = route_[0]
            if id_ is None:
                current = current_lane_index[2]
                id_ = current if current < len(self.graph[from_][to_]) else 0
            return from_, to_, id_

        lane_index = head_with_id(route)
        while len(route) > 1 and longitudinal > self.get_lane(lane_index).length:
            longitudinal -= self.get_lane(lane_index).length
            route = route[1:]
            lane_index = head_with_id(route)
        lane = self.get_lane(lane_index)
        return lane.position(longitudinal, lateral), lane.heading_at(longitudinal)


class TwoLaneIntersectionEnv(IntersectionEnv):
    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update({"lanes_per_direction": 2, "ego_lane": 0})
        return config

    @property
    def lanes(self) -> int:
        return int(self.config["lanes_per_direction"])

    def _make_road(self) -> None:
        self.road = RegulatedRoad(
            network=make_network(self.lanes),
            np_random=self.np_random,
            record_history=self.config["show_trajectories"],
            neighbour_vehicles_connected_lanes=self.config["neighbour_vehicles_connected_lanes"],
        )

    def _make_vehicles(self, n_vehicles: int = 10) -> None:
        vehicle_type = utils.class_from_path(self.config["other_vehicles_type"])
        vehicle_type.DISTANCE_WANTED = 7
        vehicle_type.COMFORT_ACC_MAX = 6
        vehicle_type.COMFORT_ACC_MIN = -3
        for t in range(n_vehicles - 1):
            self._spawn_vehicle(np.linspace(0, 80, n_vehicles)[t])
        for _ in range(3):
            for _ in range(self.config["simulation_frequency"]):
                self.road.act()
                self.road.step(1 / self.config["simulation_frequency"])
        self._spawn_vehicle(
            60,
            spawn_probability=1.0,
            go_straight=True,
            position_deviation=0.1,
            speed_deviation=0.0,
        )
        self.controlled_vehicles = []
        for ego_id in range(self.config["controlled_vehicles"]):
            destination = self.config["destination"] or "o" + str(self.np_random.integers(1, 4))
            lane_id = self.config["ego_lane"]
            if lane_id is None:
                lane_id = int(self.np_random.integers(self.lanes))
            corner = ego_id % 4
            ego_lane = self.road.network.get_lane((f"o{corner}", f"ir{corner}", lane_id))
            ego = self.action_type.vehicle_class(
                self.road,
                ego_lane.position(60.0 + 5.0 * self.np_random.normal(1.0), 0.0),
                speed=ego_lane.speed_limit,
                heading=ego_lane.heading_at(60.0),
            )
            try:
                ego.plan_route_to(destination)
                ego.speed_index = ego.speed_to_index(ego_lane.speed_limit)
                ego.target_speed = ego.index_to_speed(ego.speed_index)
            except AttributeError:
                pass
            self.road.vehicles.append(ego)
            self.controlled_vehicles.append(ego)
            for v in self.road.vehicles.copy():  # prevent early collisions
                if (
                    v not in self.controlled_vehicles
                    and np.linalg.norm(v.position - ego.position) < 20
                ):
                    self.road.vehicles.remove(v)

    def _spawn_vehicle(
        self,
        longitudinal: float = 0,
        position_deviation: float = 1.0,
        speed_deviation: float = 1.0,
        spawn_probability: float = 0.6,
        go_straight: bool = False,
    ):
        if self.np_random.uniform() > spawn_probability:
            return None
        route = self.np_random.choice(range(4), size=2, replace=False)
        route[1] = (route[0] + 2) % 4 if go_straight else route[1]
        turn = (route[1] - route[0]) % 4
        if turn == 3:  # right turn: the kerb lane
            lane_id = self.lanes - 1
        elif turn == 1:  # left turn: the centre lane
            lane_id = 0
        else:
            lane_id = int(self.np_random.integers(self.lanes))
        lane_index = (f"o{route[0]}", f"ir{route[0]}", lane_id)
        vehicle_type = utils.class_from_path(self.config["other_vehicles_type"])
        vehicle = vehicle_type.make_on_lane(
            self.road,
            lane_index,
            longitudinal=longitudinal + 5.0 + self.np_random.normal() * position_deviation,
            speed=8.0 + self.np_random.normal() * speed_deviation,
        )
        for v in self.road.vehicles:
            if v.lane_index == lane_index and np.linalg.norm(v.position - vehicle.position) < 15:
                return None
        vehicle.plan_route_to(f"o{route[1]}")
        vehicle.randomize_behavior()
        self.road.vehicles.append(vehicle)
        return vehicle


def make_network(lanes: int) -> RoadNetwork:
    """The intersection with `lanes` lanes per direction, in the stock builder's lane order
    and arithmetic (the same numpy expressions, so N = 1 gives the stock doubles)."""
    lane_width = AbstractLane.DEFAULT_WIDTH
    right_turn_radius = lane_width + 5  # [m]
    left_turn_radius = right_turn_radius + lanes * lane_width  # [m]
    outer_distance = right_turn_radius + (lanes - 0.5) * lane_width  # centre -> stop line [m]
    access_length = 50 + 50  # [m]
    offsets = [lane_width / 2 + k * lane_width for k in range(lanes)]
    last = lanes - 1

    net = MultiLaneRoadNetwork()
    n, c, s = LineType.NONE, LineType.CONTINUOUS, LineType.STRIPED
    for corner in range(4):
        angle = np.radians(90 * corner)
        priority = 3 if corner % 2 else 1
        rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        for k, o in enumerate(offsets):  # incoming
            start = rotation @ np.array([o, access_length + outer_distance])
            end = rotation @ np.array([o, outer_distance])
            net.add_lane(
                f"o{corner}",
                f"ir{corner}",
                StraightLane(
                    start,
                    end,
                    line_types=[s, c if k == last else n],
                    priority=priority,
                    speed_limit=10.0,
                ),
            )
        r_center = rotation @ (np.array([outer_distance, outer_distance]))
        net.add_lane(
            f"ir{corner}",
            f"il{(corner - 1) % 4}",
            CircularLane(
                r_center,
                right_turn_radius,
                angle + np.radians(180),
                angle + np.radians(270),
                line_types=[n, c],
                priority=priority,
                speed_limit=10.0,
            ),
        )
        l_center = rotation @ (
            np.array([-left_turn_radius + lane_width / 2, left_turn_radius - lane_width / 2])
        )
        net.add_lane(
            f"ir{corner}",
            f"il{(corner + 1) % 4}",
            CircularLane(
                l_center,
                left_turn_radius,
                angle + np.radians(0),
                angle + np.radians(-90),
                clockwise=False,
                line_types=[n, n],
                priority=priority - 1,
                speed_limit=10.0,
            ),
        )
        for o in offsets:  # straight on
            start = rotation @ np.array([o, outer_distance])
            end = rotation @ np.array([o, -outer_distance])
            net.add_lane(
                f"ir{corner}",
                f"il{(corner + 2) % 4}",
                StraightLane(start, end, line_types=[s, n], priority=priority, speed_limit=10.0),
            )
        for k, o in enumerate(offsets):  # exit of the corner to the right
            start = rotation @ np.flip([o, access_length + outer_distance], axis=0)
            end = rotation @ np.flip([o, outer_distance], axis=0)
            net.add_lane(
                f"il{(corner - 1) % 4}",
                f"o{(corner - 1) % 4}",
                StraightLane(
                    end,
                    start,
                    line_types=[n if k == 0 else s, c if k == last else n],
                    priority=priority,
                    speed_limit=10.0,
                ),
            )
    return net
