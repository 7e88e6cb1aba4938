name: tb3-world
description: >-
  nav2's TurtleBot3 world map (shipped with hinav, Apache-2.0): across the hexagonal arena
  from its west side to its east side, between the rows of pillars. Only a map, a start and
  a goal: the global path is planned by A* on the map (nav2 inflation), obstacles are the
  map's. Start and goal are free cells at least 0.5 m from any obstacle.
start: [-1.8, -0.5, 1.2]    # x [m], y [m], yaw [rad] (facing up the first leg of the plan)
goal: [1.8, 0.5]
world:
  map: ../maps/turtlebot3_world.yaml
