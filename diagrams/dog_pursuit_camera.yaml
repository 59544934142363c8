# dog_pursuit with the camera instead of the geometric sensor: the dog's-eye view is
# rendered off-screen (pyvista), the red ball found by colour. The swap is one line.
name: dog_pursuit_camera
extends: dog_pursuit.yaml
blocks:
  vision: {type: vision.CameraVision, params: {terrain: "${terrain}", target_radius: 0.1}}
