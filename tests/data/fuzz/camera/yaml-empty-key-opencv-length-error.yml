image_width: 640
image_height: 480
camera_name: left
camera_matrix:
  rows: 6
  :s3col 
  data: [535.91573396163199, 0, 342.28315473308373, 0, 535.91573396163199, 235.57082909788173, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.26637260909660682, -0.038588898922304653, 0.0017831947042852964, -0.0839153080878486]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [535.91573396163199, 0, 342.28315473308373, 0, 0, 535.91573396163199, 235.57082909788173, 0, 0, 0, 1, 0]
