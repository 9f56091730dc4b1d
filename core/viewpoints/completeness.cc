#include "core/viewpoints/completeness.h"

// Implemented by the issue-9 part that owns this file.
