# NREL 5-MW on the ITI Energy barge: coefficients of Eqs. (26)-(32).
#
# Every equation reads  q_ddot = sum(coef * signal)  in deviations from the
# operating point, in the paper's units (Table 1). A coefficient named after a
# derivative (Fh_dx, Fd_phi, Ta_dphi, ...) multiplies the input's time rate.
# A term the identification dropped is present with value 0: set it to switch it on.
#
# Provenance
#   roll, pitch, yaw: the paper's Eqs. (33)-(35), verbatim; the code's one copy of them
#   (the reports' "paper" column reads it: fowt_sim.core.params.paper_coefficients).
#   surge, sway, heave, rotor: the paper prints no numbers; derived from public
#   NREL data (Jonkman 2007 NREL/TP-500-41958; Jonkman & Matha 2011; Jonkman et
#   al. 2009 NREL/TP-500-38060; the OpenFAST r-test ITI barge deck):
#     surge/sway: mooring K11 15,920 N/m over 6.98e6 kg mass + added mass
#                 (natural frequency 0.0076 Hz);
#     heave:      waterplane stiffness 1.51e7 N/m over 2.32e7 kg (0.128 Hz),
#                 static gain 1 to long waves;
#     rotor:      low-speed-shaft inertia 4.378e7 kg m^2, dQ/dOmega -4.56e6 N m s/rad,
#                 dQ/dV +1.01e6 N m/(m/s), dP/dtheta -58.44 MW/rad at 14 m/s,
#                 gearbox 97, generator-current pole at 2 rad/s (Eq. 20's second
#                 order); relative wind at the hub  v - x_dot - 90 m * ph_dot.
#   Against the OpenFAST reference run the derived heave overshoots (heave std
#   1.6 times the wave's, OpenFAST 0.9 times) and surge/sway miss the slow drift;
#   nrel5mw_itibarge_openfast.yaml holds values identified from OpenFAST.
name: NREL 5-MW on the ITI barge (paper Eqs. 33-35 + derived translational and rotor)
provenance: paper Eqs. (33)-(35) verbatim; surge, sway, heave, rotor derived from NREL public data

operating_point:
  units: wind_speed m/s, blade_pitch deg, rotor_speed rpm, generator_torque kN*m (high-speed shaft), wave_heading deg, platform offsets m and deg
  wind_speed: 14.0
  blade_pitch: 8.0
  rotor_speed: 12.1
  generator_torque: 43.09
  wave_heading: 30.0
  surge: 0.0
  sway: 0.0
  heave: 0.0
  roll: 0.0
  pitch: 0.0
  yaw: 0.0

surge:      # Eq. (27); x_ddot in m/s^2
  units: x m, wave m, rotor rpm, wind m/s, blade_pitch deg
  D_x: -0.021
  K_x: -0.00228
  Fh_dx: 0.40
  Fh_kx: 0.0
  Fa_dw: 0.002
  Fa_vx: 0.0086
  Fa_dx: 0.0
  Fa_kx: -0.0029

sway:       # Eq. (28)
  units: y m, wave m
  D_y: -0.021
  K_y: -0.00228
  Fh_dy: 0.40
  Fh_ky: 0.0

heave:      # Eq. (29)
  units: z m, wave m
  D_z: -0.60
  K_z: -0.651
  Fh_dz: 0.60
  Fh_kz: 0.651

roll:       # Eq. (33), verbatim
  units: theta deg, wave m, sway m, wind m/s, blade_pitch deg, generator_torque kN*m
  D_theta: -0.0182
  K_theta: -0.2819
  Th_dtheta: -0.5280
  Th_ktheta: 0.01895
  Th_theta_ydot: 0.0
  Ta_theta_v: 0.00089
  Ta_dtheta: 0.02184
  Ta_ktheta: 0.00335
  Te_dtheta: 0.007686
  Te_ktheta: 0.002594

pitch:      # Eq. (34), verbatim
  units: phi deg, wave m, surge m, yaw deg, rotor rpm, wind m/s, blade_pitch deg
  D_phi: -0.1048
  K_phi: -0.2678
  Fd_phi: 0.4314
  Fk_phi: -0.0662
  Fh_phi_xdot: 0.0
  G_phi_psidot: 0.0
  Ta_phi_w: 0.0
  Ta_phi_v: 0.0214
  Ta_dphi: 0.1906
  Ta_kphi: -0.0244

yaw:        # Eq. (35), verbatim
  units: psi deg, wave m, pitch deg, rotor rpm
  D_psi: -0.01222
  K_psi: -0.02913
  Fd_psi: -0.1316
  Fk_psi: 0.04354
  G_psi_phidot: 0.03978
  C_psi_wdot: 0.1542
  C_psi_w: 0.00808

rotor:      # Eq. (26); w_ddot in rpm/s^2
  units: w rpm, wave m, surge m, pitch deg, wind m/s, blade_pitch deg, generator_torque kN*m
  L_w: -2.104
  D_w: -0.208
  Tfb_dzeta: 0.0
  Tfb_kzeta: 0.0
  Ta_v: 0.4406
  Ta_w_xdot: -0.4406
  Ta_w_phidot: -0.6921
  T_dbeta: 0.0
  T_kbeta: -0.3510
  T_e: -0.04232

gyroscopic:
  units: rotor_inertia and generator_inertia kg*m^2 (generator on the high-speed shaft)
  # linear: the identified G terms as they are; rotor_speed_scaled: G * (w0 + w) / w0
  # (Eq. 8: the torque is proportional to the angular momentum); off: vertical-axis case.
  mode: linear
  # Sign of the generator's angular momentum in Eq. (7). The identified G terms
  # belong to identified_counter_rotating; the other sense rescales them by
  # (I_rot + s N I_gen) / (I_rot + s_id N I_gen).
  generator_counter_rotating: false
  identified_counter_rotating: false
  rotor_inertia: 35444067.0
  generator_inertia: 534.116
  gearbox_ratio: 97.0

actuators:
  units: blade_pitch_range deg (+/- around the operating point), blade_pitch_rate deg/s, generator_torque_range kN*m (+/-), generator_torque_rate kN*m/s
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
