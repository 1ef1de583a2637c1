# The built-in office floor (24 × 12 m): its corridor, seven rooms, their doors and a few
# named places. `rolland route-graph` builds its route graph; `--to kitchen` finds a route.
builtin: office
regions:
  - name: corridor
    kind: region
    polygon: [[0.1, 5.0], [23.9, 5.0], [23.9, 7.0], [0.1, 7.0]]
  - {name: room 1.01, kind: room, polygon: [[0.1, 7.1], [5.95, 7.1], [5.95, 11.9], [0.1, 11.9]]}
  - {name: room 1.02, kind: room, polygon: [[6.05, 7.1], [11.95, 7.1], [11.95, 11.9], [6.05, 11.9]]}
  - {name: room 1.03, kind: room, polygon: [[12.05, 7.1], [17.95, 7.1], [17.95, 11.9], [12.05, 11.9]]}
  - {name: room 1.04, kind: room, polygon: [[18.05, 7.1], [23.9, 7.1], [23.9, 11.9], [18.05, 11.9]]}
  - {name: room 0.01, kind: room, polygon: [[0.1, 0.1], [7.95, 0.1], [7.95, 4.9], [0.1, 4.9]]}
  - {name: room 0.02, kind: room, polygon: [[8.05, 0.1], [15.95, 0.1], [15.95, 4.9], [8.05, 4.9]]}
  - {name: room 0.03, kind: room, polygon: [[16.05, 0.1], [23.9, 0.1], [23.9, 4.9], [16.05, 4.9]]}
doors:
  - {name: door 1.01, at: [2.9, 7.05], width_m: 0.80}
  - {name: door 1.02, at: [8.95, 7.05], width_m: 0.90}
  - {name: door 1.03, at: [15.0, 7.05], width_m: 1.00}
  - {name: door 1.04, at: [20.925, 7.05], width_m: 0.85}
  - {name: door 0.01, at: [4.0, 4.95], width_m: 1.00}
  - {name: door 0.02, at: [11.9, 4.95], width_m: 0.80}
  - {name: door 0.03, at: [19.95, 4.95], width_m: 0.90}
places:
  - {name: kitchen, at: [20.0, 3.5], heading_deg: -90}
  - {name: reception, at: [4.0, 3.6], heading_deg: -90}
  - {name: meeting table, at: [12.0, 3.2], heading_deg: -90}
  - {name: desk 1.02, at: [7.8, 10.2], heading_deg: 90}
  - {name: window 1.04, at: [21.0, 11.2], heading_deg: 90}
  - {name: lift, at: [23.2, 6.0], heading_deg: 0}
