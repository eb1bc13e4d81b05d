camera: &c cam.json
frames:
  - &f {cloud: *c, regions: [{name: a, mask: m.png, lidar_label: 1}]}
  - *f
