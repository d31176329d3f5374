# A design-load-case grid on OpenFAST, power production in the manner of IEC 61400-3 DLC 1.2:
# five winds, each with its own sea (sea_by_wind), two seeds, ROSCO alone (the baseline) and
# ROSCO with the pitch PD designed on the model identified from OpenFAST: 5 x 2 x 2 = 20 runs.
# fowt study dlc12_openfast.yaml --out dlc/ [--workers 2 | --scheduler tcp://host:8786]
# (add `checkpoints: true` to branch ROSCO+PD from ROSCO's run at 200 s: the OpenFAST guide's
# "Checkpoints and branches" says what that saves and what it changes)
# The sea table is this file's choice, not a site's: Hs and Tp grow with the wind from SSN 4
# to SSN 6 (the paper's sea at 22 m/s); give a site's conditional means in its place.
name: dlc12-openfast
plants: [openfast]
models: [nrel5mw_itibarge_openfast.yaml]
duration: 600          # s per run
dt: 0.05               # s, a multiple of the deck's 0.0125 s
transient: 200         # s: OpenFAST's start-up (surge settles), left out of rows and DELs
wind: [6, 10, 14, 18, 22]          # mean hub wind [m/s], steady
sea_by_wind:                       # each wind's sea: hs [m], tp [s] (gamma default 3.3), or a preset
  6: {hs: 1.5, tp: 7.0}
  10: {hs: 2.25, tp: 7.5}
  14: 5
  18: {hs: 4.25, tp: 9.0}
  22: 6
headings: [30]         # deg
controllers:
  - {name: rosco, law: rosco}
  - {name: rosco+pd, law: rosco+pd}     # the PD designed on the model file (fowt design)
seeds: 2
