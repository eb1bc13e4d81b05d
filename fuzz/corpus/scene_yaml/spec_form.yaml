camera: camera.json
initial_cam_from_lidar: [[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]]
frames:
  - cloud: cloud.ply
    image: image.png
    regions:
      - {name: wall, mask: masks/wall.png, lidar_label: 3}
      - {name: sign, mask: masks/labels.png, mask_label: 2, lidar: sign_mesh.ply}
  - cloud: /abs/other.pcd
    regions:
      - name: door
        mask: ../door.png
        lidar_label: 1
