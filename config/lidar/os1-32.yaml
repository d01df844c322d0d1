# SPDX-License-Identifier: Apache-2.0
# Ouster OS1-32 as simulated by bimproj-sim (mirror of the built-in table in libcore/src/sim/lidar.cpp;
# tests/python/test_sim.py checks the two agree). Angles in degrees, ranges in metres.
name: os1-32
beams: 32
vertical_fov_deg: 45.0          # beams spaced uniformly from -22.5 to +22.5 deg, beam 0 lowest
columns: [512, 1024, 2048]      # firings per revolution (default 1024)
rate_hz: [10, 20]               # revolutions per second (default 10; 2048 columns only at 10 Hz)
default_columns: 1024
default_rate_hz: 10
range_min_m: 0.3
range_max_m: 120.0
range_noise_m: 0.015            # 1 sigma Gaussian range noise
dropout: 0.0
