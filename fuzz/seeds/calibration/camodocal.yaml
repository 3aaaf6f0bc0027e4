%YAML:1.0
---
model_type: MEI
camera_name: camera
image_width: 752
image_height: 480
mirror_parameters:
   xi: 1.9926618269451453
distortion_parameters:
   k1: -0.0399258932468764
   k2: 0.5387062366398094
   p1: -0.0010325276285744
   p2: 0.0006325483201405
projection_parameters:
   gamma1: 1.1255719702082624e+03
   gamma2: 1.1240498591358036e+03
   u0: 3.7455209780017262e+02
   v0: 2.4185045593226386e+02
