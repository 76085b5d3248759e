# HermesBot on the twin of world 'apartment' (seed 0): its ports and addresses
# point at the running `anywherevla twin`; valid while it runs.
robot:
  type: hermesbot
  id: hermesbot_twin
  calibration_dir: /tmp/rec/apartment_seed0_tiny_smolvla2/twin
  port: /dev/pts/2
  arm_reply_timeout_ms: 250.0
  use_base: true
  cameras:
    wrist:
      type: zmq_rgbd
      address: tcp://127.0.0.1:35109
      width: 640
      height: 480
      fps: 15
      camera: wrist
    base:
      type: zmq_rgbd
      address: tcp://127.0.0.1:35109
      width: 640
      height: 480
      fps: 15
      camera: base
    third_person:
      type: zmq_rgbd
      address: tcp://127.0.0.1:35109
      width: 640
      height: 480
      fps: 15
      camera: third_person
  base:
    type: modbus
    port: /dev/pts/0
    baudrate: 115200
  lidar:
    host: 127.0.0.1
    port: 47537
    sensor_ip: 127.0.0.1
    xyz_m:
    - -0.12
    - 0.0
    - 1.08
  nav_camera:
    type: zmq_rgbd
    address: tcp://127.0.0.1:35109
    width: 640
    height: 480
    fps: 15
    camera: nav
    use_depth: true
  nav_camera_intrinsics_px:
  - 337.20964008990796
  - 432.97146126514167
  - 320.0
  - 240.0
  nav_camera_xyz_m:
  - -0.06
  - 0.0
  - 0.98
  nav_camera_rpy_deg:
  - 0.0
  - 25.0
  - 0.0
