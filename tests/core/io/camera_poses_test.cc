// Tests of core/io/camera_poses (issue 9).
