# A study: every list is an axis, the runs are their product (here 2 x 2 x 2 x 3 x 4 = 96).
# fowt study example.yaml --out results/ [--workers 2 | --scheduler tcp://host:8786]
name: example
duration: 600          # s per run
dt: 0.01               # s
transient: 60          # s left out of the statistics (waves fade in over the first 10 s)
models: [null]         # parameter files (relative to this file, or bundled names); null: bundled
sea_states:            # Douglas presets 0-9, or hs [m] / tp [s] (gamma optional, default 3.3)
  - 5
  - {hs: 4.0, tp: 10.0}
headings: [0, 30]      # deg
wind:                  # mean hub wind [m/s], turbulence: IEC class A, B, C or null
  - {mean: 14}
  - {mean: 18, turbulence: B}
controllers:           # name: a label; law: a law of fowt_control.laws.laws_for(); gains: its fields
  - {name: open-loop, law: off}
  - {name: pd-paper, law: pd}
  - {name: pd-high, law: pd, kp: 2.0, kd: 2.0}
seeds: 4               # a count (0..3) or a list of seeds
channels: [surge, sway, heave, roll, pitch, yaw, rotor_speed]
statistics: [mean, std, min, max]
limits: true           # actuator range and rate limits
