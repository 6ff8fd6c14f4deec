%YAML:1.0
cameraMatrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: f
   data: [ 500., 0., 160., 0., 510., 120., 0., 0., 1. ]
