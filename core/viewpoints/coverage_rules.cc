#include "core/viewpoints/coverage_rules.h"

// Implemented by the issue-9 part that owns this file.
