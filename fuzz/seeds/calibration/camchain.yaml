cam0:
  cam_overlaps: [1]
  camera_model: ds
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [-0.1996, 0.5925, 317.55, 316.17, 724.86, 546.57]
  resolution: [1440, 1080]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.1]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_coeffs: [-0.28, 0.07, 0.0002, 0.00002]
  distortion_model: radtan
  intrinsics: [458.65, 457.30, 367.21, 248.37]
  resolution: [752, 480]
cam2:
  camera_model: omni
  distortion_coeffs: [-0.05, 0.01, 0.002, -0.0015]
  distortion_model: radtan
  intrinsics: [0.9, 180.0, 176.0, 320.0, 240.0]
  resolution: [640, 480]
cam3:
  camera_model: eucm
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [0.6, 1.1, 330.0, 331.0, 640.0, 480.0]
  resolution: [1280, 960]
cam4:
  camera_model: pinhole
  distortion_coeffs: [0.01, -0.002, 0.0003, -0.00002]
  distortion_model: equidistant
  intrinsics: [380.0, 381.0, 640.0, 400.0]
  resolution: [1280, 800]
