#include "core/io/camera_poses.h"

// Implemented by the issue-9 part that owns this file.
