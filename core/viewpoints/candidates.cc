#include "core/viewpoints/candidates.h"

// Implemented by the issue-9 part that owns this file.
