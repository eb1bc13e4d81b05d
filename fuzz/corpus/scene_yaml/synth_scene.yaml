camera: camera.json
initial_cam_from_lidar:
  - [0.053966055034533333, -0.99853575759076707, 0.0037424212273493573, -0.034285748458284165]
  - [-0.087070907463459357, -0.008439304738205422, -0.99616636924211899, -0.038052415875737142]
  - [0.99473932363081929, 0.053433313093695867, -0.087398850532096395, -0.0041630785282253113]
  - [0, 0, 0, 1]
frames:
  - image: image.png
    regions:
      - {name: region0, mask: masks/region0.png, lidar: meshes/region0.ply}
      - {name: region1, mask: masks/region1.png, lidar: meshes/region1.ply}
