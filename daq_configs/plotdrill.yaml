# Plot-drill instrumentation (thesis section 4.2.2, Table 4.2) on one NI cDAQ-9174.
# Each channel: raw name in /raw, physical channel, sensor calibration table (calibrations/<sensor>.yaml),
# measurement type and range in the raw unit, and the canonical processed signal it becomes.
# Processing reads this mapping from the copy stored in each run file.
chassis:
  model: cDAQ-9174
  name: cDAQ1
modules:
  - {slot: 1, model: NI-9220, name: cDAQ1Mod1}   # 16 ch, +/-10 V, 16-bit, simultaneous
  - {slot: 2, model: NI-9237, name: cDAQ1Mod2}   # 4 ch bridge, 24-bit, 50 kS/s / n
  - {slot: 3, model: NI-9203, name: cDAQ1Mod3}   # 8 ch, +/-20 mA, 16-bit
# One sample clock for the task: the NI-9237 runs only at 50 kS/s / n (n = 1..31); n = 25.
sample_rate_hz: 2000
channels:
  # --- NI-9220: IMU300CC on the boom ---
  - {name: boom_accel_x, signal: boom_accel_x, physical_channel: cDAQ1Mod1/ai0, sensor: imu300cc_accel_x,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  - {name: boom_accel_y, signal: boom_accel_y, physical_channel: cDAQ1Mod1/ai1, sensor: imu300cc_accel_y,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  - {name: boom_accel_z, signal: boom_accel_z, physical_channel: cDAQ1Mod1/ai2, sensor: imu300cc_accel_z,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  - {name: boom_gyro_x, signal: boom_gyro_x, physical_channel: cDAQ1Mod1/ai3, sensor: imu300cc_gyro_x,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  - {name: boom_gyro_y, signal: boom_gyro_y, physical_channel: cDAQ1Mod1/ai4, sensor: imu300cc_gyro_y,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  - {name: boom_gyro_z, signal: boom_gyro_z, physical_channel: cDAQ1Mod1/ai5, sensor: imu300cc_gyro_z,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  # --- NI-9220: CXL25GP1 accelerometers ---
  - {name: ru_accel_z, signal: ru_accel_z, physical_channel: cDAQ1Mod1/ai6, sensor: cxl25gp1_ru,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  - {name: sf_accel_z, signal: sf_accel_z, physical_channel: cDAQ1Mod1/ai7, sensor: cxl25gp1_sf,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  # --- NI-9220: angle potentiometers (act through an extra linkage, Fig. 4.1) and the string pot ---
  - {name: pot_boom_sf, signal: angle_boom_sf, physical_channel: cDAQ1Mod1/ai8, sensor: anglepot_boom_sf,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF, linkage: boom_sf}
  - {name: pot_ru_link, signal: angle_ru_link, physical_channel: cDAQ1Mod1/ai9, sensor: anglepot_ru_link,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF, linkage: ru_link}
  - {name: pot_wa_1, signal: angle_wa_1, physical_channel: cDAQ1Mod1/ai10, sensor: anglepot_wa_1,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF, linkage: wa_1}
  - {name: pot_wa_2, signal: angle_wa_2, physical_channel: cDAQ1Mod1/ai11, sensor: anglepot_wa_2,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF, linkage: wa_2}
  - {name: stringpot_ru_cyl, signal: ru_cyl_length, physical_channel: cDAQ1Mod1/ai12, sensor: sp1_12_ru_cyl,
     measurement: voltage, range: [-10.0, 10.0], terminal_config: DIFF}
  # --- NI-9237: SSM-1000 load cell, full bridge, internal excitation ---
  - {name: loadcell_pw, signal: pw_force, physical_channel: cDAQ1Mod2/ai0, sensor: ssm1000_pw,
     measurement: bridge, range: [-0.005, 0.005], bridge_config: FULL_BRIDGE, excitation_v: 5.0,
     nominal_bridge_resistance_ohm: 350.0}
  # --- NI-9203: GPT101 pressure transducers, 4-20 mA, internal shunt ---
  - {name: p_frame, signal: p_frame, physical_channel: cDAQ1Mod3/ai0, sensor: gpt101_frame,
     measurement: current, range: [0.0, 0.02], shunt: INTERNAL}
  - {name: p_ru, signal: p_ru, physical_channel: cDAQ1Mod3/ai1, sensor: gpt101_ru,
     measurement: current, range: [0.0, 0.02], shunt: INTERNAL}
  - {name: p_return, signal: p_return, physical_channel: cDAQ1Mod3/ai2, sensor: gpt101_return,
     measurement: current, range: [0.0, 0.02], shunt: INTERNAL}
