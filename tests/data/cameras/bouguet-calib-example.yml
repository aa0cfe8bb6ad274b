%YAML:1.0
---
# Bouguet's Camera Calibration Toolbox, first calibration example (../shared/realdata/
# bouguet-calib-example, PROVENANCE.md): the published intrinsics fc, cc, kc (Calib_Results.m,
# as on the toolbox's tutorial page). [0;0] is the centre of the upper-left pixel, as in OpenCV.
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 657.46290, 0., 303.13665, 0., 657.94673, 242.56935, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.25403, 0.12143, -0.00021, 0.00002, 0. ]
