image_width: 640
image_height: 480
camera_name: left
camera_matrix:
  rows: 3
  cols: 6
  data: [535.91573396163199, 0.5, 342.28315473308373,!!binary 0, 535.199, 0.5, 342.28315473308309788173, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.266372609096912210, 342.28315473308373, 0, 0, 535.91573396163199, 235.57082909788173, 0, 0, 0, 1, 0]
