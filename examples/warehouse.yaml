# A small warehouse: two aisles of shelves (@), four robots, one robot joining at time 2 and a
# pallet dropped in the middle aisle at time 3. `make demo` solves it.
#
# Both changes are safe for any plan: at time 2 every robot is at most 2 steps from its start,
# at least 5 from [3, 3]; at time 3 no robot can have reached [4, 2].
grid:
  rows:
    - "........"
    - ".@@..@@."
    - "........"
    - "........"
    - ".@@..@@."
    - "........"
agents:
  - {id: 1, start: [0, 0], goal: [6, 5]}
  - {id: 2, start: [7, 0], goal: [1, 5]}
  - {id: 3, start: [0, 5], goal: [6, 0]}
  - {id: 4, start: [7, 5], goal: [1, 0]}
events:
  - time: 2
    join: [{id: 5, start: [3, 3], goal: [4, 0]}]
  - time: 3
    add_obstacles: [[4, 2]]
