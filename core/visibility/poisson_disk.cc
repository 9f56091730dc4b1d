#include "core/visibility/poisson_disk.h"

// Implemented by the issue-9 part that owns this file.
