# The tiny map with two agents crossing the map and one joining at time 1.
map: tiny.map
agents:
  - {id: 1, start: [0, 0], goal: [3, 2]}
  - {id: 2, start: [3, 0], goal: [0, 2]}
events:
  - time: 1
    join: [{id: 3, start: [0, 1], goal: [0, 0]}]
