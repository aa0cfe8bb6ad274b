# A camera_info as ROS's camera_calibration_parsers write it, rational_polynomial model.
image_width: 1280
image_height: 720
camera_name: front
camera_matrix:
  rows: 3
  cols: 3
  data: [900.5, 0.0, 640.25, 0.0, 901.0, 360.75, 0.0, 0.0, 1.0]
distortion_model: rational_polynomial
distortion_coefficients:
  rows: 1
  cols: 8
  data: [-0.12, 0.015, 0.0005, -0.0003, 0.001, 0.02, -0.003, 0.0004]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [900.5, 0, 640.25, 0, 0, 901.0, 360.75, 0, 0, 0, 1, 0]
