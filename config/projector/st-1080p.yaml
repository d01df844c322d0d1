# SPDX-License-Identifier: Apache-2.0
# A 1080p short-throw DLP projector, the class used for close-range layout (throw ratio
# 0.50:1, i.e. a 2 m wide image from 1 m), lens shift centred (0 % offset), no distortion
# calibrated yet. The intrinsics follow from the throw ratio: fx = throw_ratio * width.
name: st-1080p
resolution: [1920, 1080]     # [px]
throw_ratio: 0.50            # throw distance / image width
# K overrides throw_ratio when given: [fx, fy, cx, cy] [px]; cx, cy must lie inside the image.
K: [960.0, 960.0, 960.0, 540.0]
distortion: [0.0, 0.0, 0.0, 0.0, 0.0]   # k1, k2, p1, p2, k3 (OpenCV)
min_throw: 0.5               # closest focus [m]
max_throw: 5.0               # farthest distance with a usable (bright, sharp) image [m]
# Renderer (bimproj render, bimproj_renderer_*; docs/render.md). The flat keys width, height,
# fx, fy, cx, cy, dist are accepted as well; these planner keys above are used when absent.
line_width_mm: 3.0           # layout line width ON THE SURFACE [mm]; >= ~1 px at the working distance
brightness: [0, 255]         # gray levels of the background (black level) and of the layout lines
