# NREL 5-MW on the ITI barge: coefficients of Eqs. (26)-(32) identified from OpenFAST.
#
# Provenance: recorded 2026-12-25 and identified again 2026-12-25 (wave windows) by
#   fowt experiment --plant openfast          (OpenFAST v5.0.0 through the ROS 2 graph, lockstep)
# i.e. fowt identify run.mcap --method both --train 200:1300 --validate 1300:2400 --dt-id 0.1
#   --allow-prior surge,sway,yaw, on OpenFAST excited as its closed loops run
# (commands/experiment.OPENFAST_EXCITATION): JONSWAP Hs 4.5 m, Tp 9 s, gamma 1 at 30 deg (a
# broad sea covering SSN 5's band and SSN 6's), steady 14 m/s, blade-pitch chirps up to +/-3
# deg and generator-torque chirps up to +/-2 kN*m (0.01-0.25 Hz, eight 300 s segments, seed
# 1), generator torque otherwise held; 2400 s at 0.05 s. Prior for everything not
# identified: nrel5mw_itibarge.yaml. Each equation: ARX (paper, two poles, one zero) then
# output-error refinement with a wave window and lag per DoF (OE kept only where it
# validates better). Wind terms keep the prior values (steady wind: not identifiable). The operating_point offsets are the
# run's equilibrium (surge ~24 m mean drift, rotor ~13 rpm: no speed controller).
# Why this excitation and not Fig. 4's (wind steps, +/-1 deg, SSN 6, 1200 s): measured in
# docs/guides/openfast-in-the-loop.md, "A model that predicts the closed loop".
# Not trustworthy beyond the fit numbers: sway and yaw (linear model, HydroDyn beyond its
# small-yaw range); surge only at the wave frequencies (slow drift).
#
# On the OpenFAST reference run (../shared/reference/openfast_itibarge/ITIBarge_chirp.out: a
# sea this file was not identified from, Hs 5 m Tp 10 s gamma 3.3, +/-1 deg chirps),
# 700-1200 s, coupled (fowt validate):
#   signal         fit % fit-mean %      RMSE unit  std ratio
#   surge            8.4       14.6    1.1350 m         0.969
#   heave           85.9       85.9    0.1883 m         0.988
#   roll            84.9       84.9    0.4140 deg       0.994
#   pitch           86.7       86.8    0.3037 deg       0.980
#   rotor_speed     20.6       49.4    0.6509 rpm       0.975
#
# Validation fit % (each equation simulated with measured couplings):
# DoF    unit  ARX fit%  ARX RMSE   OE fit%   OE RMSE   coupled ARX   coupled OE  chosen
# surge  m      -2941.0     24.29      37.7    0.4976       -2956.0          3.5  oe
# sway   m       -133.1     2.144    -487.8     5.407         -28.2       -126.0  prior
# heave  m         65.1    0.3257      86.5    0.1256          65.0         86.5  oe
# roll   deg       33.8     2.146      90.0    0.3254          34.3         86.4  oe
# pitch  deg       47.7     0.807      85.6    0.2227          48.8         85.7  oe
# yaw    deg        3.6     2.823      -7.1     3.136           0.8        -34.0  arx
# rotor  rpm       39.7    0.4189      54.7    0.3149          19.0         49.1  oe
# validation window 1300-2400 s; equations simulated from the measured state (not one-step prediction)
name: NREL 5-MW on the ITI barge, identified (ARX/OE/PRIOR) from run.mcap
provenance: identified by fowt identify (arx+oe) from run.mcap, train 200-1300 s; unidentified values
  from nrel5mw_itibarge.yaml
validation:
  source: fowt experiment --plant openfast (out/experiment/run.mcap)
  train_s:
  - 200.0
  - 1300.0
  validate_s:
  - 1300.0
  - 2400.0
  methods:
  - arx
  - oe
  chosen:
    surge: oe
    sway: prior
    heave: oe
    roll: oe
    pitch: oe
    yaw: arx
    rotor: oe
  equation_fit_percent:
    arx:
      surge: -2940.98
      sway: -133.1
      heave: 65.06
      roll: 33.77
      pitch: 47.66
      yaw: 3.58
      rotor: 39.72
    oe:
      surge: 37.71
      sway: -487.76
      heave: 86.53
      roll: 89.96
      pitch: 85.55
      yaw: -7.11
      rotor: 54.69
  coupled_fit_percent:
    arx:
      surge: -2956.02
      sway: -28.15
      heave: 64.99
      roll: 34.27
      pitch: 48.85
      yaw: 0.82
      rotor_speed: 19.01
    oe:
      surge: 3.48
      sway: -125.97
      heave: 86.5
      roll: 86.41
      pitch: 85.67
      yaw: -34.01
      rotor_speed: 49.08
    final:
      surge: 3.48
      sway: -28.15
      heave: 86.5
      roll: 86.41
      pitch: 85.67
      yaw: -0.03
      rotor_speed: 49.08
operating_point:
  units: wind_speed m/s, blade_pitch deg, rotor_speed rpm, generator_torque kN*m (high-speed shaft), wave_heading
    deg, platform offsets m and deg
  wind_speed: 14.0
  blade_pitch: 8.0
  rotor_speed: 12.572218985058237
  generator_torque: 43.09
  wave_heading: 30.0
  surge: 24.366359189860823
  sway: 0.0
  heave: -0.13253863254488346
  roll: 0.14148754499488228
  pitch: 1.2722327652317436
  yaw: -1.1627172504119871
surge:
  units: x m, wave m, rotor rpm, wind m/s, blade_pitch deg
  D_x: -0.019433878506732803
  K_x: -0.0033532566024120215
  Fh_dx: 0.40063062330730365
  Fh_kx: 0.0
  Fa_dw: -0.0032592893519360474
  Fa_vx: 0.0086
  Fa_dx: 0.0
  Fa_kx: -0.0074056629299069235
sway:
  units: y m, wave m
  D_y: -0.021
  K_y: -0.00228
  Fh_dy: 0.4
  Fh_ky: 0.0
heave:
  units: z m, wave m
  D_z: -0.7124654265029707
  K_z: -0.9074690619523905
  Fh_dz: 1.6110647282963855
  Fh_kz: 0.14029362178959504
roll:
  units: theta deg, wave m, sway m, wind m/s, blade_pitch deg, generator_torque kN*m
  D_theta: -0.009490468284536074
  K_theta: -0.28513471340888197
  Th_dtheta: -0.5485528444846455
  Th_ktheta: 0.29429676432760615
  Th_theta_ydot: 0.0
  Ta_theta_v: 0.00089
  Ta_dtheta: 0.0007116182603495193
  Ta_ktheta: 0.0002876118109648467
  Te_dtheta: -0.0135535700326357
  Te_ktheta: 0.00029023335708459213
pitch:
  units: phi deg, wave m, surge m, yaw deg, rotor rpm, wind m/s, blade_pitch deg
  D_phi: -0.12292150251136653
  K_phi: -0.27373259170037156
  Fd_phi: 0.46891280134152463
  Fk_phi: -0.19411629071366143
  Fh_phi_xdot: 0.0
  G_phi_psidot: 0.0
  Ta_phi_w: 0.0
  Ta_phi_v: 0.0214
  Ta_dphi: -0.007795794025479715
  Ta_kphi: -0.05222225449418585
yaw:
  units: psi deg, wave m, pitch deg, rotor rpm
  D_psi: -0.037573328859570765
  K_psi: -0.021995293713983836
  Fd_psi: -0.024330610625590558
  Fk_psi: -0.10595363756395607
  G_psi_phidot: 0.12275620855980093
  C_psi_wdot: 0.04715752069492269
  C_psi_w: -0.015193804348862583
rotor:
  units: w rpm, wave m, surge m, pitch deg, wind m/s, blade_pitch deg, generator_torque kN*m
  L_w: -1.2332562590625784
  D_w: -0.11584317942792455
  Tfb_dzeta: 0.0
  Tfb_kzeta: 0.0
  Ta_v: 0.4406
  Ta_w_xdot: -0.34915712152986145
  Ta_w_phidot: -0.4270108845164259
  T_dbeta: 0.0
  T_kbeta: -0.124417361792818
  T_e: -0.023320173901921065
gyroscopic:
  units: rotor_inertia and generator_inertia kg*m^2 (generator on the high-speed shaft)
  mode: linear
  generator_counter_rotating: false
  identified_counter_rotating: false
  rotor_inertia: 35444067.0
  generator_inertia: 534.116
  gearbox_ratio: 97.0
actuators:
  units: blade_pitch_range deg (+/- around the operating point), blade_pitch_rate deg/s, generator_torque_range
    kN*m (+/-), generator_torque_rate kN*m/s
  blade_pitch_range: 8.0
  blade_pitch_rate: 8.0
  generator_torque_range: 15.0
  generator_torque_rate: 15.0
wave_lag:
  units: s (delay of the effective wave each DoF feels; 0 = the paper's model)
  surge: 0.0
  sway: 0.0
  heave: 0.0
  roll: 0.0
  pitch: 0.0
  yaw: 0.0
  rotor: 0.0
wave_window:
  units: s (the effective wave is the elevation's mean over this window, then delayed by the lag; 0 =
    the paper's point elevation)
  surge: 3.5
  sway: 0.0
  heave: 5.0
  roll: 5.0
  pitch: 3.5
  yaw: 0.0
  rotor: 0.0
