#include "core/viewpoints/conventional_patterns.h"

// Implemented by the issue-9 part that owns this file.
