# SPDX-License-Identifier: Apache-2.0
"""bimproj-sim: the simulated robot (LiDAR, odometry, legged base, projector-light camera) and its scorer."""
