name: depot
description: >-
  nav2's depot map (shipped with hinav, Apache-2.0): from the open floor on the west side
  through the shelving to the south-east corner, about 30 m. Only a map, a start and a
  goal: the global path is planned by A* on the map (nav2 inflation), obstacles are the
  map's. Start and goal are free cells at least 0.5 m from any obstacle.
start: [2.5, 8.0, 0.0]      # x [m], y [m], yaw [rad]
goal: [27.5, 2.5]
world:
  map: ../maps/depot.yaml
