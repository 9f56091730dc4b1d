#include "core/viewpoints/view_selection.h"

// Implemented by the issue-9 part that owns this file.
